"""tools/compare_cells.py finds the cells whose metrics differ, and only those."""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import compare_cells  # noqa: E402


def write_run(root: Path, metrics: dict[str, dict[str, object]]) -> Path:
    for cell, m in metrics.items():
        (root / "cells" / cell).mkdir(parents=True)
        (root / "cells" / cell / "metrics.json").write_text(json.dumps(m))
    return root


def test_differences_respect_the_tolerance_and_skip_timing() -> None:
    a = {"x": 1.0, "timing": {"s": 1.0}, "d": {"k": [1, "a", None]}}
    assert compare_cells.differences(a, {**a, "x": 1.0 + 1e-12, "timing": {"s": 9.0}},
                                     1e-9) == []
    assert compare_cells.differences(a, {**a, "x": 1.001}, 1e-9) == [
        "x: 1.0 != 1.001 (relative tolerance 1e-09, absolute 1e-12)"]
    assert compare_cells.differences(a, {**a, "d": {"k": [1, "b", None]}}, 1e-9) == [
        "d.k[1]: 'a' != 'b'"]
    assert compare_cells.differences({"n": True}, {"n": 1.0}, 1e-9) == [
        "n: bool True where float 1.0 was expected"]
    # every difference, not the first only; a NaN on both sides is no difference
    assert compare_cells.differences({"x": 1.0, "y": "a", "z": float("nan")},
                                     {"x": 2.0, "y": "b", "z": float("nan")}, 1e-9) == [
        "x: 1.0 != 2.0 (relative tolerance 1e-09, absolute 1e-12)", "y: 'a' != 'b'"]


def test_main_counts_agreeing_and_differing_cells(tmp_path: Path, capsys) -> None:
    a = write_run(tmp_path / "a", {"c1": {"v": 1.0}, "c2": {"v": 2.0}, "c3": {"v": 3.0}})
    b = write_run(tmp_path / "b", {"c1": {"v": 1.0}, "c2": {"v": 2.5}})
    assert compare_cells.main([str(a), str(b)]) == 1
    out = capsys.readouterr().out
    assert "c2: 1 fields differ; v: 2.0 != 2.5" in out
    assert "2 common cells (1 only in A, 0 only in B): 1 agree, 1 differ" in out
    assert compare_cells.main([str(a), str(a)]) == 0


def test_refuses_a_folder_that_is_not_a_run(tmp_path: Path, capsys) -> None:
    assert compare_cells.main([str(tmp_path), str(tmp_path)]) == 2
    assert "not a robotlib evaluate run" in capsys.readouterr().err

"""tools/code_stats.py counts what it says on a made-up tree."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import code_stats  # noqa: E402


def test_counts_long_functions_and_long_parameter_lists(tmp_path: Path) -> None:
    for pkg in code_stats.PACKAGES:
        (tmp_path / pkg).mkdir()
    body = "\n".join(f"    x{i} = {i}" for i in range(80))  # def line + 80 = 81 lines
    (tmp_path / "robotlib" / "big.py").write_text(
        f"def long_one():\n{body}\n\n\ndef short(a, b, c, d, e, f, g, h, *args, **kw):\n"
        "    return a\n\n\ndef eight(a, b, c, d, e, f, g, h):\n    return a\n")
    (tmp_path / "vision" / "small.py").write_text("X = 1\n")
    s = code_stats.stats(tmp_path)
    assert s["modules"] == 2
    assert s["largest_modules"][0].startswith("robotlib/big.py")  # type: ignore[index]
    assert s["functions_over_80_lines"] == ["robotlib/big.py:1 long_one (81 lines)"]
    assert s["parameter_lists_over_8"] == [
        "robotlib/big.py:84 short (10)"]


def test_refuses_a_folder_without_the_packages(tmp_path: Path, capsys) -> None:
    assert code_stats.main([str(tmp_path)]) == 2
    assert "does not hold" in capsys.readouterr().err

"""ink.csv: the robot's drawing written by every run, read back as the figure level reads it,
and every malformed file refused in one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robotlib.cli import main
from robotlib.common.errors import BadInput
from robotlib.gesture.program import read_ink_program
from robotlib.pipeline.ink_file import HEADER, INK_FILE, read_ink, write_ink

POINT_TOLERANCE_M = 1e-6  # points are written to a micrometre


def test_strokes_and_their_figures_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    strokes = [rng.uniform(-0.1, 0.1, (n, 2)) for n in (5, 1, 40)]
    write_ink(tmp_path / INK_FILE, strokes, [0, 0, 1])
    back = read_ink(tmp_path / INK_FILE)
    assert back.figures == (0, 0, 1)
    assert [len(s) for s in back.strokes] == [5, 1, 40]
    for a, b in zip(strokes, back.strokes, strict=True):
        np.testing.assert_allclose(a, b, atol=POINT_TOLERANCE_M)
    write_ink(tmp_path / "none.csv", strokes[:2])
    assert read_ink(tmp_path / "none.csv").figures is None
    write_ink(tmp_path / "empty.csv", [])
    assert read_ink(tmp_path / "empty.csv").strokes == ()
    with pytest.raises(ValueError, match="2 figure numbers for 3 strokes"):
        write_ink(tmp_path / "bad.csv", strokes, [0, 1])


@pytest.mark.parametrize("text, message", [
    ("", "its first line must be"),
    ("u,v\n0.1,0.2\n", "its first line must be"),
    (f"{HEADER}\n0,0,0.1\n", "line 2: 3 fields"),
    (f"{HEADER}\n0,0,0.1,zero\n", "line 2: .* is not stroke,figure,u_m,v_m"),
    (f"{HEADER}\n0,0,0.1,nan\n", "line 2: a point that is not finite"),
    (f"{HEADER}\n0,0,0.1,0.2\n2,0,0.1,0.2\n", "line 3: stroke 2 after stroke 0"),
    (f"{HEADER}\n1,0,0.1,0.2\n", "line 2: stroke 1 after stroke -1"),
    (f"{HEADER}\n0,0,0.1,0.2\n0,1,0.1,0.2\n", "line 3: stroke 0 names figure 1 and figure 0"),
    (f"{HEADER}\n0,0,0.1,0.2\n1,-1,0.1,0.2\n", "some strokes name their figure"),
    (f"{HEADER}\n0,-2,0.1,0.2\n", "line 2: a negative stroke or figure"),
])
def test_a_malformed_ink_file_is_one_clear_error(tmp_path: Path, text: str, message: str) -> None:
    p = tmp_path / INK_FILE
    p.write_text(text)
    with pytest.raises(BadInput, match=message):
        read_ink(p)


def test_truncated_binary_and_missing_ink_files_are_refused(tmp_path: Path) -> None:
    p = tmp_path / INK_FILE
    write_ink(p, [np.array([[0.0, 0.0], [0.01, 0.02]])], [0])
    p.write_bytes(p.read_bytes()[:-9])  # cut inside the last row
    with pytest.raises(BadInput, match="line 3"):
        read_ink(p)
    p.write_bytes(b"\xff\xfe" + b"\x00" * 10)
    with pytest.raises(BadInput, match="not UTF-8"):
        read_ink(p)
    with pytest.raises(BadInput, match="no such file"):
        read_ink(tmp_path / "absent.csv")
    with pytest.raises(BadInput, match="is a directory"):
        read_ink(tmp_path)


def test_a_run_writes_the_ink_its_metrics_read(tmp_path: Path) -> None:
    """The file holds what the figure level read: read again, the same program."""
    out = tmp_path / "run"
    assert main(["imitate", "--figure", "line-left,circle-cw", "--level", "figure",
                 "--backend", "kinematic", "--out", str(out)]) == 0
    drawing = json.loads((out / "metrics.json").read_text())["drawing"]
    ink = read_ink(out / INK_FILE)
    assert ink.figures == (0, 1)  # the line's pressing run, then the circle's
    assert read_ink_program(ink.strokes, ink.figures).program.as_json() \
        == drawing["robot_program"]
    assert drawing["robot_program_text"] == "line left, circle cw"

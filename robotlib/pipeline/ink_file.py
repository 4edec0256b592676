"""The robot's drawing as a file: ``ink.csv``, written beside metrics.json by every run.

One row per point of the robot's drawing (its ink, or on a backend without contact its pen's
pressing path), in the order drawn: ``stroke`` (the pen-down run, 0, 1, ... in order),
``figure`` (the program's figure it was drawn in, -1 where the run has no program) and the
point on the robot's board in metres (``u_m`` to the robot's right, ``v_m`` up the board).
The file is what the figure level reads as the robot's program, so a reader can be re-run on
the drawings of past runs (`tools/reread_ink.py`) without running the robot again.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.common.input_files import check_input_file, read_regular

INK_FILE = "ink.csv"
HEADER = "stroke,figure,u_m,v_m"
NO_FIGURE = -1
# a point is written to a micrometre: far below the pen's 1.5 mm line
# (`robotlib.backends.ink.LINE_WIDTH_M`)
_DECIMALS = 6
# the largest ink file read: a minute of drawing at the physics' 240 Hz is 15 000 rows of at
# most ~40 bytes; a hundred times that
MAX_BYTES = 64 * 1024 * 1024


@dataclass(frozen=True, eq=False)
class InkFile:
    """A drawing read back: its strokes (each (K, 2) board metres) and, for each, the figure
    it was drawn in (None when the file names none)."""

    strokes: tuple[NDArray[np.float64], ...]
    figures: tuple[int, ...] | None


def write_ink(path: Path, strokes: Sequence[NDArray[np.float64]],
              figures: Sequence[int] | None = None) -> None:
    """Write ``strokes`` (each (K, 2)) and each one's figure (``figures``, one per stroke)."""
    if figures is not None and len(figures) != len(strokes):
        raise ValueError(f"{len(figures)} figure numbers for {len(strokes)} strokes")
    rows = [HEADER]
    for k, s in enumerate(strokes):
        figure = NO_FIGURE if figures is None else int(figures[k])
        rows.extend(f"{k},{figure},{u:.{_DECIMALS}f},{v:.{_DECIMALS}f}"
                    for u, v in np.asarray(s, dtype=float))
    path.write_text("\n".join(rows) + "\n")


def read_ink(path: str | os.PathLike[str]) -> InkFile:
    """Read an ink file. BadInput, one line naming the file and the row, for anything that is
    not one: another header, a row of other than four fields, a number that does not parse or
    is not finite, strokes out of order, a stroke whose points name different figures, and
    figure numbers on some strokes but not others."""
    p = Path(path)
    text = read_regular(p, check_input_file(p, "ink file"), "ink file", MAX_BYTES)
    try:
        lines = text.decode("utf-8").splitlines()
    except UnicodeDecodeError:
        raise BadInput(f"{p}: not an ink file (not UTF-8 text)") from None
    if not lines or lines[0].strip() != HEADER:
        raise BadInput(f"{p}: not an ink file (its first line must be {HEADER!r})")
    points: list[list[tuple[float, float]]] = []
    figures: list[int] = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        stroke, figure, u, v = _row(p, n, line)
        if stroke == len(points):
            points.append([])
            figures.append(figure)
        elif stroke != len(points) - 1:
            raise BadInput(f"{p} line {n}: stroke {stroke} after stroke {len(points) - 1} "
                           f"(strokes are numbered 0, 1, ... in the order drawn)")
        elif figure != figures[-1]:
            raise BadInput(f"{p} line {n}: stroke {stroke} names figure {figure} and "
                           f"figure {figures[-1]}")
        points[-1].append((u, v))
    if NO_FIGURE in figures and any(f != NO_FIGURE for f in figures):
        raise BadInput(f"{p}: some strokes name their figure and others do not")
    strokes = tuple(np.array(s, dtype=float) for s in points)
    return InkFile(strokes, None if not figures or NO_FIGURE in figures else tuple(figures))


def _row(p: Path, n: int, line: str) -> tuple[int, int, float, float]:
    fields = line.split(",")
    if len(fields) != 4:
        raise BadInput(f"{p} line {n}: {len(fields)} fields, an ink row has 4 ({HEADER})")
    try:
        stroke, figure = int(fields[0]), int(fields[1])
        u, v = float(fields[2]), float(fields[3])
    except ValueError:
        raise BadInput(f"{p} line {n}: {line.strip()!r} is not {HEADER}") from None
    if not (np.isfinite(u) and np.isfinite(v)):
        raise BadInput(f"{p} line {n}: a point that is not finite ({line.strip()})")
    if stroke < 0 or figure < NO_FIGURE:
        raise BadInput(f"{p} line {n}: a negative stroke or figure number ({line.strip()})")
    return stroke, figure, u, v

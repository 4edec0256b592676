"""Reader for TRC, the OpenSim marker text format.

Layout (tab-separated): a ``PathFileType`` line; a line of header keys (DataRate, CameraRate,
NumFrames, NumMarkers, Units, ...) and a line of their values; a ``Frame#  Time  name ...``
line with each marker name followed by two empty cells; an ``X1 Y1 Z1 ...`` line; then one row
per frame with the frame number, the time in seconds and X, Y, Z per marker. An empty cell is a
missing value (so is ``nan``); infinite values and counts are refused. Reference: the OpenSim
documentation, "Marker (.trc) Files".
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from robotlib.common.errors import BadInput
from robotlib.motion.recording_files import (
    MAX_DURATION_S,
    MAX_POINTS,
    MAX_SAMPLES,
    check_recording,
    read_text,
    unit_scale,
)
from robotlib.motion.records import PointTrajectories

MAX_MARKERS = MAX_POINTS  # robotlib.motion.recording_files says why


def _number(cell: str, what: str, source: str, missing_ok: bool = False) -> float:
    """A finite number (or, with ``missing_ok``, NaN for ``nan``: a missing value)."""
    try:
        value = float(cell)
    except ValueError:
        raise BadInput(f"{source}: {what} is not a number: {cell!r}") from None
    if not math.isfinite(value) and not (missing_ok and math.isnan(value)):
        raise BadInput(f"{source}: {what} is not a finite number: {cell!r}")
    return value


def _count(cell: str, what: str, source: str, limit: int) -> int:
    value = _number(cell, what, source)
    if not value.is_integer() or not 0 <= value <= limit:
        raise BadInput(f"{source}: {what} must be a whole number in 0..{limit}, got {cell!r}")
    return int(value)


def parse_trc(text: str, source: str = "TRC") -> PointTrajectories:
    """Parse the text of a TRC file; positions come back in metres, NaN where missing."""
    lines = text.splitlines()
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise BadInput(f"{source}: not a TRC file (no PathFileType header)")
    keys = [k.strip() for k in lines[1].split("\t")]
    values = [v.strip() for v in lines[2].split("\t")]
    header = dict(zip(keys, values, strict=False))
    for key in ("NumFrames", "NumMarkers", "Units", "DataRate"):
        if not header.get(key):
            raise BadInput(f"{source}: the TRC header has no {key}")
    n_frames = _count(header["NumFrames"], "NumFrames", source, MAX_SAMPLES)
    n_markers = _count(header["NumMarkers"], "NumMarkers", source, MAX_MARKERS)
    rate_hz = _number(header["DataRate"], "DataRate", source)
    if rate_hz <= 0:
        raise BadInput(f"{source}: DataRate must be positive, got {header['DataRate']!r}")
    check_recording(n_frames, n_markers, n_frames / rate_hz, source)
    scale = unit_scale(header["Units"], source)
    if not lines[3].startswith("Frame#"):
        raise BadInput(f"{source}: line 4 should start with Frame#, got {lines[3][:30]!r}")
    names = tuple(n.strip() for n in lines[3].split("\t")[2:] if n.strip())
    if len(names) != n_markers:
        raise BadInput(f"{source}: NumMarkers is {n_markers} but {len(names)} names are listed")
    width = 2 + 3 * n_markers
    times: list[float] = []
    rows: list[list[float]] = []
    for lineno, line in enumerate(lines[5:], start=6):
        if not line.strip():
            continue
        cells = line.split("\t")
        while len(cells) > width and not cells[-1].strip():
            cells.pop()
        if len(cells) != width:
            raise BadInput(
                f"{source}: line {lineno} has {len(cells)} cells, expected {width} "
                "(frame, time and X/Y/Z per marker); truncated or malformed"
            )
        if len(rows) >= n_frames:
            raise BadInput(f"{source}: the header says {n_frames} frames but there are more")
        times.append(_number(cells[1], f"the time on line {lineno}", source))
        rows.append(
            [
                _number(c, f"a value on line {lineno}", source, missing_ok=True)
                if c.strip() else np.nan
                for c in cells[2:]
            ]
        )
    if len(rows) != n_frames:
        raise BadInput(
            f"{source}: the header says {n_frames} frames but {len(rows)} were read (truncated?)"
        )
    if n_frames == 0:
        raise BadInput(f"{source}: the TRC file has no frames")
    if not max(times) - min(times) <= MAX_DURATION_S:  # the time column, not only the rate
        raise BadInput(f"{source}: its times span {max(times) - min(times):.6g} s, longer than "
                       f"a demonstration (limit {MAX_DURATION_S:g} s)")
    points = np.asarray(rows, dtype=float).reshape(n_frames, n_markers, 3) * scale
    return PointTrajectories(np.asarray(times), names, points, rate_hz, source)


def read_trc(path: str | Path) -> PointTrajectories:
    """Read a TRC marker file."""
    return parse_trc(read_text(path), source=str(path))

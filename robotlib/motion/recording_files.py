"""Bounded reading shared by the motion readers (BVH, C3D, TRC): file size, sample and point
counts, units."""

from __future__ import annotations

from pathlib import Path

from robotlib.common.errors import BadInput
from robotlib.common.input_files import check_input_file, read_regular

UNIT_TO_M: dict[str, float] = {
    "m": 1.0,
    "meter": 1.0,
    "meters": 1.0,
    "metre": 1.0,
    "metres": 1.0,
    "cm": 1e-2,
    "mm": 1e-3,
    "in": 0.0254,
    "inch": 0.0254,
    "inches": 0.0254,
}


def unit_scale(unit: str, source: str) -> float:
    """Metres per unit for a length unit name; BadInput for unknown units."""
    key = unit.strip().strip("\x00").lower()
    if key not in UNIT_TO_M:
        raise BadInput(f"{source}: unknown length unit {unit!r}; known: {', '.join(UNIT_TO_M)}")
    return UNIT_TO_M[key]


# The bounds on one recording, checked on the file's own claims before anything is allocated.
# Chosen from what a real recording needs: the UTD-MHAD clips are 2-4 s at 30 Hz with 20
# markers (about 100 kB of text); a full-body BVH has 30-100 joints (up to about 200 with both
# hands' fingers and their end sites); optical marker sets use 40-100 markers at 100-240 Hz;
# a demonstration of several figures is at most a minute or two. Each limit is a few times
# what that needs, and together they keep a motion file's work to seconds and its memory to
# a few hundred MB (a BVH sample costs about 100 bytes: a position and a rotation matrix).
MAX_FILE_BYTES = 64 * 1024 * 1024  # a motion file; 120 s of 100 markers at 240 Hz is ~30 MB
MAX_POINTS = 500  # joints and end sites (BVH), or markers (TRC, C3D)
MAX_SAMPLES = 2_000_000  # frames x points: 120 s x 240 Hz x 70 points, or UTD-MHAD x 800
MAX_DURATION_S = 120.0  # a recording's length: a demonstration of several figures


def read_bytes(path: str | Path) -> bytes:
    """The bytes of a regular motion file of at most `MAX_FILE_BYTES` (BadInput otherwise).

    A FIFO or device is refused before it is opened (reading one could block or never end).
    """
    p = Path(path)
    return read_regular(p, check_input_file(p, "motion file"), "motion file", MAX_FILE_BYTES)


def check_recording(n_frames: int, n_points: int, duration_s: float, source: str) -> None:
    """Refuse a recording beyond `MAX_POINTS`, `MAX_SAMPLES` or `MAX_DURATION_S` (BadInput).

    Called with the counts a file claims, before its samples are read or allocated.
    """
    if n_points > MAX_POINTS:
        raise BadInput(f"{source}: {n_points} points (joints or markers) is more than a motion "
                       f"recording has (limit {MAX_POINTS})")
    if n_frames * n_points > MAX_SAMPLES:
        raise BadInput(f"{source}: {n_frames} frames of {n_points} points is more than this "
                       f"reader holds ({MAX_SAMPLES} samples)")
    if not duration_s <= MAX_DURATION_S:
        raise BadInput(f"{source}: the recording lasts {duration_s:.6g} s, longer than a "
                       f"demonstration (limit {MAX_DURATION_S:g} s)")


def read_text(path: str | Path) -> str:
    data = read_bytes(path)
    try:
        return data.decode("utf-8-sig")  # a byte-order mark is dropped
    except UnicodeDecodeError:
        return data.decode("latin-1")

"""Small file helpers shared by the motion readers."""

from __future__ import annotations

import stat
from pathlib import Path

from vision.errors import BadInput
from vision.files import read_regular, stat_path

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


MAX_FILE_BYTES = 512 * 1024 * 1024  # a motion file; UTD-MHAD clips are about 100 kB
MAX_SAMPLES = 50_000_000  # frames x points (or joints) held in memory: 1.2 GB of float64 xyz


def read_bytes(path: str | Path) -> bytes:
    """The bytes of a regular motion file of at most `MAX_FILE_BYTES` (BadInput otherwise).

    A FIFO or device is refused before it is opened (reading one could block or never end).
    """
    p = Path(path)
    st = stat_path(p, f"{p}: no such file", f"{p}: cannot read the motion file")
    if stat.S_ISDIR(st.st_mode):
        raise BadInput(f"{p}: is a directory, not a motion file")
    if not stat.S_ISREG(st.st_mode):
        raise BadInput(f"{p}: is not a regular file (a FIFO, device or socket)")
    return read_regular(p, st, "motion file", MAX_FILE_BYTES)


def check_samples(n_frames: int, n_points: int, source: str) -> None:
    """Refuse a recording whose frames x points would not fit in memory (`MAX_SAMPLES`)."""
    if n_frames * n_points > MAX_SAMPLES:
        raise BadInput(f"{source}: {n_frames} frames of {n_points} points is more than this "
                       f"reader holds ({MAX_SAMPLES} samples)")


def read_text(path: str | Path) -> str:
    data = read_bytes(path)
    try:
        return data.decode("utf-8-sig")  # a byte-order mark is dropped
    except UnicodeDecodeError:
        return data.decode("latin-1")

"""Small file helpers shared by the motion readers."""

from __future__ import annotations

from pathlib import Path

from vision.errors import BadInput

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


def read_bytes(path: str | Path) -> bytes:
    p = Path(path)
    try:
        return p.read_bytes()
    except FileNotFoundError:
        raise BadInput(f"{p}: no such file") from None
    except IsADirectoryError:
        raise BadInput(f"{p}: is a directory, not a motion file") from None


def read_text(path: str | Path) -> str:
    data = read_bytes(path)
    try:
        return data.decode("utf-8-sig")  # a byte-order mark is dropped
    except UnicodeDecodeError:
        return data.decode("latin-1")

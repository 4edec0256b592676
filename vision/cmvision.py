"""Importing a CMVision/Tekkotsu threshold map (``.tm``) as a colour table (a reference
classifier for real Aibo frames, `../shared/data/images/tekkotsu_colour_table`)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from robotlib.common.errors import BadInput
from vision.colour_table import ColourClass, ColourTable


def load_cmvision_tm(path: str | Path, classes: Sequence[ColourClass]) -> ColourTable:
    """A CMVision/Tekkotsu threshold map (``.tm``) as a 6-bit `ColourTable`.

    Format (Tekkotsu ``project/ms/config/*.tm``): the ASCII header ``TMAP\nYUV'8\n<ny> <nu>
    <nv>\n``, then ``ny*nu*nv`` uint8 class indices indexed ``[Y][U][V]`` at those resolutions
    (powers of two up to 64, e.g. 16x64x64 for ``[Y>>4][U>>2][V>>2]``). Coarser axes are expanded
    by repetition, so the lookup is identical. A reference classifier, not a GRNN: ``sigma`` is
    NaN and the provenance names the file.
    """
    path = Path(path)
    if not path.is_file():
        raise BadInput(f"threshold map not found: {path}")
    raw = path.read_bytes()
    parts = raw.split(b"\n", 3)
    if len(parts) < 4 or parts[0] != b"TMAP" or not parts[1].startswith(b"YUV"):
        raise BadInput(f"{path} is not a CMVision threshold map (no TMAP/YUV header)")
    try:
        dims = tuple(int(x) for x in parts[2].split())
    except ValueError:
        raise BadInput(f"{path}: bad threshold-map size line {parts[2][:40]!r}") from None
    if len(dims) != 3 or any(d not in (1, 2, 4, 8, 16, 32, 64) for d in dims):
        raise BadInput(f"{path}: threshold-map sizes must be 3 powers of two <= 64, got {dims}")
    body = parts[3]
    n = dims[0] * dims[1] * dims[2]
    if len(body) != n:
        raise BadInput(f"{path}: threshold map should hold {n} bytes after the header, "
                       f"got {len(body)} (truncated?)")
    tm = np.frombuffer(body, dtype=np.uint8).reshape(dims)
    for axis, d in enumerate(dims):
        tm = np.repeat(tm, 64 // d, axis=axis)
    return ColourTable(np.ascontiguousarray(tm).reshape(-1), 6, tuple(classes),
                       provenance={"source": str(path), "kind": "CMVision threshold map",
                                   "dims": list(dims)})

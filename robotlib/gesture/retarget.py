"""Place a figure's strokes in a region of a robot's board, keeping their shape.

One uniform scale and a translation: the aspect ratio, the orientation and the direction of
travel stay as demonstrated. The figure is centred in the region and made as large as fits
inside it with a margin on every side. A line (no height) or a vertical line (no width) is
scaled by the dimension it has. The region is computed from the robot's kinematics elsewhere;
this is geometry only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput

# A figure is flat along an axis whose extent is below this fraction of its largest (a line
# drawn straight across: it is scaled by the other axis alone); `_TINY_M` keeps the bound
# positive for a figure of zero size, which is refused.
_FLAT_FRACTION = 1e-12
_TINY_M = 1e-300


@dataclass(frozen=True)
class Region:
    """A rectangle of the board: u from ``u0_m`` to ``u1_m``, v from ``v0_m`` to ``v1_m``."""

    u0_m: float
    v0_m: float
    u1_m: float
    v1_m: float

    def __post_init__(self) -> None:
        vals = (self.u0_m, self.v0_m, self.u1_m, self.v1_m)
        if not all(np.isfinite(vals)) or self.u1_m <= self.u0_m or self.v1_m <= self.v0_m:
            raise BadInput(f"a board region needs u0 < u1 and v0 < v1 (finite), got {vals}")

    @property
    def centre_m(self) -> NDArray[np.float64]:
        return np.array([(self.u0_m + self.u1_m) / 2, (self.v0_m + self.v1_m) / 2])

    @property
    def size_m(self) -> tuple[float, float]:
        return self.u1_m - self.u0_m, self.v1_m - self.v0_m


@dataclass(frozen=True, eq=False)
class Placement:
    """Strokes placed in a region: ``strokes`` = scale * (input - centre_in) + centre_out."""

    strokes: tuple[NDArray[np.float64], ...]
    scale: float
    centre_in_m: NDArray[np.float64]
    centre_out_m: NDArray[np.float64]


def place_in_region(strokes: Sequence[ArrayLike], region: Region, margin_m: float = 0.01
                    ) -> Placement:
    """Scale and move strokes (each (K, 2), metres) into ``region``, centred, as large as fits.

    Parameters
    ----------
    strokes : the figure's pen-down strokes, in drawing order.
    region : the board rectangle the robot reaches comfortably.
    margin_m : free border kept inside the region on every side, metres.

    Raises
    ------
    BadInput
        No points, a figure of zero size, or a margin that leaves no room.

    >>> p = place_in_region([[[0.0, 0.0], [2.0, 0.0]]], Region(0.0, 0.0, 0.1, 0.1), 0.01)
    >>> p.strokes[0].round(3).tolist(), round(p.scale, 3)
    ([[0.01, 0.05], [0.09, 0.05]], 0.04)
    """
    arrays = [np.asarray(s, dtype=float) for s in strokes]
    if not arrays or any(a.ndim != 2 or a.shape[1] != 2 for a in arrays):
        raise BadInput("place: strokes must be a non-empty list of (K, 2) board points")
    pts = np.concatenate(arrays)
    if len(pts) == 0 or not np.all(np.isfinite(pts)):
        raise BadInput("place: strokes must hold finite points")
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    extent = hi - lo
    room = np.array(region.size_m) - 2 * float(margin_m)
    if not (np.isfinite(margin_m) and margin_m >= 0 and np.all(room > 0)):
        raise BadInput(f"place: a margin of {margin_m} m leaves no room in {region}")
    sized = extent > _FLAT_FRACTION * max(float(extent.max()), _TINY_M)
    if not np.any(sized) or extent.max() <= 0:
        raise BadInput("place: the figure has zero size")
    scale = float(np.min(room[sized] / extent[sized]))
    centre_in = (lo + hi) / 2
    centre_out = region.centre_m
    placed = tuple(centre_out + scale * (a - centre_in) for a in arrays)
    return Placement(placed, scale, centre_in, centre_out)

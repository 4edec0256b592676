"""The approach and the retreat: how much of a hand path a simple reach explains.

A person raises the arm from rest to the figure's start and lets it fall back at the end.
`reach_cost` prices explaining a stretch of the path as one such reach (a swing along a great
circle about the shoulder, `sphere_arc_length`); `move_cost` prices a pen-up move between two
strokes the same way.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

# A metre of path explained only as a reach costs this fraction of a metre: the tie-breaker that
# makes a figure explain the path it fits rather than leave it to the approach or the retreat.
# A tenth of the price of unexplained path (`models.OTHER_PRICE`, 1 per metre): a description
# length price, chosen, not tuned on the clips.
REACH_PRICE = 0.1
_TINY_M2 = 1e-12  # a product of two distances from the shoulder (m^2) never below this


def sphere_arc_length(points_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N,) cumulative path length measured on the sphere about the shoulder, metres: each
    step as ``sqrt((r_mean * angle)^2 + (r_j - r_i)^2)``, the metric of the reach's geodesic.

    A sampled path's chords cut inside the sphere: a fast rise sampled at 15 fps measures
    shorter than the great circle it follows, and that slack would let a reach take part of
    the figure for free. Measured step by step in the geodesic's own metric, a path is never
    shorter than the geodesic between its ends (the triangle inequality on the sphere), and is
    as long only if it follows it.

    >>> p = np.array([[0.0, 0.0, -0.5], [0.5, 0.0, 0.0], [0.0, 0.0, 0.5]])
    >>> sphere_arc_length(p).round(4).tolist()  # two quarter turns of radius 0.5
    [0.0, 0.7854, 1.5708]
    """
    p = np.asarray(points_m, dtype=float)
    r = np.linalg.norm(p, axis=1)
    a, b, ra, rb = p[:-1], p[1:], r[:-1], r[1:]
    cos = np.sum(a * b, axis=1) / np.maximum(ra * rb, _TINY_M2)
    angle = np.arccos(np.clip(cos, -1.0, 1.0))
    step = np.sqrt((0.5 * (ra + rb) * angle) ** 2 + (rb - ra) ** 2)
    return np.concatenate([[0.0], np.cumsum(step)])


def reach_cost(points_m: NDArray[np.float64], arc_length_m: NDArray[np.float64],
               first: ArrayLike, last: ArrayLike, price: float = REACH_PRICE,
               sphere_length_m: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Cost (metres) of explaining the path from ``first`` to ``last`` as one reach.

    A reach swings the arm about the shoulder: the hand travels along (close to) a great circle
    of the sphere about the shoulder, while the arm's extension changes smoothly. So a reach
    from point i to point j (relative to the shoulder) needs at least

        L_geo = sqrt((r_mean * angle)^2 + (r_j - r_i)^2)

    of path, with ``angle`` between the two hand directions. The reach's cost is the path it
    takes beyond that (a detour, a second movement, a part of the figure), plus ``price`` per
    metre (`REACH_PRICE`): a reach is a weak explanation, so a figure that fits the same path
    is preferred. Why a great circle and not a straight line: README, "Measured figures behind
    the modules".

    Parameters
    ----------
    points_m : (N, 3) hand path relative to the shoulder, metres.
    arc_length_m : (N,) cumulative path length, metres.
    first, last : frame indices (broadcastable integer arrays).
    price : price per metre of path.
    sphere_length_m : (N,) `sphere_arc_length` of the points (computed if not given): the
        detour beyond the geodesic is measured in the geodesic's metric.
    """
    i, j = np.asarray(first), np.asarray(last)
    length = arc_length_m[j] - arc_length_m[i]
    sphere = sphere_arc_length(points_m) if sphere_length_m is None else sphere_length_m
    on_sphere = sphere[j] - sphere[i]
    ri = np.linalg.norm(points_m[i], axis=-1)
    rj = np.linalg.norm(points_m[j], axis=-1)
    cos = np.sum(points_m[i] * points_m[j], axis=-1) / np.maximum(ri * rj, _TINY_M2)
    angle = np.arccos(np.clip(cos, -1.0, 1.0))
    geo = np.sqrt((0.5 * (ri + rj) * angle) ** 2 + (rj - ri) ** 2)
    return np.asarray(price * length + np.maximum(on_sphere - geo, 0.0), dtype=float)


def move_cost(points_m: NDArray[np.float64], arc_length_m: NDArray[np.float64],
              first: ArrayLike, last: ArrayLike, price: float = REACH_PRICE
              ) -> NDArray[np.float64]:
    """Cost of a pen-up move between two strokes (a cross's transition): like a reach, but
    measured against the straight chord, since it stays near the board."""
    i, j = np.asarray(first), np.asarray(last)
    length = arc_length_m[j] - arc_length_m[i]
    chord = np.linalg.norm(points_m[j] - points_m[i], axis=-1)
    return np.asarray(price * length + np.maximum(length - chord, 0.0), dtype=float)

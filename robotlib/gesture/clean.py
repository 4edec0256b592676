"""The clean figure to draw: pen-down strokes on the board from a fitted primitive.

The clean figure keeps what the demonstrator meant and drops how sloppily it came out: a line
from its start to its end; an ellipse (the demonstrated width-to-height ratio and tilt) once
round from where the demonstrator started and in their direction; a polygon through its corners
in the order drawn, closed; a cross as its two strokes (the pen is lifted between them), each
slid along its own line until the two cross at their middles (an X: people who meant one often
draw its strokes meeting near an end, like a caret or a T); a wave through its turning points.
An unrecognised path is drawn as it was.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.gesture import records
from robotlib.gesture.records import EllipseFit

CIRCLE_POINTS = 73  # an ellipse is drawn as 72 chords (5° each), closed
# strokes whose directions' angle has a smaller sine than this are parallel: they do not cross
_PARALLEL_SINE = 1e-12


def clean_strokes(geometry: records.Geometry) -> tuple[NDArray[np.float64], ...]:
    """The pen-down strokes (each (K, 2), board metres, in drawing order) of a fitted figure.

    >>> from robotlib.gesture.records import PolygonFit
    >>> clean_strokes(PolygonFit(np.array([[0.0, 1.0], [-1.0, 0.0], [1.0, 0.0]])))[0].tolist()
    [[0.0, 1.0], [-1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    """
    if isinstance(geometry, records.LineFit):
        return (np.stack([geometry.start_m, geometry.end_m]),)
    if isinstance(geometry, records.EllipseFit):
        return (ellipse_points(geometry),)
    if isinstance(geometry, records.PolygonFit):
        v = geometry.vertices_m
        return (np.concatenate([v, v[:1]]),)
    if isinstance(geometry, records.CrossFit):
        return crossing_at_middles(geometry.first_m, geometry.second_m)
    if isinstance(geometry, records.WaveFit):
        return (np.array(geometry.turns_m),)
    if isinstance(geometry, records.FreeFit):
        return (np.array(geometry.path_m),)
    raise TypeError(f"not a figure geometry: {type(geometry).__name__}")


def crossing_at_middles(first: NDArray[np.float64], second: NDArray[np.float64]
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Two strokes (each (2, 2): start, end), each slid along its own line so that its middle
    is where the two lines cross; direction, length and line kept. Parallel strokes (never a
    recognised cross) are returned as they are.

    >>> a, b = crossing_at_middles(np.array([[0.0, 0.0], [2.0, 0.0]]),
    ...                            np.array([[0.0, 1.0], [0.0, -1.0]]))  # a T on its side
    >>> a.tolist(), b.tolist()
    ([[-1.0, 0.0], [1.0, 0.0]], [[0.0, 1.0], [0.0, -1.0]])
    """
    p1, d1 = first[0], first[1] - first[0]
    p2, d2 = second[0], second[1] - second[0]
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(den) <= _PARALLEL_SINE * np.linalg.norm(d1) * np.linalg.norm(d2):
        return np.array(first, dtype=float), np.array(second, dtype=float)
    r = p2 - p1
    crossing = p1 + (r[0] * d2[1] - r[1] * d2[0]) / den * d1
    return (np.asarray(first + (crossing - first.mean(axis=0)), dtype=float),
            np.asarray(second + (crossing - second.mean(axis=0)), dtype=float))


def ellipse_points(e: EllipseFit, n: int = CIRCLE_POINTS) -> NDArray[np.float64]:
    """n points (n, 2) once round the ellipse from its start, the way it was drawn."""
    sign = 1.0 if e.turn_rad >= 0 else -1.0
    t = e.start_rad + sign * np.linspace(0.0, 2 * np.pi, n)
    c, s = np.cos(e.angle_rad), np.sin(e.angle_rad)
    rot = np.array([[c, -s], [s, c]])
    local = np.stack([e.semi_axes_m[0] * np.cos(t), e.semi_axes_m[1] * np.sin(t)], axis=1)
    return np.asarray(e.centre_m + local @ rot.T)


def strokes_box(strokes: Sequence[ArrayLike]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The (lo, hi) corners of the strokes' bounding box (each (2,)), over their finite
    points (a NaN row is a missing point)."""
    pts = np.concatenate([np.asarray(s, dtype=float).reshape(-1, 2) for s in strokes])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    return pts.min(axis=0), pts.max(axis=0)


def strokes_size(strokes: tuple[NDArray[np.float64], ...]) -> tuple[float, float]:
    """(w, h): width and height of the strokes' bounding box, metres."""
    lo, hi = strokes_box(strokes)
    return float(hi[0] - lo[0]), float(hi[1] - lo[1])


def densify(strokes: tuple[NDArray[np.float64], ...], step_m: float
            ) -> tuple[NDArray[np.float64], ...]:
    """Each stroke resampled at equal steps of at most ``step_m`` along it (corners kept)."""
    out = []
    for s in strokes:
        pts = [s[:1]]
        for a, b in zip(s[:-1], s[1:], strict=True):
            k = max(1, int(np.ceil(np.linalg.norm(b - a) / step_m)))
            pts.append(a + np.linspace(0.0, 1.0, k + 1)[1:, None] * (b - a))
        out.append(np.concatenate(pts))
    return tuple(out)

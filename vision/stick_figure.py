"""The stick figure: the one arm representation that the demonstrator and the robot share.

DESIGN.md §4. The view frame V is right-handed: x forward (from the robot towards the
demonstrator), y to the robot's left, z up. For a segment with unit direction d in V:

- ``r = atan2(dz, -dy)``: the angle of its projection on the image plane (0 = stretched out to the
  right, +90° up, -90° down);
- ``q = asin(dx)``: the angle out of the image plane, positive away from the camera.

A stick figure is ``s = (r1, q1, r2, q2)`` in radians: 1 is the upper arm (shoulder to elbow),
2 the lower arm (elbow to wrist), both absolute directions in V. Stick figures are compared by
the angle between direction vectors, which does not wrap and stays defined where r is not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray


def direction_to_rq(d: ArrayLike) -> NDArray[np.float64]:
    """Unit direction(s) in V -> (r, q) in radians.

    Parameters
    ----------
    d : array_like, shape (..., 3)
        Directions; they need not be unit length (they are normalised here).

    Returns
    -------
    ndarray, shape (..., 2)
        ``[r, q]``.

    >>> np.degrees(direction_to_rq([0.0, -1.0, 0.0])).round(6).tolist()
    [0.0, 0.0]
    >>> np.degrees(direction_to_rq([0.0, 0.0, 1.0])).round(6).tolist()
    [90.0, 0.0]
    """
    dv = np.asarray(d, dtype=float)
    n = np.linalg.norm(dv, axis=-1, keepdims=True)
    if np.any(n == 0) or not np.all(np.isfinite(dv)):
        raise ValueError("a stick-figure segment needs a finite, non-zero direction")
    dv = dv / n
    r = np.arctan2(dv[..., 2], -dv[..., 1])
    q = np.arcsin(np.clip(dv[..., 0], -1.0, 1.0))
    return np.stack([r, q], axis=-1)


def _segment_rq(d: ArrayLike) -> tuple[float, float]:
    """`direction_to_rq` of one direction (3,), in plain floats: the same operations (the norm
    summed in the same order) with the C library's atan2 and asin, in a fraction of the
    calls (within an ulp of NumPy's)."""
    x, y, z = np.asarray(d, dtype=float).reshape(3).tolist()
    n = math.sqrt((x * x + y * y) + z * z)
    if n == 0 or not math.isfinite(x + y + z):
        raise ValueError("a stick-figure segment needs a finite, non-zero direction")
    x, y, z = x / n, y / n, z / n
    return math.atan2(z, -y), math.asin(min(max(x, -1.0), 1.0))


def rq_to_direction(rq: ArrayLike) -> NDArray[np.float64]:
    """(r, q) in radians, shape (..., 2) -> unit direction(s) in V, shape (..., 3).

    >>> rq_to_direction([0.0, 0.0]).round(6).tolist()
    [0.0, -1.0, 0.0]
    """
    rq = np.asarray(rq, dtype=float)
    r, q = rq[..., 0], rq[..., 1]
    return np.stack([np.sin(q), -np.cos(q) * np.cos(r), np.cos(q) * np.sin(r)], axis=-1)


def stick_from_points(shoulder: ArrayLike, elbow: ArrayLike, wrist: ArrayLike) -> NDArray:
    """Shoulder, elbow and wrist points in V, each (..., 3) -> stick figure(s) (..., 4).

    The columns are ``r1, q1, r2, q2`` in radians.
    """
    s, e, w = (np.asarray(p, dtype=float) for p in (shoulder, elbow, wrist))
    return np.concatenate([direction_to_rq(e - s), direction_to_rq(w - e)], axis=-1)


def stick_directions(stick: ArrayLike) -> NDArray[np.float64]:
    """Stick figure(s) (..., 4) -> unit directions (..., 2, 3): upper arm, lower arm."""
    stick = np.asarray(stick, dtype=float)
    if stick.shape[-1] != 4:
        raise ValueError(f"a stick figure has 4 angles (r1, q1, r2, q2), got shape {stick.shape}")
    return np.stack([rq_to_direction(stick[..., 0:2]), rq_to_direction(stick[..., 2:4])], axis=-2)


def angle_between_deg(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Angle in degrees between direction vectors a and b, each (..., 3).

    Uses atan2 of the cross and dot products, which is accurate near 0° and 180°.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    cross = np.linalg.norm(np.cross(a, b), axis=-1)
    dot = np.sum(a * b, axis=-1)
    return np.degrees(np.arctan2(cross, dot))


def stick_error_deg(estimate: ArrayLike, truth: ArrayLike) -> NDArray[np.float64]:
    """Per-segment direction error (..., 2) in degrees between two stick figures (..., 4)."""
    return angle_between_deg(stick_directions(estimate), stick_directions(truth))


@dataclass(frozen=True)
class StickFigure:
    """One frame's stick figure: absolute segment directions in V, radians."""

    r1: float
    q1: float
    r2: float
    q2: float

    @classmethod
    def from_array(cls, s: ArrayLike) -> StickFigure:
        a = np.asarray(s, dtype=float).reshape(-1)
        if a.shape != (4,):
            raise ValueError(f"a stick figure has 4 angles (r1, q1, r2, q2), got {a.shape}")
        return cls(*(float(x) for x in a))

    @classmethod
    def from_directions(cls, upper: ArrayLike, lower: ArrayLike) -> StickFigure:
        return cls(*_segment_rq(upper), *_segment_rq(lower))

    def as_array(self) -> NDArray[np.float64]:
        return np.array([self.r1, self.q1, self.r2, self.q2])

    def directions(self) -> NDArray[np.float64]:
        """Unit directions, shape (2, 3): upper arm, lower arm."""
        return stick_directions(self.as_array())

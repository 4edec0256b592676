"""The demonstrator's drawing plane, fitted to a hand path (DESIGN.md §14, path level).

`fit_plane` fits a `DrawingPlane` to a hand path (least squares with a frontal prior; a
line-like path gets the frontal-most plane that contains it); `DrawingPlane.project` / `lift`
map body-frame points to board coordinates (u, v) and back; `frontal_plane` and
`plane_with_normal` build a plane directly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput

FORWARD = np.array([1.0, 0.0, 0.0])  # body frame: x forward, y left, z up
UP = np.array([0.0, 0.0, 1.0])  # the body frame's up
# Rounding bounds, far below any quantity of a plane: a basis is orthonormal to this much, a
# normal shorter than `_TINY_M` (metres) is none, a direction projected to less than
# `_UNIT_FLOOR` of its length lies along the normal, and points whose spread (m^2) is below
# `_TINY_M2` coincide.
_ORTHONORMAL_ATOL = 1e-6
_TINY_M = 1e-12
_UNIT_FLOOR = 1e-6
_TINY_M2 = 1e-16

# A path is line-like when its second principal spread (standard deviation) is below this
# fraction of the first: a 1:4 ellipse of points. A straight stroke drawn in the air by a
# swinging arm bows by about an eighth of its length, which is a spread ratio near 0.1; a circle
# or a polygon has a ratio near 1.
LINE_SPREAD_RATIO = 0.25
# The depth wobble expected of a figure drawn in the air, as a fraction of its size: the sagitta
# of the sphere about the shoulder over a figure about as wide as the arm is long.
DEPTH_TOLERANCE_REL = 0.20


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return v / np.linalg.norm(v)


@dataclass(frozen=True, eq=False)
class DrawingPlane:
    """A drawing plane in the body frame (x forward, y left, z up), metres.

    Oriented to face away from the demonstrator (normal towards +x of the body frame). Its
    in-plane axes are v, the in-plane direction closest to up (+z), and u = normal x v, which is
    the demonstrator's right when the plane faces forward (u = -y for the frontal plane), so
    that (u, v) are the board coordinates of DESIGN.md §4.

    Attributes
    ----------
    origin_m : (3,) a point of the plane (the centroid of the fitted points).
    normal : (3,) unit normal, facing away from the demonstrator (normal . x >= 0).
    u : (3,) unit in-plane axis to the demonstrator's right (-y for the frontal plane).
    v : (3,) unit in-plane axis closest to up (+z).
    line_like : True when the plane was chosen for a line-like path (frontal-most plane that
        contains the line), False when it is the least-squares plane.
    """

    origin_m: NDArray[np.float64]
    normal: NDArray[np.float64]
    u: NDArray[np.float64]
    v: NDArray[np.float64]
    line_like: bool = False

    def __post_init__(self) -> None:
        for name in ("origin_m", "normal", "u", "v"):
            a = np.array(getattr(self, name), dtype=float)
            if a.shape != (3,) or not np.all(np.isfinite(a)):
                raise BadInput(f"a drawing plane's {name} must be a finite 3-vector")
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        basis = np.stack([self.u, self.v, self.normal])
        if not np.allclose(basis @ basis.T, np.eye(len(basis)), atol=_ORTHONORMAL_ATOL):
            raise BadInput("a drawing plane's u, v and normal must be orthonormal")

    @property
    def tilt_deg(self) -> float:
        """Angle between the plane's normal and forward (+x), degrees; 0 for a frontal plane."""
        return float(np.degrees(np.arccos(np.clip(self.normal @ FORWARD, -1.0, 1.0))))

    def project(self, points_m: ArrayLike) -> NDArray[np.float64]:
        """Body-frame points (..., 3) -> plane coordinates (..., 2): (u, v) metres from origin."""
        d = np.asarray(points_m, dtype=float) - self.origin_m
        return np.stack([d @ self.u, d @ self.v], axis=-1)

    def depth(self, points_m: ArrayLike) -> NDArray[np.float64]:
        """Signed distance (...,) of points from the plane along its normal, metres."""
        return (np.asarray(points_m, dtype=float) - self.origin_m) @ self.normal

    def lift(self, uv_m: ArrayLike) -> NDArray[np.float64]:
        """Plane coordinates (..., 2) -> the body-frame points (..., 3) on the plane."""
        uv = np.asarray(uv_m, dtype=float)
        return self.origin_m + uv[..., :1] * self.u + uv[..., 1:2] * self.v


def plane_with_normal(normal: ArrayLike, origin_m: ArrayLike, line_like: bool = False
                      ) -> DrawingPlane:
    """The plane through ``origin_m`` with ``normal`` (flipped to face forward), and its axes.

    v is up (+z) with its normal component removed; if the plane is horizontal, v is forward.
    """
    n = np.asarray(normal, dtype=float)
    if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) < _TINY_M:
        raise BadInput(f"a plane normal must be a finite non-zero 3-vector, got {n}")
    n = _unit(n)
    if n @ FORWARD < 0:
        n = -n
    v = UP - (UP @ n) * n
    if np.linalg.norm(v) < _UNIT_FLOOR:  # a horizontal plane: "up" on it is forward
        v = FORWARD - (FORWARD @ n) * n
    v = _unit(v)
    return DrawingPlane(np.asarray(origin_m, dtype=float), n, np.cross(n, v), v, line_like)


def frontal_plane(origin_m: ArrayLike) -> DrawingPlane:
    """The demonstrator's frontal plane (normal +x, u = -y, v = +z) through ``origin_m``."""
    return plane_with_normal(FORWARD, origin_m)


def per_point(values: ArrayLike | None, n: int, fill: float, what: str) -> NDArray[np.float64]:
    """(n,) values, one a point (``fill`` for each when None); `BadInput` naming ``what`` for
    any other shape."""
    v = np.full(n, fill) if values is None else np.asarray(values, dtype=float)
    if v.shape != (n,):
        raise BadInput(f"{what} must be ({n},), got {v.shape}")
    return v


def fit_plane(points_m: ArrayLike, weights: ArrayLike | None = None,
              depth_tolerance_m: float | None = None) -> DrawingPlane:
    """Fit the drawing plane to points (N, 3) of a hand path (body frame, metres).

    The plane is the least-squares plane of the points (principal component analysis: its
    normal is the direction of least spread; the classical total-least-squares fit, Pearson
    1901, "On lines and planes of closest fit to systems of points in space").

    A line-like path (its second principal spread small against the first,
    `LINE_SPREAD_RATIO`) leaves the plane's tilt about the line undefined: the data say nothing
    about it. Then the plane is the one that contains the line and is closest to frontal (its
    normal is +x with the line's component removed).

    A figure drawn in the air is not flat either: the hand moves on a sphere about the
    shoulder, so a swipe is an arc that bows towards the body, and its own plane is nearly
    horizontal. The fit therefore carries a frontal prior: it minimises
    n'Sn + lambda (1 - (n.x)^2) over unit normals n (S the points' scatter), the least-squares
    criterion plus a price for tilting away from frontal, with lambda the square of the depth
    wobble expected of a flat figure (``depth_tolerance_m``): tilting is worth it only where it
    removes more out-of-plane spread than that. The minimiser is the eigenvector of
    S - lambda x x' with the smallest eigenvalue.

    Parameters
    ----------
    points_m : (N, 3) points; rows with NaN are ignored.
    weights : (N,) optional non-negative weights (e.g. the arc length each point stands for).
    depth_tolerance_m : out-of-plane spread a flat figure may have, the strength of the frontal
        prior (default `DEPTH_TOLERANCE_REL` of the points' extent; 0 for plain least squares).

    Returns
    -------
    DrawingPlane
        The least-squares plane with the frontal prior, or for a line-like path the
        frontal-most plane containing it.

    Raises
    ------
    BadInput
        Fewer than 2 finite points, or points that all coincide.

    >>> t = np.linspace(0, 2 * np.pi, 40)
    >>> circle = np.c_[0.4 + 0 * t, -0.1 * np.cos(t), 0.1 * np.sin(t)]
    >>> fit_plane(circle).normal.round(6).tolist()
    [1.0, 0.0, 0.0]
    """
    p = np.asarray(points_m, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise BadInput(f"plane fit: points must be (N, 3), got shape {p.shape}")
    w = per_point(weights, len(p), 1.0, "plane fit: weights")
    ok = np.all(np.isfinite(p), axis=1) & np.isfinite(w) & (w >= 0)
    p, w = p[ok], w[ok]
    if len(p) < 2 or w.sum() <= 0:
        raise BadInput("plane fit: at least two finite points are needed")
    c = (w[:, None] * p).sum(axis=0) / w.sum()
    d = p - c
    scatter = (w[:, None] * d).T @ d / w.sum()
    spread, axes = np.linalg.eigh(scatter)  # ascending
    if spread[2] <= _TINY_M2:
        raise BadInput("plane fit: all points coincide (the path has zero length)")
    line_dir = axes[:, 2]
    if spread[1] < LINE_SPREAD_RATIO**2 * spread[2]:
        n = FORWARD - (FORWARD @ line_dir) * line_dir
        if np.linalg.norm(n) > _UNIT_FLOOR:
            return plane_with_normal(n, c, line_like=True)
    if depth_tolerance_m is None:
        depth_tolerance_m = DEPTH_TOLERANCE_REL * float(np.linalg.norm(np.ptp(p, axis=0)))
    prior = float(depth_tolerance_m) ** 2
    if not (np.isfinite(prior) and prior >= 0):
        raise BadInput(f"plane fit: the depth tolerance must be >= 0, got {depth_tolerance_m}")
    _, axes = np.linalg.eigh(scatter - prior * np.outer(FORWARD, FORWARD))
    return plane_with_normal(axes[:, 0], c)

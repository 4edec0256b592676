"""Direct least-squares ellipse fitting, and the distance of points from an ellipse.

The fit is Fitzgibbon, Pilu and Fisher's direct method ("Direct least square fitting of
ellipses", IEEE PAMI 21(5), 1999) in the numerically stable form of Halir and Flusser
("Numerically stable direct least squares fitting of ellipses", WSCG 1998): the conic
a x^2 + b xy + c y^2 + d x + e y + f = 0 of least algebraic error under the ellipse constraint
4ac - b^2 = 1. Points are centred and scaled first, so that the fit does not depend on where
the board's origin is. A human circle is rarely round: the ellipse keeps its width-to-height
ratio, as the clean figure must.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

_SAMPLES = 90  # points on the ellipse for the distance (4° steps: < 0.1% of the radius off)
MIN_POINTS = 5  # a conic has five degrees of freedom: fewer points do not fix it
_TINY_M = 1e-9  # points spread by less than this (metres) are one point: no ellipse


@dataclass(frozen=True, eq=False)
class Ellipse:
    """An ellipse: centre (2,), semi-axes (2,) and the rotation (2, 2) whose columns are its
    axes (a proper rotation, so angles measured in its frame turn the same way as on the board).
    """

    centre: NDArray[np.float64]
    semi_axes: NDArray[np.float64]
    rotation: NDArray[np.float64]

    def angles(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """(N,) parameter angle of each point in the ellipse's normalised frame, unwrapped."""
        z = ((points - self.centre) @ self.rotation) / self.semi_axes
        return np.unwrap(np.arctan2(z[:, 1], z[:, 0]))

    def point(self, angle: NDArray[np.float64]) -> NDArray[np.float64]:
        """Points (K, 2) at parameter angles (K,)."""
        local = np.stack([self.semi_axes[0] * np.cos(angle),
                          self.semi_axes[1] * np.sin(angle)], axis=-1)
        return self.centre + local @ self.rotation.T

    def distance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """(N,) distance from each point to the ellipse, metres."""
        ring = self.point(np.linspace(0.0, 2 * np.pi, _SAMPLES, endpoint=False))
        return np.min(np.linalg.norm(points[:, None, :] - ring[None], axis=2), axis=1)

    @property
    def perimeter(self) -> float:
        """Ramanujan's approximation of the perimeter, metres."""
        a, b = float(self.semi_axes[0]), float(self.semi_axes[1])
        h = ((a - b) / (a + b)) ** 2
        return float(np.pi * (a + b) * (1 + 3 * h / (10 + np.sqrt(4 - 3 * h))))


def fit_ellipse(points: NDArray[np.float64]) -> Ellipse | None:
    """The direct least-squares ellipse through points (N >= 5, 2), or None if there is none
    (collinear or too few points, or the best conic is not an ellipse)."""
    p = np.asarray(points, dtype=float)
    if len(p) < MIN_POINTS:
        return None
    centre0 = p.mean(axis=0)
    scale = float(np.max(p.std(axis=0)))
    if not scale > _TINY_M:
        return None
    x, y = ((p - centre0) / scale).T
    d1 = np.stack([x * x, x * y, y * y], axis=1)
    d2 = np.stack([x, y, np.ones_like(x)], axis=1)
    s1, s2, s3 = d1.T @ d1, d1.T @ d2, d2.T @ d2
    try:
        t = -np.linalg.solve(s3, s2.T)
        m = s1 + s2 @ t
        m = np.array([m[2] / 2, -m[1], m[0] / 2])  # C1^-1 M for C1 = [[0,0,2],[0,-1,0],[2,0,0]]
        _, vecs = np.linalg.eig(m)
    except np.linalg.LinAlgError:
        return None
    vecs = np.real(vecs)
    ellipse = 4 * vecs[0] * vecs[2] - vecs[1] ** 2 > 0
    if not np.any(ellipse):
        return None
    a, b, c = vecs[:, int(np.flatnonzero(ellipse)[0])]
    d, e, f = t @ np.array([a, b, c])
    den = b * b - 4 * a * c
    cx, cy = (2 * c * d - b * e) / den, (2 * a * e - b * d) / den
    form = np.array([[a, b / 2], [b / 2, c]])
    value = a * cx * cx + b * cx * cy + c * cy * cy + d * cx + e * cy + f
    eig, rot = np.linalg.eigh(form)
    if np.any(-value / eig <= 0):
        return None
    if np.linalg.det(rot) < 0:
        rot[:, 1] = -rot[:, 1]
    return Ellipse(centre0 + scale * np.array([cx, cy]), scale * np.sqrt(-value / eig), rot)

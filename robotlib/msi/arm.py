"""The two-joint planar arm of the MSI toy world, and the 2-D frames the robots live in.

Owns: `Pose2D` (a robot's or the board's pose in a parent frame) and the arm's kinematics
(forward, inverse, Jacobian, joint limits). Both robots of the toy world (thesis §4.4, Fig. 4.7)
carry the same arm, as in Oztop, Wolpert & Kawato (2005), "Mental state inference using visual
control parameters", Cognitive Brain Research 22: the watcher reuses its own arm model to
simulate the actor.

Frames: a robot's body frame has its origin at the shoulder, x pointing forward (towards the
board) and y to the robot's left. Joint 1 (shoulder) is measured from body x, joint 2 (elbow)
from the upper arm; both counter-clockwise, in radians. All functions broadcast over leading
axes: ``theta`` has shape (..., 2) and points have shape (..., 2), in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Pose2D:
    """A frame's pose in its parent frame: origin (x_m, y_m) and heading of its x axis (rad)."""

    x_m: float
    y_m: float
    heading_rad: float

    def _rotation(self) -> FloatArray:
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        return np.array([[c, -s], [s, c]])

    def to_parent(self, p_local: ArrayLike) -> FloatArray:
        """Points (..., 2) in this frame -> the parent frame."""
        p = np.asarray(p_local, dtype=float)
        return p @ self._rotation().T + np.array([self.x_m, self.y_m])

    def to_local(self, p_parent: ArrayLike) -> FloatArray:
        """Points (..., 2) in the parent frame -> this frame."""
        p = np.asarray(p_parent, dtype=float)
        return (p - np.array([self.x_m, self.y_m])) @ self._rotation()

    def relative_to(self, other: Pose2D) -> Pose2D:
        """This pose expressed in the frame of `other` (both given in the same parent).

        >>> a = Pose2D(1.0, 0.0, 0.0).relative_to(Pose2D(0.0, 0.0, math.pi / 2))
        >>> [round(v, 9) for v in (a.x_m, a.y_m, a.heading_rad)]
        [0.0, -1.0, -1.570796327]
        """
        x, y = other.to_local([self.x_m, self.y_m])
        heading = math.remainder(self.heading_rad - other.heading_rad, math.tau)
        return Pose2D(float(x), float(y), heading)


@dataclass(frozen=True)
class ArmGeometry:
    """Link lengths (m) and joint limits (rad) of the two-joint arm.

    The elbow bends one way only (0 < elbow < pi), so every reachable point has one inverse.
    """

    upper_m: float = 0.50
    lower_m: float = 0.45
    shoulder_limits_rad: tuple[float, float] = (math.radians(-150.0), math.radians(150.0))
    elbow_limits_rad: tuple[float, float] = (math.radians(1.0), math.radians(165.0))

    def __post_init__(self) -> None:
        if not (self.upper_m > 0 and self.lower_m > 0):
            raise BadInput(f"arm links must be positive, got {self.upper_m}, {self.lower_m}")
        for name, (lo, hi) in (("shoulder", self.shoulder_limits_rad),
                               ("elbow", self.elbow_limits_rad)):
            if not lo < hi:
                raise BadInput(f"{name} limits must be increasing, got ({lo}, {hi})")
        if self.elbow_limits_rad[0] < 0 or self.elbow_limits_rad[1] > math.pi:
            raise BadInput("elbow limits must lie within [0, pi] (one elbow branch)")

    @property
    def lower_limits(self) -> FloatArray:
        return np.array([self.shoulder_limits_rad[0], self.elbow_limits_rad[0]])

    @property
    def upper_limits(self) -> FloatArray:
        return np.array([self.shoulder_limits_rad[1], self.elbow_limits_rad[1]])


def forward(geom: ArmGeometry, theta: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Joint angles (..., 2) -> (elbow, hand) points (..., 2) in the body frame.

    >>> e, h = forward(ArmGeometry(upper_m=1.0, lower_m=1.0), [0.0, math.pi / 2])
    >>> e.round(9).tolist(), h.round(9).tolist()
    ([1.0, 0.0], [1.0, 1.0])
    """
    t = np.asarray(theta, dtype=float)
    a1 = t[..., 0]
    a12 = a1 + t[..., 1]
    elbow = np.stack([geom.upper_m * np.cos(a1), geom.upper_m * np.sin(a1)], axis=-1)
    hand = elbow + np.stack([geom.lower_m * np.cos(a12), geom.lower_m * np.sin(a12)], axis=-1)
    return elbow, hand


def hand_position(geom: ArmGeometry, theta: ArrayLike) -> FloatArray:
    """Joint angles (..., 2) -> hand point (..., 2) in the body frame (m)."""
    return forward(geom, theta)[1]


def jacobian(geom: ArmGeometry, theta: ArrayLike) -> FloatArray:
    """d(hand)/d(theta), shape (..., 2, 2): rows are (x, y), columns the joints."""
    t = np.asarray(theta, dtype=float)
    a1 = t[..., 0]
    a12 = a1 + t[..., 1]
    s1, c1 = geom.upper_m * np.sin(a1), geom.upper_m * np.cos(a1)
    s12, c12 = geom.lower_m * np.sin(a12), geom.lower_m * np.cos(a12)
    row_x = np.stack([-s1 - s12, -s12], axis=-1)
    row_y = np.stack([c1 + c12, c12], axis=-1)
    return np.stack([row_x, row_y], axis=-2)


def clip_to_limits(geom: ArmGeometry, theta: ArrayLike) -> FloatArray:
    """Joint angles (..., 2) clamped to the joint limits."""
    return np.clip(np.asarray(theta, dtype=float), geom.lower_limits, geom.upper_limits)


def inverse(geom: ArmGeometry, hand: ArrayLike) -> FloatArray:
    """Hand point(s) (..., 2) in the body frame -> joint angles (..., 2), the positive-elbow branch.

    Points beyond the reach (or inside the inner dead zone) are pulled onto its boundary, and the
    result is clamped to the joint limits, so the answer is always a legal posture; callers that
    need exactness check ``hand_position(inverse(p))`` themselves.

    >>> g = ArmGeometry()
    >>> t = np.array([0.3, 1.2])
    >>> bool(np.allclose(inverse(g, hand_position(g, t)), t))
    True
    """
    p = np.asarray(hand, dtype=float)
    if p.shape[-1:] != (2,):
        raise BadInput(f"hand points must have shape (..., 2), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise BadInput("hand points must be finite")
    l1, l2 = geom.upper_m, geom.lower_m
    d = np.linalg.norm(p, axis=-1)
    d_min = abs(l1 - l2) + 1e-9
    d_c = np.clip(d, d_min, l1 + l2 - 1e-9)
    cos_e = np.clip((d_c**2 - l1**2 - l2**2) / (2 * l1 * l2), -1.0, 1.0)
    elbow = np.arccos(cos_e)
    shoulder = np.arctan2(p[..., 1], p[..., 0]) - np.arctan2(
        l2 * np.sin(elbow), l1 + l2 * np.cos(elbow)
    )
    shoulder = np.remainder(shoulder + np.pi, 2 * np.pi) - np.pi
    return clip_to_limits(geom, np.stack([shoulder, elbow], axis=-1))

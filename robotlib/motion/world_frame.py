"""A recorded arm in the world frame: the hand where it went, retargeted onto the puppet's arm.

The body frame (`body_frame`) gives the arm's posture relative to the torso of each sample,
which is what the joints level imitates. A drawing, though, is made in the world: the board
does not turn when the torso does. In recordings the torso turns and the sensor's shoulder and
elbow wander (the README's measured figures), so the hand path relative to the moving shoulder
is not where the hand went. `arm_directions_in_world` therefore keeps the hand, in the
performer's mean stance, and lets the puppet's fixed segments reach it; a performer who turns
or walks is refused (use the body frame).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.motion.body_frame import body_axes
from robotlib.motion.roles import RolePoints

#: The frames a recorded arm can be expressed in: the torso of each sample, or the world.
FRAMES = ("body", "world")
MAX_STANCE_TURN_DEG = 60.0  # a performer facing one way turns less than this from the mean
MAX_SHOULDER_TRAVEL_REL = 1.0  # ... and does not walk: the shoulder stays within an arm
_DEGENERATE = 1e-9


def stance_axes(axes: NDArray[np.float64]) -> NDArray[np.float64]:
    """The mean orientation (3, 3) of body axes (N, 3, 3) (rows forward, left, up; NaN rows
    ignored): the rotation nearest their element-wise mean (the chordal mean)."""
    a = np.asarray(axes, dtype=float)
    ok = np.all(np.isfinite(a), axis=(-2, -1))
    if not np.any(ok):
        raise BadInput("no sample has a valid body frame")
    u, _, vt = np.linalg.svd(a[ok].mean(axis=0))
    r = u @ vt
    if np.linalg.det(r) < 0:  # the nearest proper rotation
        u[:, -1] *= -1
        r = u @ vt
    return np.asarray(r)


def turn_from(axes: NDArray[np.float64], stance: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation angle (N,) in degrees from ``stance`` (3, 3) to each sample's axes (N, 3, 3)."""
    rel = np.einsum("nij,kj->nik", axes, stance)
    cos = (np.trace(rel, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.asarray(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def reach_elbow(wrist: NDArray[np.float64], elbow_hint: NDArray[np.float64],
                segments_m: tuple[float, float]
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The elbow and the wrist reached ((N, 3) each) by an arm of ``segments_m`` (upper, fore)
    from the shoulder at the origin towards ``wrist`` (N, 3), on the side of ``elbow_hint``
    (N, 3) about the shoulder-wrist line. A wrist beyond reach (or nearer than |upper - fore|)
    is moved along its line to the nearest reachable distance; a hint on the line leaves the
    elbow below it (then forward)."""
    l1, l2 = segments_m
    d = np.linalg.norm(wrist, axis=1, keepdims=True)
    axis = wrist / np.maximum(d, _DEGENERATE)
    d = np.clip(d, abs(l1 - l2), l1 + l2)
    along = (l1**2 - l2**2 + d**2) / (2.0 * np.maximum(d, _DEGENERATE))
    radius = np.sqrt(np.maximum(l1**2 - along**2, 0.0))
    side = np.zeros_like(wrist)
    for fallback in (elbow_hint, np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])):
        h = np.broadcast_to(fallback, wrist.shape)
        p = h - np.sum(h * axis, axis=1, keepdims=True) * axis
        n = np.linalg.norm(p, axis=1, keepdims=True)
        todo = (np.linalg.norm(side, axis=1, keepdims=True) == 0) & (n > 1e-6)
        side = np.where(todo, p / np.maximum(n, _DEGENERATE), side)
    return np.asarray(along * axis + radius * side), np.asarray(d * axis)


def arm_directions_in_world(points: RolePoints, segments_m: tuple[float, float],
                            source: str = "recording"
                            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Upper-arm and forearm unit directions (each (N, 3)) of the puppet's arm of
    ``segments_m`` whose hand follows the recorded wrist in the stance frame (below);
    NaN where a point is missing.

    Raises
    ------
    BadInput
        No valid sample; a performer who turns or walks (no one stance); a wrist that never
        leaves the shoulder.

    The world frame therefore keeps the hand (the puppet is DESIGN.md §5's demonstrator):

    - the **stance** is the performer's mean body frame over the clip (the rotation nearest the
      mean of the per-sample axes) and the mean position of the right shoulder;
    - the wrist is taken relative to the stance shoulder, in the stance axes, and scaled so that
      its farthest sample is the puppet's full reach (a rigid arm cannot reach further);
    - the puppet's fixed segments then reach that point: the elbow lies on the circle the two
      lengths allow, on the side of the recorded elbow (its swivel about the shoulder-wrist line).

    A performer who turns or walks has no one stance: beyond `MAX_STANCE_TURN_DEG` from the mean
    orientation, or a shoulder travelling more than `MAX_SHOULDER_TRAVEL_REL` of the arm's length
    from its mean, the world frame is refused (use the body frame).
    """
    l1, l2 = (float(x) for x in segments_m)
    if not (np.isfinite(l1) and np.isfinite(l2) and l1 > 0 and l2 > 0):
        raise BadInput(f"segment lengths must be finite and > 0, got {segments_m!r}")
    rs, re, rw = (np.asarray(p, dtype=float)
                  for p in (points.right_shoulder, points.right_elbow, points.right_wrist))
    axes = body_axes(rs, points.left_shoulder, points.pelvis)
    ok = (np.all(np.isfinite(axes), axis=(-2, -1)) & np.all(np.isfinite(rs), axis=1)
          & np.all(np.isfinite(re), axis=1) & np.all(np.isfinite(rw), axis=1))
    if not np.any(ok):
        raise BadInput(f"{source}: no sample has the arm and the body frame")
    stance = stance_axes(axes[ok])
    turn = turn_from(axes[ok], stance)
    if turn.max() > MAX_STANCE_TURN_DEG:
        raise BadInput(f"{source}: the performer turns by {turn.max():.0f} deg from their mean "
                       f"stance (the world frame allows {MAX_STANCE_TURN_DEG:.0f}); a performer "
                       f"who turns or walks needs the body frame")
    shoulder = rs[ok].mean(axis=0)
    arm_m = float(np.median(np.linalg.norm(re[ok] - rs[ok], axis=1)
                            + np.linalg.norm(rw[ok] - re[ok], axis=1)))
    travel = float(np.max(np.linalg.norm(rs[ok] - shoulder, axis=1)))
    if travel > MAX_SHOULDER_TRAVEL_REL * arm_m:
        raise BadInput(f"{source}: the shoulder travels {travel:.2f} m from its mean, more than "
                       f"{MAX_SHOULDER_TRAVEL_REL:g} of the arm ({arm_m:.2f} m); a performer "
                       f"who walks needs the body frame")
    wrist = (rw[ok] - shoulder) @ stance.T
    reach = float(np.max(np.linalg.norm(wrist, axis=1)))
    if reach <= _DEGENERATE:
        raise BadInput(f"{source}: the wrist never leaves the shoulder")
    wrist *= (l1 + l2) / reach
    elbow, wrist = reach_elbow(wrist, (re[ok] - rs[ok]) @ stance.T, (l1, l2))
    upper = np.full(rs.shape, np.nan)
    lower = np.full(rs.shape, np.nan)
    upper[ok] = elbow / l1
    lower[ok] = (wrist - elbow) / l2
    return upper, lower

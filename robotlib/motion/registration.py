"""A registration prelude for any arm motion: hold the arm stretched out, then move smoothly
to the motion's first pose.

The thesis's perception (section 4.6.1; DESIGN.md §4) registers each segment's image length
Lmax as the mean over the first 10 frames, with the arm stretched out in the image plane.
`with_registration` prepends those frames (both segments along ``pose``, by default straight
out to the demonstrator's right, r = q = 0) and a transition in which each segment turns along
the great circle (slerp) to its first direction, eased by smoothstep 3s^2 - 2s^3 so that it
starts and stops at rest.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.motion.records import ArmMotion

REGISTRATION_FRAMES = 10  # the thesis's Lmax averaging window
STRETCHED_RIGHT = (0.0, -1.0, 0.0)  # body frame: out to the demonstrator's right, r = q = 0


def slerp(a: ArrayLike, b: ArrayLike, s: ArrayLike) -> NDArray[np.float64]:
    """Unit directions along the great circle from a to b (each (3,)) at fractions s (K,).

    For opposite directions the turn goes through the direction closest to forward (+x).
    """
    av = np.asarray(a, float) / np.linalg.norm(a)
    bv = np.asarray(b, float) / np.linalg.norm(b)
    sv = np.asarray(s, float)[:, None]
    axis = np.cross(av, bv)
    sin_t, cos_t = np.linalg.norm(axis), float(av @ bv)
    theta = np.arctan2(sin_t, cos_t)
    if sin_t < 1e-12:
        if cos_t > 0:
            return np.repeat(av[None], len(sv), axis=0)
        ref = np.array([1.0, 0.0, 0.0]) if abs(av[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
        axis = np.cross(av, ref)
    axis = axis / np.linalg.norm(axis)
    perp = np.cross(axis, av)  # a turned a quarter towards b
    return np.cos(sv * theta) * av + np.sin(sv * theta) * perp


def with_registration(
    motion: ArmMotion,
    hold_frames: int = REGISTRATION_FRAMES,
    transition_s: float = 1.0,
    pose: ArrayLike = STRETCHED_RIGHT,
) -> ArmMotion:
    """``motion`` preceded by ``hold_frames`` frames in ``pose`` and a ``transition_s`` move."""
    if int(hold_frames) != hold_frames or hold_frames < 1:
        raise BadInput(f"hold_frames must be a positive whole number, got {hold_frames}")
    if not (np.isfinite(transition_s) and transition_s >= 0):
        raise BadInput(f"transition_s must be >= 0 seconds, got {transition_s}")
    pose_v = np.asarray(pose, dtype=float)
    if pose_v.shape != (3,) or not np.all(np.isfinite(pose_v)) or np.linalg.norm(pose_v) < 1e-9:
        raise BadInput(f"the registration pose must be a finite non-zero 3-vector, got {pose_v}")
    pose_v = pose_v / np.linalg.norm(pose_v)
    hold = np.repeat(pose_v[None], int(hold_frames), axis=0)
    n_move = int(round(transition_s * motion.fps))
    s = np.arange(1, n_move + 1) / (n_move + 1)
    eased = 3 * s**2 - 2 * s**3
    upper = np.concatenate([hold, slerp(pose_v, motion.upper[0], eased), motion.upper])
    lower = np.concatenate([hold, slerp(pose_v, motion.lower[0], eased), motion.lower])
    n_new = len(hold) + n_move
    wrist = None
    if motion.wrist_board_m is not None:
        wrist = np.concatenate([np.full((n_new, 2), np.nan), motion.wrist_board_m])
    gaps = None
    if motion.gap_filled is not None:
        gaps = np.concatenate([np.zeros(n_new, dtype=bool), motion.gap_filled])
    times = np.arange(len(upper)) / motion.fps
    return ArmMotion(
        times,
        upper,
        lower,
        f"{motion.source} +registration",
        motion.fps,
        wrist_board_m=wrist,
        registration_frames=int(hold_frames),
        gap_filled=gaps,
    )

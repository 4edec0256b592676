"""The inverse nets' inputs and the arm's singular directions (thesis 4.6.2.2, DESIGN.md §7).

A segment's (r, q) enters a net as its unit direction in V (no wrap at ±180°, no pole at
q = ±90°); the shoulder joints enter nets 2-3 as sin and cos. The shoulder pitch is undefined
when the upper arm lies along the pitch axis; the elbow yaw when the forearm lies along the yaw
axis. `robotlib.inverse.nets` keeps training data away from both and handles them at run time.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.robots import Arm
from vision.stick_figure import angle_between_deg, stick_directions


def present_rows(a: NDArray[np.float64], what: str) -> NDArray[np.bool_]:
    """Which frames (rows) of a sequence are present: a missing frame is NaN in every column.

    A partly NaN row or an infinite value is a BadInput naming ``what`` (e.g. "joint").
    """
    nan = np.isnan(a)
    partial = nan.any(axis=1) & ~nan.all(axis=1)
    if partial.any():
        raise BadInput(f"{what} frame {int(np.flatnonzero(partial)[0])} is partly NaN; a missing "
                       "frame must be NaN in every column")
    if np.isinf(a).any():
        raise BadInput(f"the {what} sequence contains infinite angles")
    return np.asarray(~nan.any(axis=1))


def check_sticks(stick: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Validate stick figures (N, 4) or (4,); returns them as (N, 4) and which rows are present.

    A row of NaN is a frame without a perceived figure; a partly NaN row or an infinite value
    is a BadInput.
    """
    s = np.asarray(stick, dtype=float)
    if s.ndim == 1:
        s = s[None, :]
    if s.ndim != 2 or s.shape[1] != 4:
        raise BadInput(f"stick figures are (N, 4) arrays (r1, q1, r2, q2), got shape {s.shape}")
    return s, present_rows(s, "stick figure")


def pitch_axis(arm: Arm) -> NDArray[np.float64]:
    return np.asarray(arm.joints[0].axis, dtype=float) / np.linalg.norm(arm.joints[0].axis)


def yaw_axis_from_joints(arm: Arm, shoulder_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """The elbow-yaw axis in V (n, 3) for shoulder joints (n, 2): the forearm's direction at
    elbow yaw = elbow roll = 0, from the forward model."""
    q = np.zeros((len(shoulder_rad), 4))
    q[:, :2] = shoulder_rad
    p = arm.points(q)
    d = p["wrist"] - p["elbow"]
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def yaw_axis_from_figure(upper: NDArray[np.float64], pitch_rad: NDArray[np.float64],
                         delta_rad: float) -> NDArray[np.float64]:
    """The elbow-yaw axis in V (n, 3) from the upper-arm direction and the shoulder pitch.

    On a Nao arm the upper arm is the yaw axis turned by the elbow offset's angle δ about the
    roll axis ``Ry(pitch) ẑ`` (`robotlib.inverse.closed_form`), so turning it back needs only the
    pitch; at δ = 0 (V3.2) the axis is the upper arm itself, whatever the pitch.
    """
    n = np.stack([np.sin(pitch_rad), np.zeros_like(pitch_rad), np.cos(pitch_rad)], axis=-1)
    return upper * np.cos(-delta_rad) + np.cross(n, upper) * np.sin(-delta_rad)


def shoulder_singular_deg(arm: Arm, upper: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angle (deg) between the upper-arm direction(s) (n, 3) and the pitch axis line."""
    a = angle_between_deg(upper, pitch_axis(arm))
    return np.minimum(a, 180.0 - a)


def elbow_singular_deg(axis: NDArray[np.float64], lower: NDArray[np.float64]
                       ) -> NDArray[np.float64]:
    """Angle (deg) between the forearm direction(s) (n, 3) and the elbow-yaw axis (n, 3)."""
    return angle_between_deg(lower, axis)


def shoulder_features(stick: NDArray[np.float64]) -> NDArray[np.float64]:
    """Net 1's inputs (n, 3): the upper-arm unit direction."""
    return stick_directions(stick)[:, 0]


def elbow_features(stick: NDArray[np.float64], shoulder_rad: NDArray[np.float64]
                   ) -> NDArray[np.float64]:
    """Nets 2-3's inputs (n, 7): forearm direction, sin and cos of (pitch, roll)."""
    return np.concatenate([stick_directions(stick)[:, 1], np.sin(shoulder_rad),
                           np.cos(shoulder_rad)], axis=1)

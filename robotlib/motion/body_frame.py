"""The demonstrator's body frame, and the arm directions expressed in it (DESIGN.md §5).

Per frame, from the shoulders and the pelvis of a recording in any world frame:

- up = unit(shoulder centre - pelvis), with shoulder centre the mean of both shoulders;
- left = unit(left shoulder - right shoulder), with its component along up removed;
- forward = left x up, so that (forward, left, up) is right-handed like the view frame V.

A performer facing the sensor, as in UTD-MHAD, then has forward towards the sensor. The upper
arm (shoulder -> elbow) and forearm (elbow -> wrist) directions are rotated into this frame, so
a clip recorded facing any direction gives the same directions.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robotlib.motion.roles import RolePoints

_MIN_LENGTH_M = 1e-6  # shorter segments or shoulder spans are degenerate (missing) samples


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > _MIN_LENGTH_M, v / n, np.nan)


def body_axes(
    right_shoulder: NDArray[np.float64],
    left_shoulder: NDArray[np.float64],
    pelvis: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Body-frame axes per frame, (N, 3, 3): rows forward, left, up in world coordinates.

    Row-stacked, the matrix maps a world vector w to body coordinates ``R @ w``. Frames where a
    point is missing (NaN) or the geometry is degenerate give NaN rows.
    """
    rs, ls, pv = (np.asarray(p, dtype=float) for p in (right_shoulder, left_shoulder, pelvis))
    up = _unit(0.5 * (rs + ls) - pv)
    across = ls - rs
    left = _unit(across - np.sum(across * up, axis=-1, keepdims=True) * up)
    forward = np.cross(left, up)
    axes = np.stack([forward, left, up], axis=-2)
    axes[~np.all(np.isfinite(axes), axis=(-2, -1))] = np.nan  # a frame is valid or not at all
    return axes


def arm_directions_in_body(points: RolePoints) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Upper-arm and forearm unit directions (each (N, 3)) in the body frame; NaN if missing."""
    axes = body_axes(points.right_shoulder, points.left_shoulder, points.pelvis)
    shoulder, elbow, wrist = (np.asarray(p, float) for p in
                              (points.right_shoulder, points.right_elbow, points.right_wrist))
    upper_w = _unit(elbow - shoulder)
    lower_w = _unit(wrist - elbow)
    upper = np.einsum("nij,nj->ni", axes, upper_w)
    lower = np.einsum("nij,nj->ni", axes, lower_w)
    return upper, lower

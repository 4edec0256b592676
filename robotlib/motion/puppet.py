"""The demonstrator puppet's inverse: arm directions -> its four joints, exactly.

The puppet (robotlib/robots/data/demonstrator.toml) is built so that its shoulder elevation and
flexion are the upper arm's stick angles r1 and q1. The twist then turns the elbow's plane so
the forearm lies in it, and the elbow flexion is the angle between the segments. Where the
forearm is parallel to the upper arm the twist is free; it keeps its previous value.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.robots import Arm
from robotlib.robots.kinematics import axis_rotation
from vision.stick_figure import direction_to_rq

PARALLEL_EPS = 1e-9


def puppet_joints(arm: Arm, upper: ArrayLike, lower: ArrayLike) -> NDArray[np.float64]:
    """Unit directions (N, 3) of the upper arm and forearm in the body frame -> joints (N, 4)."""
    u = np.atleast_2d(np.asarray(upper, dtype=float))
    lo = np.atleast_2d(np.asarray(lower, dtype=float))
    if u.shape != lo.shape or u.shape[-1] != 3:
        raise BadInput(f"upper and lower directions must both be (N, 3), got {u.shape}, "
                       f"{lo.shape}")
    elev_axis, flex_axis, twist_axis, elbow_axis = (j.axis for j in arm.joints)
    rq = direction_to_rq(u)
    r1, q1 = rq[:, 0], rq[:, 1]
    # forearm direction in the frame after elevation and flexion, before the twist
    a = axis_rotation(elev_axis, r1) @ axis_rotation(flex_axis, q1)
    d = np.einsum("nji,nj->ni", a, lo)
    out = np.zeros((len(u), 4))
    twist = 0.0
    for i in range(len(u)):
        x, y, z = d[i]
        # the twist about the arm axis (-y) that brings the forearm into the local x-y plane
        if np.hypot(x, z) > PARALLEL_EPS:
            twist = float(np.arctan2(z, x))
            if twist_axis[1] > 0:
                twist = -twist
        elbow = float(np.arctan2(np.hypot(x, z), -y))
        out[i] = (r1[i], q1[i], twist, elbow if elbow_axis[2] > 0 else -elbow)
    return out

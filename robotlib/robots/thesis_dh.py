"""The thesis's Denavit–Hartenberg model of the Nao right arm (thesis Table A.1).

Transcribed from the table, not from the Appendix A matrices, which carry typos (DESIGN.md §9);
`thesis_dh_points` has the table. It reproduces the Nao V3.2 right arm exactly (to rounding;
tests/test_robots.py) once two conventions the thesis leaves unsaid are fixed, which
`naoqi_to_torso` applies: its base frame is the torso frame turned by -90° about x, and its
rolls count the other way from NAOqi's. It has no elbow offset, so it does not match V5.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

HALF_PI = np.pi / 2
# (alpha, a_is_L2, theta offset, d_is_L1) per row of Table A.1
TABLE_A1 = (
    (-HALF_PI, False, 0.0, False),
    (HALF_PI, False, HALF_PI, False),
    (HALF_PI, False, np.pi, True),
    (HALF_PI, False, HALF_PI, False),
    (-HALF_PI, True, 0.0, False),
)


def _dh(theta: NDArray, d: float, a: float, alpha: float) -> NDArray:
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    t = np.zeros((*np.shape(theta), 4, 4))
    t[..., 0, 0], t[..., 0, 1], t[..., 0, 2], t[..., 0, 3] = ct, -st * ca, st * sa, a * ct
    t[..., 1, 0], t[..., 1, 1], t[..., 1, 2], t[..., 1, 3] = st, ct * ca, -ct * sa, a * st
    t[..., 2, 1], t[..., 2, 2], t[..., 2, 3] = sa, ca, d
    t[..., 3, 3] = 1.0
    return t


def thesis_dh_points(q: ArrayLike, upper_m: float, lower_m: float) -> dict[str, NDArray]:
    """Elbow and wrist relative to the shoulder (torso axes), metres, for joints q (..., 4).

    Standard DH: ``T_i = Rz(θ_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)``, with

    ====  =====  ====  ===========  ====
     i     α_i    a_i   θ_i          d_i
    ====  =====  ====  ===========  ====
     1    -π/2    0     j1           0
     2     π/2    0     π/2 + j2     0
     3     π/2    0     π + j3       L1
     4     π/2    0     π/2 + j4     0
     5    -π/2    L2    0            0
    ====  =====  ====  ===========  ====

    j1..j4 are shoulder pitch, shoulder roll, elbow yaw and elbow roll. The elbow is the origin of
    frame 3 and the wrist the origin of frame 5, in the DH base frame at the shoulder.
    """
    q = np.asarray(q, dtype=float)
    joints = [q[..., 0], q[..., 1], q[..., 2], q[..., 3], np.zeros(q.shape[:-1])]
    t = np.broadcast_to(np.eye(4), (*q.shape[:-1], 4, 4))
    frames = []
    for j, (alpha, a_l2, offset, d_l1) in zip(joints, TABLE_A1, strict=True):
        t = t @ _dh(j + offset, upper_m if d_l1 else 0.0, lower_m if a_l2 else 0.0, alpha)
        frames.append(t)
    return {"elbow": frames[2][..., :3, 3], "wrist": frames[4][..., :3, 3]}


# The DH base frame expressed in the torso frame: a -90° turn about x.
BASE_IN_TORSO = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
# NAOqi joint signs -> the table's (its rolls count the other way)
NAOQI_SIGNS = np.array([1.0, -1.0, 1.0, -1.0])


def naoqi_to_torso(q_naoqi: ArrayLike, upper_m: float, lower_m: float) -> dict[str, NDArray]:
    """Elbow and wrist relative to the shoulder in torso axes, for NAOqi joint angles."""
    pts = thesis_dh_points(np.asarray(q_naoqi, dtype=float) * NAOQI_SIGNS, upper_m, lower_m)
    return {k: v @ BASE_IN_TORSO.T for k, v in pts.items()}

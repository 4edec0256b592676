"""Closed-form inverse of a Nao-like arm: stick figure -> four joints, honouring the limits.

The arm is shoulder pitch (about y) -> shoulder roll (z) -> elbow yaw (x) -> elbow roll (z), as
the Nao's (DESIGN.md §5). `ClosedFormInverse` solves each joint in turn (its docstring has the
equations); outside the reachable set each joint is clamped and the next solved for the clamped
ones (the nearest reachable figure joint by joint, flagged), and at a singular configuration
(thesis 4.6.2.2) the undefined joint keeps its previous value (flagged singular).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.robots import Arm
from vision.stick_figure import stick_directions

SINGULAR_COS = np.sin(np.radians(1.0))  # within 1° of a singular direction


@dataclass(frozen=True)
class InverseResult:
    """Joints (N, 4) in radians, and per frame: reachable, clamped joints, singular flags."""

    q: NDArray[np.float64]
    clamped: NDArray[np.bool_]  # (N, 4): the joint sat at a limit
    shoulder_singular: NDArray[np.bool_]  # (N,)
    elbow_singular: NDArray[np.bool_]  # (N,)

    @property
    def reachable(self) -> NDArray[np.bool_]:
        # numpy's stubs type any(axis=...) as bool | ndarray; on a 2-D array it is an array
        return cast(NDArray[np.bool_], ~self.clamped.any(axis=1))


def _rot_y(a: NDArray) -> NDArray:
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1),
                     np.stack([-s, z, c], -1)], -2)


def _rot_z(a: NDArray) -> NDArray:
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1),
                     np.stack([z, z, o], -1)], -2)


class ClosedFormInverse:
    """The exact inverse of a Nao arm's stick figure; the accuracy limit for learned models.

    Its upper-arm direction is ``d1 = Ry(pitch) Rz(roll + δ) x̂``, where δ is the angle of the
    elbow offset in the upper-arm frame (0 on V3.2, -8.1° on V5), and its forearm direction in the
    upper-arm frame is ``Rx(yaw) Rz(eroll) x̂``. So:

    - ``roll = asin(d1·y) - δ``, ``pitch = atan2(-d1·z, d1·x)``, or, where that leaves the limits,
      the other branch ``roll' = ±π - roll - 2δ``, ``pitch' = pitch + π`` (V3.2's roll reaches
      -94.5°);
    - ``eroll = ±acos(d2_local·x)`` (the sign of the arm's elbow-roll range), and ``yaw =
      atan2(±d2_local·z, ±d2_local·y)``.

    Outside the reachable set each joint is clamped to its limit and the next joint is solved for
    the clamped ones; every step maximises the cosine to the wanted direction, so the result is the
    nearest reachable figure joint by joint (not jointly optimal), and it is flagged.

    Singular configurations (thesis 4.6.2.2): the shoulder pitch is undefined when the upper arm
    lies along the pitch axis (±y, ``|cos(roll + δ)|`` small) and the elbow yaw when the forearm is
    parallel to the upper arm (``eroll`` near 0). There the joint keeps its previous value (or 0),
    and the frame is flagged singular.
    """

    def __init__(self, arm: Arm) -> None:
        axes = [j.axis for j in arm.joints]
        if len(axes) != 4 or [tuple(np.abs(a)) for a in axes] != [(0, 1, 0), (0, 0, 1),
                                                                   (1, 0, 0), (0, 0, 1)]:
            raise BadInput(f"{arm.robot.name} {arm.name}: the closed form needs a Nao-like arm "
                           "(pitch y, roll z, yaw x, roll z)")
        if any(a != (abs(a[0]), abs(a[1]), abs(a[2])) for a in axes):
            raise BadInput("the closed form assumes positive joint axes, as on the Nao")
        self.arm = arm
        elbow = arm.joints[2].origin[:3, 3]
        if abs(elbow[2]) > 1e-12 or np.any(np.abs(arm.joints[3].origin[:3, 3]) > 1e-12):
            raise BadInput("the closed form assumes the elbow offset lies in the x-y plane")
        self.delta = float(np.arctan2(elbow[1], elbow[0]))
        self.limits = arm.limits
        self.elbow_sign = 1.0 if self.limits[3].mean() > 0 else -1.0

    def _with_shoulder(self, pitch: float, roll: float, d2: NDArray, prev: NDArray
                       ) -> tuple[NDArray, NDArray, bool]:
        """Clamp the shoulder, then solve the elbow for the forearm direction d2."""
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        pitch_c, roll_c = np.clip(pitch, lo[0], hi[0]), np.clip(roll, lo[1], hi[1])
        r_upper = _rot_y(np.array(pitch_c)) @ _rot_z(np.array(roll_c))
        loc = r_upper.T @ d2  # forearm direction in the upper-arm (elbow yaw) frame
        sgn = self.elbow_sign
        singular = bool(np.hypot(loc[1], loc[2]) < SINGULAR_COS)
        yaw = prev[2] if singular else np.arctan2(sgn * loc[2], sgn * loc[1])
        yaw_c = np.clip(yaw, lo[2], hi[2])
        # the elbow roll that best matches loc for the (possibly clamped) yaw
        eroll = np.arctan2(loc[1] * np.cos(yaw_c) + loc[2] * np.sin(yaw_c), loc[0])
        eroll_c = np.clip(eroll, lo[3], hi[3])
        sol = np.array([pitch_c, roll_c, yaw_c, eroll_c])
        flags = np.abs(sol - np.array([pitch, roll, yaw, eroll])) > 1e-9
        return sol, flags, singular

    def solve(self, stick: ArrayLike, previous: ArrayLike | None = None) -> InverseResult:
        """Stick figure(s) (4,) or (N, 4) -> joints; ``previous`` (4,) seeds singular joints.

        Frames are solved in order; a singular joint keeps the previous frame's value.
        """
        s = np.atleast_2d(np.asarray(stick, dtype=float))
        if s.shape[-1] != 4 or s.ndim != 2:
            raise BadInput(f"a stick figure has 4 angles (r1, q1, r2, q2), got {s.shape}")
        if not np.all(np.isfinite(s)):
            raise BadInput("the stick figure contains NaN or infinite angles")
        d = stick_directions(s)
        n = len(s)
        q = np.zeros((n, 4))
        clamped = np.zeros((n, 4), dtype=bool)
        sh_sing = np.zeros(n, dtype=bool)
        el_sing = np.zeros(n, dtype=bool)
        prev = np.zeros(4) if previous is None else self.arm.check(previous).copy()
        for i in range(n):
            d1, d2 = d[i, 0], d[i, 1]
            # shoulder: roll from the lateral component, pitch in the x-z plane
            horiz = np.hypot(d1[0], d1[2])
            roll = np.arctan2(d1[1], horiz) - self.delta
            if horiz < SINGULAR_COS:
                pitch = prev[0]
                sh_sing[i] = True
            else:
                pitch = np.arctan2(-d1[2], d1[0])
            # the same direction from the other branch: roll beyond ±90° (V3.2 reaches -94.5°)
            # with the pitch turned half a circle; it is used when it needs no clamping
            alt = (float(np.angle(np.exp(1j * (pitch + np.pi)))),
                   float(np.copysign(np.pi, roll) - roll - 2.0 * self.delta))
            best: tuple[NDArray, NDArray, bool] | None = None
            for cand_pitch, cand_roll in ((pitch, roll), alt):
                sol, flags, sing = self._with_shoulder(cand_pitch, cand_roll, d2, prev)
                if best is None or (best[1].any() and not flags.any()):
                    best = (sol, flags, sing)
            assert best is not None  # the loop runs over two candidates
            q[i], clamped[i], el_sing[i] = best
            prev = q[i]
        return InverseResult(q=q, clamped=clamped, shoulder_singular=sh_sing,
                             elbow_singular=el_sing)

"""Where the inverse models' training data lie: the joint boxes of the drawing workspace and of
the wide one for recorded motion (see `robotlib.inverse.nets` for why these numbers).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.robots import Arm


@dataclass(frozen=True)
class Workspace:
    """Where the training data lie, in degrees (see the module docstring)."""

    pitch_deg: tuple[float, float] = (0.0, 60.0)  # 21 grid values at 3°
    roll_deg: tuple[float, float] = (-88.0, -4.0)  # 29 grid values at 3°
    yaw_deg: tuple[float, float] = (0.0, 119.5)
    elbow_roll_deg: tuple[float, float] = (10.0, 89.5)
    step_deg: float = 3.0

    def grid_rad(self) -> NDArray[np.float64]:
        """Net 1's shoulder grid (n, 2) = (pitch, roll), radians."""
        pitch = np.arange(self.pitch_deg[0], self.pitch_deg[1] + 1e-9, self.step_deg)
        roll = np.arange(self.roll_deg[0], self.roll_deg[1] + 1e-9, self.step_deg)
        p, r = np.meshgrid(pitch, roll, indexing="ij")
        return np.radians(np.stack([p.ravel(), r.ravel()], axis=1))

    def sample_rad(self, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
        """n joint vectors (n, 4) uniform in the box, radians."""
        lo = np.array([self.pitch_deg[0], self.roll_deg[0], self.yaw_deg[0],
                       self.elbow_roll_deg[0]])
        hi = np.array([self.pitch_deg[1], self.roll_deg[1], self.yaw_deg[1],
                       self.elbow_roll_deg[1]])
        return np.radians(rng.uniform(lo, hi, size=(n, 4)))


def wide_workspace(arm: Arm) -> Workspace:
    """A workspace for recorded human motion, which leaves the drawing workspace: the arm
    hanging (pitch to 117°), raised in front to overhead (pitch -90°), the elbow yaw from -30°.

    The shoulder grid keeps the thesis's 3° step, so it is 70 × 29 here, not 21 × 29.
    """
    ws = default_workspace(arm)
    return Workspace(pitch_deg=(-90.0, 117.0), roll_deg=ws.roll_deg, yaw_deg=(-30.0,
                     ws.yaw_deg[1]), elbow_roll_deg=ws.elbow_roll_deg, step_deg=ws.step_deg)


WORKSPACES = ("drawing", "wide")
# the wide workspace has 3.4 times the shoulder grid and twice the elbow data: a wider elbow
# yaw net too (measured on held-out configurations of the wide workspace)
WIDE_HYPERPARAMETERS = {"n_elbow_samples": 8000, "hidden": (40, 60, 40)}


def default_workspace(arm: Arm) -> Workspace:
    """The right arm's drawing workspace: 21 × 29 shoulder values at 3°, inside its limits.

    Roll starts at -88° (the thesis's value) or the arm's lower limit, whichever is higher; the
    elbow ranges end at the arm's upper limits.
    """
    lim = np.degrees(arm.limits)
    if lim[1].mean() > 0:
        raise BadInput(f"{arm.robot.name} {arm.name}: the default workspace is the right arm's "
                       "(shoulder roll negative); give a Workspace for this arm")
    roll0 = float(max(-88.0, np.ceil(lim[1, 0])))
    ws = Workspace(roll_deg=(roll0, roll0 + 28 * 3.0),
                   yaw_deg=(0.0, float(lim[2, 1])),
                   elbow_roll_deg=(10.0, float(lim[3, 1])))
    inside = ((lim[:, 0] - 1e-9 <= np.array([ws.pitch_deg[0], ws.roll_deg[0], ws.yaw_deg[0],
                                               ws.elbow_roll_deg[0]])).all()
              and (np.array([ws.pitch_deg[1], ws.roll_deg[1], ws.yaw_deg[1],
                             ws.elbow_roll_deg[1]]) <= lim[:, 1] + 1e-9).all())
    if not inside:
        raise BadInput(f"{arm.robot.name} {arm.name}: the drawing workspace {ws} leaves the "
                       "joint limits")
    return ws

"""The kinematic backend: an ideal robot whose joints move at their speed limit, no dynamics.

Used in tests and wherever physics is not the point. With ``instantaneous=True`` a target is
reached in one step, whatever the speed limit.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robotlib.backends.base import RobotBackend
from robotlib.robots import Arm


class KinematicBackend(RobotBackend):
    def __init__(self, arm: Arm, max_speed_rad_s: float | None = None,
                 instantaneous: bool = False) -> None:
        super().__init__(arm, max_speed_rad_s)
        self.instantaneous = instantaneous
        self._q = np.clip(np.zeros(len(arm.joint_names)), self.limits[:, 0], self.limits[:, 1])
        self._target = self._q.copy()

    def _set_targets(self, targets: NDArray[np.float64]) -> None:
        self._target = targets.copy()

    def _reset(self, q: NDArray[np.float64]) -> None:
        self._q = q.copy()
        self._target = q.copy()

    def measured(self) -> NDArray[np.float64]:
        return self._q.copy()

    def step(self, dt_s: float) -> None:
        if self.instantaneous:
            self._q = self._target.copy()
        else:
            limit = self.max_speed_rad_s * dt_s
            self._q = self._q + np.clip(self._target - self._q, -limit, limit)
        self.time_s += dt_s

"""Robots as data: load a description and use its arms' forward model.

>>> nao = load_robot("nao")
>>> arm = nao.arm("right")
>>> arm.joint_names
('RShoulderPitch', 'RShoulderRoll', 'RElbowYaw', 'RElbowRoll')
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.robots.description import Description, Joint, load_description
from robotlib.robots.kinematics import ForwardModel
from vision.stick_figure import stick_from_points

ROBOTS = ("nao-v32", "nao-v5", "aibo-ers210", "aibo-ers7", "demonstrator")


class Arm:
    """A two-segment limb of a robot: its joints, limits and forward model."""

    def __init__(self, robot: Robot, name: str) -> None:
        self.robot = robot
        self.spec = robot.description.arms[name]
        self.name = name
        self.joint_names: tuple[str, ...] = self.spec.joints
        self.joints: tuple[Joint, ...] = tuple(robot.description.joint(n) for n in self.joint_names)

    @property
    def limits(self) -> NDArray[np.float64]:
        """(lower, upper) per joint in radians, shape (n_joints, 2): the official limits."""
        return np.array([(j.lower, j.upper) for j in self.joints])

    @property
    def thesis_limits(self) -> NDArray[np.float64]:
        """The thesis's tables' limits in radians (NaN where the thesis gives none)."""
        return np.array([(j.thesis_lower if j.thesis_lower is not None else np.nan,
                          j.thesis_upper if j.thesis_upper is not None else np.nan)
                         for j in self.joints])

    @property
    def velocity_limits(self) -> NDArray[np.float64]:
        return np.array([j.velocity for j in self.joints])

    def check(self, q: ArrayLike) -> NDArray[np.float64]:
        """Validate a joint vector (n,) or batch (N, n); BadInput names the offending joint."""
        a = np.asarray(q, dtype=float)
        n = len(self.joint_names)
        if a.ndim not in (1, 2) or a.shape[-1] != n:
            raise BadInput(f"{self.robot.name} {self.name} arm takes {n} joint angles "
                           f"({', '.join(self.joint_names)}), got shape {a.shape}")
        bad = ~np.isfinite(a)
        if bad.any():
            col = int(np.argwhere(bad)[0][-1])
            raise BadInput(f"joint {self.joint_names[col]} of the {self.robot.name} "
                           f"{self.name} arm is not a finite number")
        return a

    def clamp(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Clamp to the limits; returns the clamped vector and which joints were clamped."""
        a = self.check(q)
        lim = self.limits
        out = np.clip(a, lim[:, 0], lim[:, 1])
        return out, out != a

    def points(self, q: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """The arm's points (shoulder, elbow, wrist, hand, ...) in the base frame, metres.

        Angles outside the limits are allowed here: this is a model.
        """
        a = self.check(q)
        values = {name: a[..., i] for i, name in enumerate(self.joint_names)}
        links = list(self.spec.points.values())
        poses = self.robot.forward.poses(values, links)
        return {role: poses[link][..., :3, 3] for role, link in self.spec.points.items()}

    def pen(self, q: ArrayLike, compression_m: float = 0.0
            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The pen's tip centre (..., 3) and pointing direction (..., 3) in the base frame, the
        spring compressed by ``compression_m`` (robot descriptions with a pen)."""
        pen = self.robot.description.pen
        if pen is None:
            raise BadInput(f"{self.robot.name} holds no pen")
        a = self.check(q)
        values = {name: a[..., i] for i, name in enumerate(self.joint_names)}
        pose = self.robot.forward.poses(values, [pen.mount_link])[pen.mount_link]
        rot, origin = pose[..., :3, :3], pose[..., :3, 3]
        axis = rot @ np.asarray(pen.axis)
        start = origin + rot @ np.asarray(pen.xyz)
        reach = pen.barrel_length_m + pen.travel_m - float(compression_m)
        return start + axis * reach, axis

    def stick(self, q: ArrayLike) -> NDArray[np.float64]:
        """The stick figure(s) (..., 4) = (r1, q1, r2, q2) of the arm, DESIGN.md §4."""
        p = self.points(q)
        return stick_from_points(p["shoulder"], p["elbow"], p["wrist"])

    def segment_lengths(self) -> tuple[float, float]:
        """Upper-arm and lower-arm lengths in metres (shoulder-elbow, elbow-wrist)."""
        p = self.points(np.zeros(len(self.joint_names)))
        return (float(np.linalg.norm(p["elbow"] - p["shoulder"])),
                float(np.linalg.norm(p["wrist"] - p["elbow"])))


class Robot:
    """A loaded robot description with its forward model."""

    def __init__(self, description: Description) -> None:
        self.description = description
        self.name = description.name
        self.forward = ForwardModel(description)

    @cached_property
    def joint_names(self) -> tuple[str, ...]:
        """All movable joints, in description order."""
        return tuple(j.name for j in self.description.joints if j.type != "fixed")

    @property
    def arm_names(self) -> tuple[str, ...]:
        return tuple(self.description.arms)

    def arm(self, name: str) -> Arm:
        if name not in self.description.arms:
            raise BadInput(f"{self.name} has no arm {name!r}; its arms are "
                           f"{', '.join(self.description.arms)}")
        return Arm(self, name)

    def link_poses(self, q: dict[str, ArrayLike], links: list[str]) -> dict[str, NDArray]:
        unknown = set(q) - set(self.joint_names)
        if unknown:
            raise BadInput(f"{self.name} has no joint(s) {', '.join(sorted(unknown))}")
        return self.forward.poses(q, links)


def load_robot(name: str = "nao") -> Robot:
    """Load a robot by name: "nao" (= "nao-v32"), "nao-v5", "aibo-ers210", "aibo-ers7",
    "demonstrator"."""
    return Robot(load_description(name))


__all__ = ["ROBOTS", "Arm", "Robot", "load_robot"]

"""A fuzzy-imitation stage in the PyBullet world: an actor and an imitator robot, the imitator's
camera aimed at the actor's marked limb (thesis §4.5, Figs. 4.9-4.10). Where they stand is the
scene data of `robotlib.fuzzy.scenes.StageScene` (`robotlib/scenes/fuzzy.toml`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Generic, Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray

from robotlib.backends.base import RobotBackend
from robotlib.backends.pybullet_backend import World
from robotlib.backends.world import RenderedView
from robotlib.common.errors import BadInput
from robotlib.robots import load_robot


class StageScene(Protocol):
    """What a stage needs to know of its scene (`robotlib.fuzzy.scenes.StageScene` is one)."""

    @property
    def actor(self) -> str: ...  # robot names
    @property
    def imitator(self) -> str: ...
    @property
    def imitator_arm(self) -> str: ...
    @property
    def camera(self) -> str: ...  # the imitator's camera
    @property
    def azimuth_deg(self) -> float: ...
    @property
    def distance_m(self) -> float: ...
    @property
    def imitator_height_m(self) -> float: ...
    @property
    def aim_point_m(self) -> tuple[float, float, float]: ...
    @property
    def fixed_rad(self) -> Mapping[str, float]: ...  # actor joints held still
    @property
    def moving_joints(self) -> tuple[str, ...]: ...


S = TypeVar("S", bound=StageScene)


class Stage(Generic[S]):
    """A PyBullet world holding a scene's actor and imitator, the imitator's camera aimed.

    Use as a context manager (it owns a physics client).
    """

    ACTOR, IMITATOR = "actor", "imitator"

    def __init__(self, scene: S) -> None:
        self.scene = scene
        self.actor = load_robot(scene.actor)
        self.imitator = load_robot(scene.imitator)
        self.world = World(None)
        self.world.add_body(self.ACTOR, self.actor, (0.0, 0.0, 0.0), 0.0)
        cam = self.imitator.description.cameras[scene.camera]
        # the camera's forward offset from the imitator's base, at neck 0
        cam_fwd_m = float(self.imitator.link_poses({}, [cam.link])[cam.link][0, 3])
        az = np.radians(scene.azimuth_deg)
        u = np.array([np.cos(az), np.sin(az), 0.0])
        aim = np.array(scene.aim_point_m)
        base = aim + (scene.distance_m + cam_fwd_m) * u
        base[2] = scene.imitator_height_m
        self.world.add_body(self.IMITATOR, self.imitator, tuple(base), float(az + np.pi))
        self.neck_rad = self._aim(aim)
        self.world.set_joints(self.ACTOR, scene.fixed_rad)

    def _aim(self, aim: NDArray[np.float64]) -> dict[str, float]:
        """Choose the neck tilt whose optical axis passes closest to the aim point."""
        tilt = self.imitator.description.joint("NECK:tilt")
        link = self.imitator.description.cameras[self.scene.camera].link
        best = (np.inf, 0.0)
        for t in np.linspace(tilt.lower, tilt.upper, 241):
            self.world.set_joints(self.IMITATOR, {tilt.name: float(t)})
            pose = self.world.link_pose(self.IMITATOR, link)
            d = aim - pose[:3, 3]
            err = float(np.arccos(np.clip(pose[:3, 0] @ d / np.linalg.norm(d), -1.0, 1.0)))
            best = min(best, (err, float(t)))
        self.world.set_joints(self.IMITATOR, {tilt.name: best[1]})
        return {tilt.name: best[1]}

    def pose_actor(self, q_rad: NDArray[np.float64]) -> None:
        """Put the actor's moving joints (``scene.moving_joints`` order) at q, kinematically."""
        names = self.scene.moving_joints
        if len(q_rad) != len(names):
            raise BadInput(f"the actor moves {len(names)} joints, got {len(q_rad)} angles")
        self.world.set_joints(self.ACTOR, dict(zip(names, map(float, q_rad), strict=True)))

    def look(self) -> RenderedView:
        """The imitator's camera image, labelled with the actor's markers."""
        return self.world.render(self.scene.camera, viewer=self.IMITATOR, target=self.ACTOR)

    def imitator_backend(self) -> RobotBackend:
        """The imitator's arm, position-controlled in this world."""
        return self.world.backend(self.scene.imitator_arm, body=self.IMITATOR)

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> Stage[S]:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_stage(scene: S) -> Stage[S]:
    """The stage of a fuzzy scene (a context manager)."""
    return Stage(scene)

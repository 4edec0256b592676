"""The main job's scene, as a typed record of the scene data `robotlib/scenes/imitation.toml`:
where the robot, the demonstrator and the boards stand (DESIGN.md §5). The world frame is the
robot's torso frame V (x forward, y left, z up), in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from robotlib import scenes
from robotlib.backends.world import BoardPose


def _xyz(v: list[float]) -> tuple[float, float, float]:
    x, y, z = (float(a) for a in v)
    return x, y, z


@dataclass(frozen=True)
class Scene:
    robot: str
    demonstrator_xy_m: tuple[float, float]  # the puppet's torso frame origin
    demo_board_xyz_m: tuple[float, float, float]  # in the demonstrator's body frame
    robot_board: BoardPose  # in V: the board of the path and figure levels
    head_yaw_rad: float
    head_pitch_rad: float
    floor_z_m: float
    wall_x_m: float
    camera_fps: float  # the rate the robot's camera watches at, frames per second


def _board(d: dict[str, list[float] | float]) -> BoardPose:
    centre, yaw, size = d["centre_m"], d["yaw_deg"], d["size_m"]
    assert isinstance(centre, list) and isinstance(size, list) and isinstance(yaw, float)
    w, h = (float(v) for v in size)
    return BoardPose(_xyz(centre), math.radians(yaw), (w, h))


def default_scene(robot: str | None = None, recording: bool = False) -> Scene:
    """The scene of the data file; ``recording``: the variant for recorded motion (its
    ``[recording]`` table overrides ``[scene]``: the board beyond the arm's reach, an oblique
    rear view, the camera's rate)."""
    data = scenes.load("imitation")
    d = {**data["scene"], **data["recording"]} if recording else data["scene"]
    x, y = (float(v) for v in d["demonstrator_xy_m"])
    scene = Scene(robot=str(d["robot"]), demonstrator_xy_m=(x, y),
                  demo_board_xyz_m=_xyz(d["demo_board_xyz_m"]),
                  robot_board=_board(data["robot_board"]),
                  head_yaw_rad=float(d["head_yaw_rad"]), head_pitch_rad=float(d["head_pitch_rad"]),
                  floor_z_m=float(d["floor_z_m"]), wall_x_m=float(d["wall_x_m"]),
                  camera_fps=float(d["camera_fps"]))
    return scene if robot is None else replace(scene, robot=robot)

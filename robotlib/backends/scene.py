"""The main job's scene, as a typed record of the scene data `robotlib/scenes/imitation.toml`:
where the robot, the demonstrator and the boards stand (DESIGN.md §5). The world frame is the
robot's torso frame V (x forward, y left, z up), in metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from robotlib import scenes
from robotlib.backends.world import MAX_BOARD_TILT_DEG, BoardPose, KeepOut
from robotlib.common.errors import BadInput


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


def _board(d: dict[str, Any]) -> BoardPose:
    centre, yaw, size = d["centre_m"], d["yaw_deg"], d["size_m"]
    assert isinstance(centre, list) and isinstance(size, list) and isinstance(yaw, float)
    w, h = (float(v) for v in size)
    keep = tuple((float(a), float(b), float(c), float(e)) for a, b, c, e in d["keep_out_m"])
    return BoardPose(_xyz(centre), math.radians(yaw), (w, h),
                     math.radians(float(d["tilt_deg"])), keep)


def board_names() -> tuple[str, ...]:
    """The named boards of the scene file (``[boards.NAME]``), ``default`` first."""
    return tuple(scenes.load("imitation")["boards"])


#: The sides of a board a run accepts, metres: from the smallest figure the layout draws
#: (about the largest of robotlib.gesture.layout.LEGIBLE_SIZE_M, 2.75 cm) to a metre, beyond
#: any Nao's reach (0.2 m of arm).
BOARD_SIDE_M = (0.03, 1.0)
#: Where a board's centre may stand, metres in V: ahead of the torso, up to a metre, and
#: between the floor of the scene (1 m below the torso) and a metre above it.
BOARD_DISTANCE_M = (0.0, 1.0)
BOARD_HEIGHT_M = (-1.0, 1.0)


def _number(value: object, what: str, lo: float, hi: float, open_low: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
            value) or not (lo < value if open_low else lo <= value) or value > hi:
        low = f"> {lo:g}" if open_low else f">= {lo:g}"
        raise BadInput(f"{what} must be a finite number {low} and <= {hi:g}, got {value!r}")
    return float(value)


def robot_board(name: str = "default",
                size_m: Sequence[float] | None = None, distance_m: float | None = None,
                height_m: float | None = None, tilt_deg: float | None = None,
                keep_out_m: Sequence[Sequence[float]] | None = None) -> BoardPose:
    """The robot's board at the path and figure levels: the named board of the scene file
    (`board_names`) with the options given changed (``distance_m``: its centre's x in V, ahead
    of the torso; ``height_m``: its z; ``tilt_deg``: back about u, 0 vertical to 90 a table;
    ``keep_out_m``: rectangles u0, v0, u1, v1 inside the board). Every bad value is BadInput,
    named as the command-line option that sets it."""
    names = board_names()
    if name not in names:
        raise BadInput(f"unknown board {name!r}; choose one of {', '.join(names)}")
    data = scenes.load("imitation")
    board = _board({**data["robot_board"], **data["boards"][name]})
    changes: dict[str, Any] = {}
    if size_m is not None:
        if len(size_m) != 2:
            raise BadInput(f"--board-size-m is WIDTH,HEIGHT in metres, got {list(size_m)}")
        w, h = (_number(v, "--board-size-m (each side, metres)", *BOARD_SIDE_M) for v in size_m)
        changes["size_m"] = (w, h)
    x, y, z = board.centre_m
    if distance_m is not None:
        x = _number(distance_m, "--board-distance-m", *BOARD_DISTANCE_M, open_low=True)
    if height_m is not None:
        z = _number(height_m, "--board-height-m", *BOARD_HEIGHT_M)
    changes["centre_m"] = (x, y, z)
    if tilt_deg is not None:
        changes["tilt_rad"] = math.radians(_number(tilt_deg, "--board-tilt-deg", 0.0,
                                                   MAX_BOARD_TILT_DEG))
    if keep_out_m is not None:
        changes["keep_out_m"] = tuple(_rectangle(k) for k in keep_out_m)
    board = replace(board, **changes)
    w, h = board.size_m
    for u0, v0, u1, v1 in board.keep_out_m:
        if u0 < -w / 2 - 1e-9 or u1 > w / 2 + 1e-9 or v0 < -h / 2 - 1e-9 or v1 > h / 2 + 1e-9:
            raise BadInput(f"--board-keep-out {u0:g},{v0:g},{u1:g},{v1:g} is not inside the "
                           f"{w:g} x {h:g} m board (u {-w / 2:g}..{w / 2:g}, v "
                           f"{-h / 2:g}..{h / 2:g})")
    return board


def _rectangle(values: Sequence[float]) -> KeepOut:
    if len(values) != 4:
        raise BadInput(f"--board-keep-out is U0,V0,U1,V1 in metres, got {list(values)}")
    u0, v0, u1, v1 = (_number(v, "--board-keep-out (each corner, metres)", -1.0, 1.0)
                      for v in values)
    if not (u0 < u1 and v0 < v1):
        raise BadInput(f"--board-keep-out needs U0 < U1 and V0 < V1, got "
                       f"{u0:g},{v0:g},{u1:g},{v1:g}")
    return u0, v0, u1, v1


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


def posture_names() -> tuple[str, ...]:
    """The named arm postures of the scene file (``[arm_postures]``)."""
    return tuple(scenes.load("imitation")["arm_postures"])


def arm_posture(text: str, limits_rad: Sequence[Sequence[float]]) -> tuple[float, ...]:
    """A start posture of the robot's arm (radians): a name of `posture_names` or its joint
    values in degrees, ``P,R,Y,E``; BadInput for an unknown name, a bad number or a value
    outside the joint's limits (``limits_rad``: (J, 2))."""
    postures = scenes.load("imitation")["arm_postures"]
    if text in postures:
        values = [float(v) for v in postures[text]]
    else:
        try:
            values = [float(v) for v in text.split(",")]
        except ValueError:
            raise BadInput(f"--arm-start is a posture ({', '.join(postures)}) or "
                           f"{len(limits_rad)} joint angles in degrees, got {text!r}") from None
    if len(values) != len(limits_rad) or not all(math.isfinite(v) for v in values):
        raise BadInput(f"--arm-start is a posture ({', '.join(postures)}) or "
                       f"{len(limits_rad)} finite joint angles in degrees, got {text!r}")
    for k, (v, (lo, hi)) in enumerate(zip(values, limits_rad, strict=True)):
        if not math.radians(v) >= lo - 1e-9 or not math.radians(v) <= hi + 1e-9:
            raise BadInput(f"--arm-start: joint {k + 1} at {v:g} deg is outside its limits "
                           f"{math.degrees(lo):.1f}..{math.degrees(hi):.1f} deg")
    return tuple(math.radians(v) for v in values)

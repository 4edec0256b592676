"""The default scene of DESIGN.md §5, as data: where the robot, the demonstrator and the boards
stand. The world frame is the robot's torso frame V (x forward, y left, z up), in metres.

The robot's top camera sits at the demonstrator's shoulder height, as if the robot stood on a
table, with the head at 0. The demonstrator stands 1.8 m in front of it, facing +x (back to the
camera), shifted 0.2 m to the robot's left so that the outstretched right arm stays in view of
the V3.2 camera (47.8° wide: ±0.8 m at that distance). Their board is to their front right.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Scene:
    robot: str = "nao"
    demonstrator_xy_m: tuple[float, float] = (1.8, 0.2)  # the puppet's torso frame origin
    # the demonstrator's board centre, in their body frame (origin between the shoulders): the
    # plane 0.40 m ahead of the right shoulder where the scripted figures are drawn
    # (robotlib.motion.figures.Board), centred on the drawing area
    demo_board_xyz_m: tuple[float, float, float] = (0.40, -0.44, 0.0)
    # the robot's board, in V: a vertical plane in front of the robot's right hand
    robot_board_xyz_m: tuple[float, float, float] = (0.16, -0.10, 0.10)
    head_yaw_rad: float = 0.0
    head_pitch_rad: float = 0.0
    floor_z_m: float = -1.0  # below the robot's torso; the robot stands on a table
    wall_x_m: float = 4.0  # a backdrop behind the demonstrator


DEFAULT_SCENE = Scene()

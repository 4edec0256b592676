"""The PyBullet world and the PyBullet robot backend. The only module that imports PyBullet.

`World` owns one physics client (an explicit `BulletClient`, never a global id), loads the
robot, the demonstrator and the boards from `sim_models/urdf`, moves the kinematic demonstrator,
and renders a robot's camera: RGB, which marker each pixel shows (from the segmentation
buffer), and the markers' true 3-D positions. `PyBulletBackend` drives one arm of a robot in
the world with position control, its limits and a joint speed limit. The simulation is the
experiment (DESIGN.md §15): gravity, effort-limited motors, a spring-loaded pen, contact with
the board and self-collision, as `World`'s docstring says.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TextIO

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.backends.base import RobotBackend
from robotlib.backends.scene import Scene, default_scene
from robotlib.backends.world import (
    BOARD,
    DEMONSTRATOR,
    GRAVITY_M_S2,
    ROBOT,
    BoardPose,
    CollisionTrace,
    PenTrace,
    RenderedView,
)
from robotlib.common.errors import RuntimeFailure
from robotlib.robots import Robot, load_robot
from robotlib.robots.description import PEN_TIP_JOINT, PEN_TIP_LINK, PenSpec


@contextlib.contextmanager
def _quiet(stream: TextIO) -> Iterator[None]:
    """PyBullet's C code prints banners ("pybullet build time", "argv[0]=") straight to the
    process's stdout and stderr; send them away while it does."""
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):  # no real file (e.g. captured by a test)
        yield
        return
    stream.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


with _quiet(sys.stderr):
    import pybullet  # noqa: E402 (imported quietly, after _quiet exists)
    from pybullet_utils.bullet_client import BulletClient  # noqa: E402


def urdf_path(name: str) -> Path:
    """The generated URDF of a robot or a board (package data of sim_models)."""
    return Path(str(resources.files("sim_models").joinpath("urdf", f"{name}.urdf")))


SIM_DT_S = 1.0 / 240.0  # PyBullet's default physics step
BOARD_THICKNESS_M = 0.01
BOARD_FACE_OFFSET_M = 0.0002  # the ink's face, in front of the collision surface
PEN_FRICTION = 0.2  # a smooth ballpoint on a whiteboard (Coulomb coefficient, assumed)
INK_TEXTURE_PX_PER_M = 1500.0
COLLISION_BALL_M = 0.015  # the radius of the ball that marks a collision in a scene view
# the scene view's light: from above and behind its camera
SCENE_LIGHT_DIRECTION = (-0.6, 0.5, 1.0)
NEAR_M, FAR_M = 0.05, 20.0
# Towards the light: from behind the robot, a little above and to its left, so the demonstrator's
# white board is lit almost head-on and looks brighter than the brightest (yellow) marker.
LIGHT_DIRECTION = (-1.0, 0.3, 0.6)


@dataclass(frozen=True)
class Body:
    """A loaded multibody: its id and its joints and links resolved by name, once."""

    uid: int
    robot: Robot
    joint_index: dict[str, int]
    link_index: dict[str, int]  # -1 is the base link
    effort: dict[str, float]  # joint name -> motor torque limit, N m
    link_names: dict[int, str] = field(default_factory=dict)  # the inverse of link_index


@dataclass
class Pen:
    """A body's pen in the world: its spring joint and tip link, and what the tip touched."""

    uid: int
    joint: int
    tip: int
    spec: PenSpec
    samples: list[tuple[float, float, float, float, float, float, float]] = field(
        default_factory=list)  # (t, x, y, z, force, penetration, compression)


def projection_matrix(hfov_deg: float, vfov_deg: float, width_px: int, height_px: int
                      ) -> list[float]:
    """OpenGL projection (column-major) for a pinhole camera with these fields of view.

    The principal point is the image centre, ((W - 1) / 2, (H - 1) / 2) in pixel-index
    coordinates (the centre of pixel (i, j) is at u = i, v = j). PyBullet's TinyRenderer puts a
    point on the optical axis at column W/2 and row H/2 - 1 (measured), so the matrix carries a
    half-pixel shift that cancels it.
    """
    sx = 1.0 / np.tan(np.radians(hfov_deg) / 2)
    sy = 1.0 / np.tan(np.radians(vfov_deg) / 2)
    a, b = -(FAR_M + NEAR_M) / (FAR_M - NEAR_M), -2.0 * FAR_M * NEAR_M / (FAR_M - NEAR_M)
    dx, dy = 1.0 / width_px, 1.0 / height_px
    proj = np.array([[sx, 0, dx, 0], [0, sy, dy, 0], [0, 0, a, b], [0, 0, -1, 0]])
    return proj.T.reshape(-1).tolist()


class World:
    """The PyBullet scene. Use as a context manager, or call `close()`.

    The simulation is the experiment (DESIGN.md §15): gravity is on; every motor is position
    controlled with its joint's effort limit (the robot description's, from the official URDF for
    the Nao), and holds the joints it is not told to move; the robot stands with a fixed base. A
    robot with a pen in its description carries it: the tip slides in the barrel on a prismatic
    joint, pushed out by a spring applied at every physics step (preload + rate x compression,
    damped), so pressing on a board gives a bounded force; the tip is the pen's only collision
    shape. With a board in the world, every physics step records the tip's contact with it (force,
    point, penetration): the pen trace the drawing is read from.

    A robot whose description gives its links collision shapes (the Nao's: the official URDF's
    primitives) is loaded with self-collision on and the URDF's inertias (not ones PyBullet would
    make up from the shapes). Two links joined through links without shapes of their own (the upper
    arm and the forearm, through the elbow's yaw link; the hand and the pen's tip, through the
    barrel) are adjacent and never collide. Every other contact of the robot's links with the board
    or with each other is physics (it pushes back) and is recorded at every step
    (`collision_trace`): an arm that would reach through its board is stopped by it, and says so.
    """

    def __init__(self, scene: Scene | None, with_demonstrator: bool = True) -> None:
        """Build `scene` (the default scene of DESIGN.md §5); ``scene=None`` gives an empty
        world (floor and backdrop only) to which `add_body` adds robots anywhere."""
        with _quiet(sys.stdout):
            self.client = BulletClient(connection_mode=pybullet.DIRECT)
        self.client.setGravity(0, 0, -GRAVITY_M_S2)
        self.bodies: dict[str, Body] = {}
        self.boards: list[int] = []  # the boards' body ids
        self.pens: dict[str, Pen] = {}
        # per body with collision shapes: (physics step, time, link, other, force, x, y, z)
        self.contacts: dict[str, list[tuple[int, float, str, str, float, float, float, float]]
                            ] = {}
        self.steps = 0  # physics steps taken
        self.robot_board: tuple[int, int, BoardPose] | None = None  # (body, visual, pose)
        self._ink_texture: tuple[int, int] | None = None  # (samples painted, texture id)
        self.time_s = 0.0
        if scene is None:
            self.scene = default_scene()  # its floor and backdrop
            self._add_backdrop()
            return
        self.scene = scene
        self.robot = self.add_body(ROBOT, load_robot(scene.robot), (0.0, 0.0, 0.0))
        self.set_joints(ROBOT, {"HeadYaw": scene.head_yaw_rad,
                                  "HeadPitch": scene.head_pitch_rad})
        self._add_backdrop()
        if with_demonstrator:
            cam = self.link_pose(ROBOT, self.robot.robot.description.cameras["top"].link)
            x, y = scene.demonstrator_xy_m
            self.demo_origin = np.array([x, y, cam[2, 3]])  # shoulders at the camera's height
            self.add_body(DEMONSTRATOR, load_robot("demonstrator"), tuple(self.demo_origin))
            bx, by, bz = scene.demo_board_xyz_m
            self.demo_board_origin = self.demo_origin + np.array([bx, by, bz])
            self.boards.append(self._load_urdf("board", tuple(self.demo_board_origin)))

    # --- set-up -------------------------------------------------------------------------
    def _load_urdf(self, name: str, xyz: tuple[float, float, float], scale: float = 1.0,
                   yaw_rad: float = 0.0, flags: int = 0) -> int:
        orn = self.client.getQuaternionFromEuler([0.0, 0.0, yaw_rad])
        return self.client.loadURDF(str(urdf_path(name)), basePosition=xyz,
                                    baseOrientation=orn, useFixedBase=True,
                                    globalScaling=scale, flags=flags)

    def _add_backdrop(self) -> None:
        c = self.client
        s = self.scene
        floor = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=[6, 6, 0.01],
                                    rgbaColor=[0.55, 0.5, 0.45, 1])
        c.createMultiBody(baseVisualShapeIndex=floor, basePosition=[2, 0, s.floor_z_m])
        # a bright wall: like the board, brighter than the yellow marker (see LIGHT_DIRECTION)
        wall = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=[0.01, 6, 3],
                                   rgbaColor=[0.96, 0.95, 0.92, 1])
        c.createMultiBody(baseVisualShapeIndex=wall, basePosition=[s.wall_x_m, 0, 0.5])

    def add_body(self, key: str, robot: Robot, xyz: tuple[float, float, float],
                 yaw_rad: float = 0.0) -> Body:
        """Load a robot's URDF with its base at xyz (V), turned by yaw about z."""
        name = robot.name
        collides = bool(robot.description.collisions)
        flags = (pybullet.URDF_USE_SELF_COLLISION | pybullet.URDF_USE_INERTIA_FROM_FILE
                 if collides else 0)
        uid = self._load_urdf(name, xyz, yaw_rad=yaw_rad, flags=flags)
        joint_index, link_index = {}, {robot.description.base_link: -1}
        parent: dict[int, int] = {}
        for i in range(self.client.getNumJoints(uid)):
            info = self.client.getJointInfo(uid, i)
            joint_index[info[1].decode()] = i
            link_index[info[12].decode()] = i
            parent[i] = int(info[16])
        effort = {j.name: j.effort for j in robot.description.joints if j.type != "fixed"}
        body = Body(uid=uid, robot=robot, joint_index=joint_index, link_index=link_index,
                    effort=effort, link_names={i: n for n, i in link_index.items()})
        self.bodies[key] = body
        if collides:
            self._exclude_adjacent(body, parent)
            self.contacts[key] = []
        for name in effort:  # every motor holds its joint where it is
            self.hold_joint(body, name, 0.0)
        pen = robot.description.pen
        if pen is not None and PEN_TIP_JOINT in joint_index:
            j = joint_index[PEN_TIP_JOINT]
            # the spring is applied as a force every step: no motor on the tip's joint
            self.client.setJointMotorControl2(uid, j, pybullet.VELOCITY_CONTROL, force=0.0)
            self.client.changeDynamics(uid, link_index[PEN_TIP_LINK],
                                       lateralFriction=PEN_FRICTION)
            self.pens[key] = Pen(uid, j, link_index[PEN_TIP_LINK], pen)
        return body

    def _exclude_adjacent(self, body: Body, parent: dict[int, int]) -> None:
        """No collisions between adjacent links: a link with a shape and the nearest of its
        ancestors with one (the links between them have none)."""
        shaped = {i for i in [-1, *parent]
                  if self.client.getCollisionShapeData(body.uid, i)}
        for link in shaped - {-1}:
            up = parent[link]
            while up != -1 and up not in shaped:
                up = parent[up]
            if up in shaped:
                self.client.setCollisionFilterPair(body.uid, body.uid, link, up, 0)

    def collision_trace(self, key: str = ROBOT) -> CollisionTrace | None:
        """The robot's contacts so far (`CollisionTrace`; None for a body without collision
        shapes)."""
        rows = self.contacts.get(key)
        if rows is None:
            return None
        a = np.array([(r[0], r[1], r[4], r[5], r[6], r[7]) for r in rows],
                     dtype=float).reshape(-1, 6)
        return CollisionTrace(steps=a[:, 0].astype(np.int64), times_s=a[:, 1],
                              link=tuple(r[2] for r in rows), other=tuple(r[3] for r in rows),
                              force_n=a[:, 2], point_m=a[:, 3:6])

    def _record_contacts(self, board: int | None) -> None:
        """This step's contacts of each colliding body's links with the board or each other,
        but the pen's tip on the board (drawing): per pair, the total normal force and the
        deepest point."""
        for key, rows in self.contacts.items():
            body = self.bodies[key]
            pen = self.pens.get(key)
            pairs: dict[tuple[str, str], tuple[float, float, tuple[float, float, float]]] = {}
            for cp in self.client.getContactPoints(bodyA=body.uid):
                other_body, la, lb, dist = cp[2], cp[3], cp[4], cp[8]
                if dist > 0:
                    continue  # within the contact margin, not touching
                if other_body == body.uid:
                    a, b = sorted((body.link_names[la], body.link_names[lb]))
                    pair = (a, b)
                elif other_body == board:
                    if pen is not None and la == pen.tip:
                        continue
                    pair = (body.link_names[la], BOARD)
                else:
                    continue
                force, deepest, point = pairs.get(pair, (0.0, np.inf, (0.0, 0.0, 0.0)))
                here = cp[6] if other_body == board else cp[5]  # on the board's face, or link
                pairs[pair] = (force + float(cp[9]), min(deepest, dist),
                               here if dist < deepest else point)
            for (link, other), (force, _, point) in pairs.items():
                rows.append((self.steps, self.time_s, link, other, force, *point))

    def hold_joint(self, body: Body, joint: str, position_rad: float,
              max_velocity_rad_s: float | None = None) -> None:
        """Position control of one joint, within its effort limit."""
        kwargs = {} if max_velocity_rad_s is None else {"maxVelocity": max_velocity_rad_s}
        self.client.setJointMotorControl2(body.uid, body.joint_index[joint],
                                          pybullet.POSITION_CONTROL,
                                          targetPosition=float(position_rad),
                                          force=body.effort[joint], **kwargs)

    def add_board(self, pose: BoardPose) -> None:
        """A rigid board (a fixed thin box) whose front surface is `pose`, facing the drawer,
        with a textured face that shows the ink (`render_view`)."""
        if self.robot_board is not None:
            raise RuntimeFailure("this world already has a drawing board")
        c = self.client
        w, h = pose.size_m
        half = [BOARD_THICKNESS_M / 2, w / 2, h / 2]
        col = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
        # the visible face: a quad a hair in front of the surface, u across, v up
        front = -BOARD_FACE_OFFSET_M - BOARD_THICKNESS_M / 2
        verts = [[front, w / 2, -h / 2], [front, -w / 2, -h / 2], [front, -w / 2, h / 2],
                 [front, w / 2, h / 2]]
        vis = c.createVisualShape(pybullet.GEOM_MESH, vertices=verts,
                                  indices=[0, 1, 2, 0, 2, 3, 0, 2, 1, 0, 3, 2],
                                  uvs=[[0, 0], [1, 0], [1, 1], [0, 1]],
                                  normals=[[-1.0, 0.0, 0.0]] * 4, rgbaColor=[1, 1, 1, 1])
        centre = pose.to_world((0.0, 0.0), depth_m=BOARD_THICKNESS_M / 2)
        orn = c.getQuaternionFromEuler([0.0, pose.tilt_rad, pose.yaw_rad])  # tilt about u
        uid = c.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col,
                                baseVisualShapeIndex=vis, basePosition=centre.tolist(),
                                baseOrientation=orn)
        c.changeDynamics(uid, -1, lateralFriction=PEN_FRICTION)
        self.boards.append(uid)
        self.robot_board = (uid, vis, pose)

    def pen_trace(self, key: str = ROBOT) -> PenTrace | None:
        """The pen's contacts with the robot's board so far (None without pen or board)."""
        pen = self.pens.get(key)
        if pen is None or self.robot_board is None:
            return None
        board = self.robot_board[2]
        a = np.array(pen.samples, dtype=float).reshape(-1, 7)
        touching = a[:, 4] > 0
        uv = np.full((len(a), 2), np.nan)
        if touching.any():
            uv[touching] = board.to_board(a[touching, 1:4])[:, 1:]
        return PenTrace(times_s=a[:, 0], uv_m=uv, force_n=a[:, 4], penetration_m=a[:, 5],
                        compression_m=a[:, 6], down=a[:, 4] > pen.spec.ink_threshold_n,
                        board=board)

    def close(self) -> None:
        if self.client is not None:
            self.client.disconnect()
            self.client = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- state --------------------------------------------------------------------------
    def set_joints(self, key: str, q: Mapping[str, float]) -> None:
        """Put joints at positions at once (kinematic; no dynamics); their motors then hold
        them there."""
        body = self.bodies[key]
        for name, value in q.items():
            self.client.resetJointState(body.uid, body.joint_index[name], float(value))
            if name in body.effort:
                self.hold_joint(body, name, float(value))

    def joint_positions(self, key: str, names: tuple[str, ...]) -> NDArray[np.float64]:
        body = self.bodies[key]
        states = self.client.getJointStates(body.uid, [body.joint_index[n] for n in names])
        return np.array([s[0] for s in states])

    def link_pose(self, key: str, link: str) -> NDArray[np.float64]:
        """4x4 pose of a link frame in V (the world frame)."""
        body = self.bodies[key]
        index = body.link_index[link]
        if index < 0:
            pos, orn = self.client.getBasePositionAndOrientation(body.uid)
        else:
            state = self.client.getLinkState(body.uid, index, computeForwardKinematics=True)
            pos, orn = state[4], state[5]
        t = np.eye(4)
        t[:3, :3] = np.array(self.client.getMatrixFromQuaternion(orn)).reshape(3, 3)
        t[:3, 3] = pos
        return t

    def step(self, n: int = 1) -> None:
        """n physics steps: the pens' springs, the physics, then what each tip touches."""
        board = self.robot_board[0] if self.robot_board is not None else None
        for _ in range(n):
            for pen in self.pens.values():
                x, xd = self.client.getJointState(pen.uid, pen.joint)[:2]
                sp = pen.spec
                force = -(sp.preload_n + sp.spring_n_per_m * x) - sp.damping_n_s_per_m * xd
                self.client.setJointMotorControl2(pen.uid, pen.joint, pybullet.TORQUE_CONTROL,
                                                  force=force)
            self.client.stepSimulation()
            self.time_s += SIM_DT_S
            self.steps += 1
            self._record_contacts(board)
            if board is None:
                continue
            for pen in self.pens.values():
                contacts = self.client.getContactPoints(bodyA=pen.uid, bodyB=board,
                                                        linkIndexA=pen.tip)
                x = self.client.getJointState(pen.uid, pen.joint)[0]
                if not contacts:
                    pen.samples.append((self.time_s, np.nan, np.nan, np.nan, 0.0, 0.0, x))
                    continue
                deepest = min(contacts, key=lambda cp: cp[8])
                force = float(sum(cp[9] for cp in contacts))
                px, py, pz = deepest[6]  # the contact point on the board
                pen.samples.append((self.time_s, px, py, pz, force, max(0.0, -deepest[8]), x))

    def render_view(self, eye_m: ArrayLike, target_m: ArrayLike, width_px: int,
                    height_px: int, fov_deg: float = 50.0) -> NDArray[np.uint8]:
        """An RGB image from a free camera (z up), the robot's ink on its board and a red ball
        where each of its links' collisions pressed hardest."""
        self._paint_ink()
        c = self.client
        shown = self._show_collisions()
        view = c.computeViewMatrix(np.asarray(eye_m, dtype=float).tolist(),
                                   np.asarray(target_m, dtype=float).tolist(), [0.0, 0.0, 1.0])
        proj = c.computeProjectionMatrixFOV(fov_deg, width_px / height_px, NEAR_M, FAR_M)
        _, _, rgba, _, _ = c.getCameraImage(width_px, height_px, viewMatrix=view,
                                            projectionMatrix=proj,
                                            renderer=pybullet.ER_TINY_RENDERER, shadow=0,
                                            lightDirection=SCENE_LIGHT_DIRECTION)
        for uid in shown:
            c.removeBody(uid)
        return np.asarray(rgba, dtype=np.uint8).reshape(height_px, width_px, 4)[..., :3].copy()

    def _show_collisions(self) -> list[int]:
        """Visual-only red balls at the robot's collisions (`CollisionTrace.summary`'s listed
        contacts); returns their bodies, to be removed after rendering."""
        trace = self.collision_trace()
        if trace is None:
            return []
        contacts = trace.summary()["contacts"]
        if not contacts:
            return []
        vis = self.client.createVisualShape(pybullet.GEOM_SPHERE, radius=COLLISION_BALL_M,
                                            rgbaColor=[0.9, 0.05, 0.05, 1.0])
        return [self.client.createMultiBody(baseMass=0.0, baseVisualShapeIndex=vis,
                                            basePosition=list(contact["point_m"]))
                for contact in contacts]

    def _paint_ink(self) -> None:
        """Show the pen's ink on the board's face (a texture made of the pen trace)."""
        trace = self.pen_trace()
        if trace is None or self.robot_board is None:
            return
        if self._ink_texture is not None and self._ink_texture[0] == len(trace.times_s):
            return
        import tempfile

        import cv2

        from robotlib.backends.ink import ink_image

        spec = self.pens[ROBOT].spec
        img = ink_image(trace, INK_TEXTURE_PX_PER_M, spec.rated_force_n[1],
                        spec.ink_threshold_n)
        with tempfile.TemporaryDirectory(prefix="ink-") as tmp:
            path = f"{tmp}/ink.png"
            cv2.imwrite(path, img[:, :, ::-1])
            tex = self.client.loadTexture(path)
        self.client.changeVisualShape(self.robot_board[0], -1, textureUniqueId=tex)
        self._ink_texture = (len(trace.times_s), tex)

    # --- rendering ----------------------------------------------------------------------
    def pose(self, body: str, joints: Mapping[str, float]) -> None:
        self.set_joints(body, joints)

    def backend(self, arm: str, body: str = ROBOT, max_speed_rad_s: float | None = None
                ) -> PyBulletBackend:
        return PyBulletBackend(self, arm, key=body, max_speed_rad_s=max_speed_rad_s)

    def render(self, camera: str = "top", viewer: str = ROBOT, target: str = DEMONSTRATOR
               ) -> RenderedView:
        """Render `viewer`'s camera; labels and true positions are for `target`'s markers."""
        spec = self.bodies[viewer].robot.description.cameras[camera]
        pose = self.link_pose(viewer, spec.link)
        eye = pose[:3, 3]
        view = self.client.computeViewMatrix(eye.tolist(), (eye + pose[:3, 0]).tolist(),
                                             pose[:3, 2].tolist())
        w, h = spec.width_px, spec.height_px
        _, _, rgba, _, seg = self.client.getCameraImage(
            w, h, viewMatrix=view, projectionMatrix=projection_matrix(spec.hfov_deg,
                                                                      spec.vfov_deg, w, h),
            renderer=pybullet.ER_TINY_RENDERER, shadow=0, lightDirection=LIGHT_DIRECTION,
            flags=pybullet.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[..., :3].copy()
        seg = np.asarray(seg, dtype=np.int64).reshape(h, w)
        body = self.bodies[target]
        markers = body.robot.description.markers
        index = np.full((h, w), -1, dtype=np.int8)
        obj, link = seg & ((1 << 24) - 1), (seg >> 24) - 1
        positions = {}
        for i, m in enumerate(markers):
            link_id = body.link_index[m.sphere_link]
            index[(obj == body.uid) & (link == link_id) & (seg >= 0)] = i
            positions[m.role] = self.link_pose(target, m.sphere_link)[:3, 3]
        object_ids = np.where(seg >= 0, obj, -1).astype(np.int32)
        return RenderedView(rgb=rgb, marker_index=index, object_ids=object_ids, markers=markers,
                            marker_positions=positions, camera_pose=pose,
                            board_ids=tuple(self.boards))


class PyBulletBackend(RobotBackend):
    """One arm of a robot in a `World`: position control within each joint's effort limit
    and the speed limit, under gravity; with a pen and a board, it draws (`pen_trace`)."""

    def __init__(self, world: World, arm_name: str = "right", key: str = ROBOT,
                 max_speed_rad_s: float | None = None) -> None:
        body = world.bodies[key]
        super().__init__(body.robot.arm(arm_name), max_speed_rad_s)
        self.world, self.key = world, key
        self._body = body

    @property
    def can_draw(self) -> bool:
        return self.key in self.world.pens and self.world.robot_board is not None

    def pen_trace(self) -> PenTrace | None:
        return self.world.pen_trace(self.key)

    def collision_trace(self) -> CollisionTrace | None:
        return self.world.collision_trace(self.key)

    def scene_view(self, eye_m: ArrayLike, target_m: ArrayLike, width_px: int,
                   height_px: int) -> NDArray[np.uint8] | None:
        return self.world.render_view(eye_m, target_m, width_px, height_px)

    def _set_targets(self, targets: NDArray[np.float64]) -> None:
        for name, q, v in zip(self.joint_names, targets, self.max_speed_rad_s, strict=True):
            self.world.hold_joint(self._body, name, float(q), float(v))

    def _reset(self, q: NDArray[np.float64]) -> None:
        self.world.set_joints(self.key, dict(zip(self.joint_names, q, strict=True)))
        self._set_targets(q)
        if self.can_draw:
            self._seat_pen(q)

    def _seat_pen(self, q: NDArray[np.float64]) -> None:
        """Set-up with the pen on the board: a tip that would start inside the board starts on
        its surface instead, the spring compressed as much (within its travel)."""
        pen = self.world.pens[self.key]
        assert self.world.robot_board is not None  # can_draw
        board = self.world.robot_board[2]
        tip, axis = self.arm.pen(q)
        depth = float(board.to_board(tip + axis * pen.spec.tip_radius_m)[0])
        into = float(axis @ board.axes[0])  # how squarely the pen meets the board
        if depth <= 0 or into <= 1e-6:
            return
        x = min(pen.spec.travel_m, depth / into)
        self.world.client.resetJointState(pen.uid, pen.joint, x)

    def measured(self) -> NDArray[np.float64]:
        return self.world.joint_positions(self.key, self.joint_names)

    def step(self, dt_s: float) -> None:
        self.world.step(max(1, round(dt_s / SIM_DT_S)))
        self.time_s += dt_s


__all__ = ["PyBulletBackend", "World"]

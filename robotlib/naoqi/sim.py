"""The simulated Nao served over NAOqi (`robotlib naoqi-sim`, DESIGN.md §17): the main job's
PyBullet world (the demonstrator in front with their board, the robot, gravity, motors, the
pen) behind a libqi session that registers ALMotion, ALVideoDevice, ALRobotPosture and
ALMemory with NAOqi's names, signatures and units (`robotlib.backends.naoqi_api`).

`SimNao` owns the world in one thread (physics, the camera at the subscribed rate, paced to the
wall clock times ``speed``); the services, called on libqi's threads, exchange commands and
readings with it under a lock. `serve` runs it; `SimNao`'s docstring says how its clock runs
and what it simplifies.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import qi
import qi.logging
from numpy.typing import NDArray

from robotlib.backends import naoqi_api as api
from robotlib.backends.camera_sensor import NoiseModel, sense
from robotlib.backends.scene import default_scene
from robotlib.backends.world import DEMONSTRATOR, ROBOT, BoardPose, open_world
from robotlib.common.errors import BadInput, RuntimeFailure
from robotlib.motion.puppet import puppet_joints
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.demonstration import Demonstration, demonstration
from robotlib.robots import load_robot

TICK_S = 1.0 / 120.0  # the world's control tick: two physics steps of 1/240 s
WAIT_S = 5.0  # how long a service call waits for the world's thread (wall clock)
ARM_POSTURES_RAD = {"StandInit": (1.40, -0.20, 1.20, 0.50), "Crouch": (1.45, -0.12, 0.0, 0.05)}
START_RAD = ARM_POSTURES_RAD["Crouch"]  # the robot's arm when the server starts
IMAGE_SIGNATURE = "(iiiiiiriffff)"  # the container, typed so that its pixels cross as a raw
# buffer (an untyped Python bytes would cross as the text of its repr)


@dataclass
class _Move:
    """A timed trajectory of angleInterpolation: per joint, waypoint times (s from its start)
    and angles; done when the last time has passed."""

    joints: list[int]
    times_s: list[NDArray[np.float64]]
    angles: list[NDArray[np.float64]]
    start_q: NDArray[np.float64]
    t0_s: float | None = None  # sim time it started (set by the world's thread)
    done: threading.Event = field(default_factory=threading.Event)

    def at(self, t_s: float) -> list[tuple[int, float, bool]]:
        """(joint, target, finished) at sim time t."""
        assert self.t0_s is not None
        out = []
        for j, ts, qs, q0 in zip(self.joints, self.times_s, self.angles,
                                 self.start_q[self.joints], strict=True):
            dt = t_s - self.t0_s
            x = np.interp(dt, np.concatenate([[0.0], ts]), np.concatenate([[q0], qs]))
            out.append((j, float(x), dt >= float(ts[-1])))
        return out


class SimNao:
    """The world, its state and the services' view of it.

    One thread owns the world: it steps the physics at `TICK_S`, renders the top camera at the
    subscribed rate, and paces itself to the wall clock (times ``speed``). The services, called on
    libqi's threads, only exchange commands and readings with it under a lock. The demonstrator
    starts their motion (the registration first) when the camera is first subscribed, and rests
    their arm at their side after it. The robot's clock, in the images' timestamps, is the wall
    clock at the server's start plus the simulated time: where the world cannot keep up with the
    wall clock (rendering a frame costs 30-200 ms on a busy 2-core machine) the simulated robot's
    clock runs slow, the world and its camera with it, so that no frame is skipped for it; the
    truth of each frame (`naoqi_api.SIM_TRUTH`) holds the wall-clock time it was taken at.

    What it simplifies: ``angleInterpolation`` moves linearly between the waypoints (NAOqi's are
    smooth), within the motors' speed limits; a joint at zero stiffness ignores commands and holds
    where it is (a real one would go limp); "RArm" is the description's four arm joints; postures
    other than the arm's StandInit and Crouch are unknown (goToPosture returns False).
    """

    def __init__(self, config: ImitationConfig, speed: float = 1.0,
                 throttle_fps: float | None = None) -> None:
        if not (np.isfinite(speed) and 0 < speed <= 20):
            raise BadInput(f"--speed must be in (0, 20], got {speed:g}")
        if throttle_fps is not None and not (np.isfinite(throttle_fps) and throttle_fps > 0):
            raise BadInput(f"--throttle-fps must be > 0, got {throttle_fps:g}")
        self.config, self.speed, self.throttle_fps = config, speed, throttle_fps
        robot = load_robot(config.robot)
        self.arm = robot.arm("right")
        self.spec = robot.description.cameras["top"]
        self.names = list(self.arm.joint_names)
        self.demo_arm = load_robot("demonstrator").arm("right")
        down = np.array([[0.0, 0.0, -1.0]])
        self.demo_rest = puppet_joints(self.demo_arm, down, down)[0]
        self.demos: dict[int, Demonstration] = {
            int(config.camera_fps): demonstration(config)}
        self.lock = threading.Lock()
        self.jobs: list[tuple[Callable[[Any], Any], list[Any], threading.Event]] = []
        self.stiffness = np.zeros(len(self.names))  # a Nao wakes with its motors off
        self.measured = np.array(START_RAD, dtype=float)
        self.commanded = self.measured.copy()
        self.fraction = 1.0
        self.move: _Move | None = None
        self.memory: dict[str, Any] = {api.SIM_TIME_SCALE: float(speed)}
        self.subscribers: dict[str, int] = {}
        self.handles = 0
        self.restart = False  # a first subscriber came: the demonstration starts again
        self.fps: int | None = None  # the camera's rate, set by the first subscription
        self.image: tuple[Any, ...] | None = None
        self.image_ready = threading.Event()
        self.truth: list[list[float]] = []
        self.frames_taken = 0
        self.t_s = 0.0
        self.epoch_s = time.time()
        self.stopped = threading.Event()
        self.camera_pose = np.eye(4)

    # --- the world's thread ------------------------------------------------------------------
    def run(self, on_ready: Callable[[], None] | None = None) -> None:
        """Own the world until `stop` (blocking)."""
        scene = default_scene(self.config.robot, recording=self.config.motion_path is not None)
        rng = np.random.default_rng()
        noise = NoiseModel(self.config.noise_sigma, self.config.noise_sigma)
        names = self.demo_arm.joint_names
        with open_world(scene) as world:
            backend = world.backend("right")
            backend.reset(self.measured)
            world.pose(DEMONSTRATOR, dict(zip(names, self.demo_rest, strict=True)))
            self.camera_pose = world.render("top", viewer=ROBOT, target=DEMONSTRATOR
                                            ).camera_pose
            velocity = np.asarray(self.arm.velocity_limits, dtype=float)
            board_done = False
            frame_k, start_t = 0, 0.0  # the demonstration's next frame, and its start
            wall0 = time.monotonic()
            if on_ready is not None:
                on_ready()
            while not self.stopped.is_set():
                with self.lock:
                    jobs, self.jobs = self.jobs, []
                    board = self.memory.get(api.SIM_BOARD)
                for fn, out, done in jobs:
                    try:
                        out.append(fn(world))
                    except Exception as exc:  # handed back to the caller's thread
                        out.append(exc)
                    done.set()
                if board is not None and not board_done:
                    world.add_board(BoardPose.from_list(board))
                    board_done = True
                with self.lock:
                    self._pursue(velocity)
                    backend.max_speed_rad_s = self.fraction * velocity
                    backend.command(self.commanded)
                backend.step(TICK_S)
                self.t_s += TICK_S
                q = backend.measured()
                with self.lock:
                    self.measured = q
                    fps = self.fps if self.subscribers else None
                    restart, self.restart = self.restart, False
                if restart:  # the same frames, noise and all, for every first subscriber
                    frame_k, start_t = 0, self.t_s
                    rng = np.random.default_rng(self.config.seed)
                if fps is not None:
                    if self.t_s >= start_t + frame_k / fps:
                        self._take_frame(world, frame_k, fps, rng, noise)
                        frame_k += 1
                lag = wall0 + self.t_s / self.speed - time.monotonic()
                if lag > 0:
                    time.sleep(lag)

    def _pursue(self, velocity: NDArray[np.float64]) -> None:
        """The running angleInterpolation's targets (under the lock)."""
        move = self.move
        if move is None:
            return
        if move.t0_s is None:
            move.t0_s = self.t_s
        finished = True
        for j, target, end in move.at(self.t_s):
            if self.stiffness[j] > 0:
                self.commanded[j] = target
            finished &= end
        self.fraction = 1.0
        if finished:
            self.move = None
            move.done.set()

    def _take_frame(self, world: Any, k: int, fps: int, rng: np.random.Generator,
                    noise: NoiseModel) -> None:
        demo = self.demos.get(fps)
        if demo is None:  # a rate the server did not prepare for: made now, once
            demo = self.demos[fps] = demonstration(replace(self.config, fps=float(fps)))
        names = self.demo_arm.joint_names
        if k < demo.n_frames:
            q, phase = demo.demo_q[k], api.SIM_PHASES.index(demo.phase(k))
        else:
            q, phase = self.demo_rest, api.SIM_PHASES.index("rest")
        world.pose(DEMONSTRATOR, dict(zip(names, q, strict=True)))
        seen = sense(world.render("top", viewer=ROBOT, target=DEMONSTRATOR), self.spec, rng,
                     noise)
        stamp = self.epoch_s + self.t_s
        sec = int(stamp)
        usec = int(round((stamp - sec) * 1e6))
        if usec >= 1_000_000:
            sec, usec = sec + 1, usec - 1_000_000
        half_h, half_v = np.radians(self.spec.hfov_deg) / 2, np.radians(self.spec.vfov_deg) / 2
        image = (self.spec.width_px, self.spec.height_px, 2, api.K_YUV422_COLOR_SPACE, sec,
                 usec, seen.frame.to_bytes(), api.TOP_CAMERA, float(half_h), float(half_v),
                 float(-half_h), float(-half_v))
        stick = self.demo_arm.stick(q)
        published = self.throttle_fps is None or \
            int(k * self.throttle_fps / fps) != int((k - 1) * self.throttle_fps / fps) or k == 0
        with self.lock:
            self.frames_taken = k + 1
            if published:
                self.image = image
                self.truth.append([float(k), float(phase), time.time(), *map(float, q),
                                   *map(float, stick)])
        if published:
            self.image_ready.set()

    def on_world(self, fn: Callable[[Any], Any]) -> Any:
        """Run fn(world) on the world's thread and return its result."""
        out: list[Any] = []
        done = threading.Event()
        with self.lock:
            self.jobs.append((fn, out, done))
        if not done.wait(WAIT_S):
            raise RuntimeFailure("the simulated world did not answer")
        if isinstance(out[0], Exception):
            raise out[0]
        return out[0]

    def stop(self) -> None:
        self.stopped.set()

    # --- helpers for the services ------------------------------------------------------------
    def joint_indices(self, names: Any) -> list[int]:
        """NAOqi names (a joint, a list of joints, "RArm", "Body") -> our joint indices."""
        items = [names] if isinstance(names, str) else list(names)
        out: list[int] = []
        for n in items:
            if n in (api.RIGHT_ARM_CHAIN, "Body", "JointActuators", "Joints"):
                out.extend(range(len(self.names)))
            elif n in self.names:
                out.append(self.names.index(n))
            else:
                raise RuntimeError(f"unknown joint or chain {n!r} (this simulated Nao moves "
                                   f"{', '.join(self.names)})")
        return out


def _per_joint(values: Any, n: int) -> list[NDArray[np.float64]]:
    """NAOqi's "a value, a list of values (one per joint, or the one joint's list), or a list
    of lists" for n joints, as one array per joint."""
    if isinstance(values, int | float):
        return [np.array([float(values)])] * n
    items = list(values)
    if items and all(isinstance(v, list | tuple) for v in items):
        if len(items) != n:
            raise RuntimeError(f"{len(items)} lists for {n} joints")
        return [np.array(v, dtype=float) for v in items]
    if n == 1:
        return [np.array(items, dtype=float)]
    if len(items) != n:
        raise RuntimeError(f"{len(items)} values for {n} joints")
    return [np.array([float(v)]) for v in items]


class ALMotion:
    """The joint control, stiffness and kinematics of NAOqi's ALMotion that the arm needs."""

    def __init__(self, sim: SimNao) -> None:
        self.sim = sim

    def setStiffnesses(self, names: Any, stiffnesses: Any) -> None:
        idx = self.sim.joint_indices(names)
        values = [float(v[0]) for v in _per_joint(stiffnesses, len(idx))]
        with self.sim.lock:
            for j, v in zip(idx, values, strict=True):
                self.sim.stiffness[j] = min(1.0, max(0.0, v))

    def getStiffnesses(self, names: Any) -> list[float]:
        idx = self.sim.joint_indices(names)
        with self.sim.lock:
            return [float(self.sim.stiffness[j]) for j in idx]

    def setAngles(self, names: Any, angles: Any, fractionMaxSpeed: float) -> None:
        idx = self.sim.joint_indices(names)
        values = [float(v[0]) for v in _per_joint(angles, len(idx))]
        fraction = min(1.0, max(0.0, float(fractionMaxSpeed)))
        with self.sim.lock:
            if self.sim.move is not None:  # a new command replaces the running one
                self.sim.move.done.set()
                self.sim.move = None
            for j, v in zip(idx, values, strict=True):
                lo, hi = self.sim.arm.limits[j]
                if self.sim.stiffness[j] > 0:
                    self.sim.commanded[j] = min(hi, max(lo, v))
            self.sim.fraction = fraction

    def angleInterpolation(self, names: Any, angleLists: Any, timeLists: Any,
                           isAbsolute: bool) -> None:
        idx = self.sim.joint_indices(names)
        angles = _per_joint(angleLists, len(idx))
        times = _per_joint(timeLists, len(idx))
        for a, t in zip(angles, times, strict=True):
            if len(a) != len(t) or np.any(np.diff(t) <= 0) or t[0] <= 0:
                raise RuntimeError("each joint needs as many increasing times > 0 as angles")
        with self.sim.lock:
            start = self.sim.measured.copy()
            if not isAbsolute:
                angles = [a + start[j] for a, j in zip(angles, idx, strict=True)]
            limits = np.asarray(self.sim.arm.limits)
            angles = [np.clip(a, *limits[j]) for a, j in zip(angles, idx, strict=True)]
            if self.sim.move is not None:
                self.sim.move.done.set()
            move = _Move(idx, times, angles, start)
            self.sim.move = move
        # blocking, in the robot's time: the world may run slower than the wall clock
        last = -1.0
        while not move.done.wait(WAIT_S):
            with self.sim.lock:
                now = self.sim.t_s
            if now == last:
                raise RuntimeError("the simulated world stopped")
            last = now

    def getAngles(self, names: Any, useSensors: bool) -> list[float]:
        idx = self.sim.joint_indices(names)
        with self.sim.lock:
            q = self.sim.measured if useSensors else self.sim.commanded
            return [float(q[j]) for j in idx]

    def getLimits(self, name: str) -> list[list[float]]:
        idx = self.sim.joint_indices(name)
        arm = self.sim.arm
        return [[float(arm.limits[j][0]), float(arm.limits[j][1]),
                 float(arm.velocity_limits[j]), float(arm.joints[j].effort)] for j in idx]

    def getTransform(self, name: str, space: int, useSensorValues: bool
                     ) -> list[float]:
        if name != api.CAMERA_TOP or int(space) != api.FRAME_TORSO:
            raise RuntimeError(f"this simulated Nao gives only {api.CAMERA_TOP} in FRAME_TORSO")
        return [float(x) for x in self.sim.camera_pose.ravel()]

    def stopMove(self) -> None:
        self.killAll()

    def killAll(self) -> None:
        with self.sim.lock:
            if self.sim.move is not None:
                self.sim.move.done.set()
                self.sim.move = None
            self.sim.commanded = self.sim.measured.copy()

    def getBodyNames(self, name: str) -> list[str]:
        return [self.sim.names[j] for j in self.sim.joint_indices(name)]


class ALVideoDevice:
    """The top camera at QVGA, YUV422, 15 or 30 fps."""

    def __init__(self, sim: SimNao) -> None:
        self.sim = sim

    def subscribeCamera(self, name: str, cameraIndex: int, resolution: int,
                        colorSpace: int, fps: int) -> str:
        if int(cameraIndex) != api.TOP_CAMERA or int(resolution) != api.K_QVGA or \
                int(colorSpace) != api.K_YUV422_COLOR_SPACE:
            raise RuntimeError("this simulated Nao serves the top camera (0) at kQVGA (1) in "
                               "kYUV422ColorSpace (9)")
        if int(fps) not in api.CAMERA_RATES_FPS:
            raise RuntimeError(f"fps is 15 or 30, got {fps}")
        with self.sim.lock:
            handle = f"{name}_{self.sim.handles}"
            self.sim.handles += 1
            if not self.sim.subscribers:  # the first subscriber starts the demonstration
                self.sim.fps = int(fps)  # from its beginning, at its rate
                self.sim.restart = True
                self.sim.image = None
                self.sim.image_ready.clear()
                self.sim.truth.clear()
            self.sim.subscribers[handle] = int(fps)
        return handle

    def unsubscribe(self, handle: str) -> bool:
        with self.sim.lock:
            return self.sim.subscribers.pop(handle, None) is not None

    @qi.bind(IMAGE_SIGNATURE, (qi.String,))
    def getImageRemote(self, handle: str) -> tuple[Any, ...]:
        with self.sim.lock:
            if handle not in self.sim.subscribers:
                raise RuntimeError(f"{handle!r} is not subscribed")
        if not self.sim.image_ready.wait(WAIT_S):
            raise RuntimeError("no image yet")
        with self.sim.lock:
            assert self.sim.image is not None
            return self.sim.image

    def releaseImage(self, handle: str) -> bool:
        return True


class ALRobotPosture:
    """The arm's part of two postures."""

    def __init__(self, sim: SimNao, motion: ALMotion) -> None:
        self.sim, self.motion = sim, motion

    def goToPosture(self, postureName: str, maxSpeedFraction: float) -> bool:
        q = ARM_POSTURES_RAD.get(postureName)
        if q is None:
            return False
        fraction = min(1.0, max(0.05, float(maxSpeedFraction)))
        with self.sim.lock:
            now = self.sim.measured.copy()
        speed = fraction * np.asarray(self.sim.arm.velocity_limits)
        duration = float(np.max(np.abs(np.array(q) - now) / speed)) + 0.1
        self.motion.angleInterpolation(self.sim.names, list(q), duration, True)
        return True

    def getPostureList(self) -> list[str]:
        return list(ARM_POSTURES_RAD)


class ALMemory:
    """Keys and values; the simulated robot's own under `naoqi_api.SIM_PREFIX`."""

    def __init__(self, sim: SimNao) -> None:
        self.sim = sim

    def getData(self, key: str) -> Any:
        if key == api.SIM_PEN_TRACE:
            return self.sim.on_world(_pen_rows)
        with self.sim.lock:
            if key == api.SIM_TRUTH:
                return [list(r) for r in self.sim.truth]
            if key == api.SIM_FRAMES_TAKEN:
                return self.sim.frames_taken
            if key == api.SIM_TIME:
                return float(self.sim.t_s)
            if key.startswith("Device/SubDeviceList/") and key.endswith("/Position/Sensor/Value"):
                joint = key.split("/")[2]
                if joint in self.sim.names:
                    return float(self.sim.measured[self.sim.names.index(joint)])
            if key not in self.sim.memory:
                raise RuntimeError(f"ALMemory has no key {key!r}")
            return self.sim.memory[key]

    def insertData(self, key: str, value: Any) -> None:
        with self.sim.lock:
            if key == api.SIM_BOARD and api.SIM_BOARD in self.sim.memory:
                if list(self.sim.memory[key]) != list(value):
                    raise RuntimeError("the simulated robot's board stands already")
            self.sim.memory[key] = value

    def getDataListName(self) -> list[str]:
        with self.sim.lock:
            return [*self.sim.memory, api.SIM_PEN_TRACE, api.SIM_TRUTH, api.SIM_FRAMES_TAKEN]


def _pen_rows(world: Any) -> list[list[float]]:
    trace = world.pen_trace(ROBOT)
    if trace is None:
        return []
    return [[float(t), float(u), float(v), float(f), float(p), float(c), float(d)]
            for t, (u, v), f, p, c, d in zip(trace.times_s, trace.uv_m, trace.force_n,
                                             trace.penetration_m, trace.compression_m,
                                             trace.down, strict=True)]


def serve(sim: SimNao, listen: str, on_listening: Callable[[str], None]) -> None:
    """Listen on ``listen``, register the services, and run the world until `SimNao.stop`."""
    qi.logging.setLevel(qi.logging.SILENT)  # its errors reach the user as ours, in one line
    session = qi.Session()
    try:
        session.listenStandalone(listen)
    except RuntimeError as exc:
        raise BadInput(f"--listen {listen}: {str(exc).strip().splitlines()[-1]}") from None
    motion = ALMotion(sim)
    for name, obj in ((api.MOTION, motion), (api.VIDEO, ALVideoDevice(sim)),
                      (api.POSTURE, ALRobotPosture(sim, motion)), (api.MEMORY, ALMemory(sim))):
        session.registerService(name, obj)
    url = next((e for e in session.endpoints() if e.startswith("tcp://")), listen)
    try:
        sim.run(on_ready=lambda: on_listening(url))
    finally:
        session.close()

"""A Nao through NAOqi (DESIGN.md §17): the libqi session (`NaoqiRobot`), the right arm as a
`RobotBackend` (`NaoqiBackend`) and the top camera as a frame source (`NaoqiCamera`). Only
this module and `robotlib.naoqi` import `qi` (tests/test_architecture.py). A robot that goes
away mid-job ends it with `RobotLost`. What libqi 3.1 does at a closed or silent port, with
bytes, and when the robot dies (found by trying it) is in `NaoqiRobot`'s docstring.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import qi
import qi.logging
from numpy.typing import ArrayLike, NDArray

from robotlib.backends import naoqi_api as api
from robotlib.backends.base import CommandReport, RobotBackend
from robotlib.backends.camera_sensor import camera_model
from robotlib.backends.world import BoardPose, PenTrace
from robotlib.common.errors import BadInput, RuntimeFailure
from robotlib.robots import Arm
from robotlib.robots.description import CameraSpec
from vision.camera import Camera
from vision.frame import YUV422Frame

CONNECT_TIMEOUT_S = 4.0  # a URL that does not answer is a bad input within 5 s (DESIGN.md §17)
CALL_TIMEOUT_S = 10.0  # one call; the blocking moves (angleInterpolation) wait for their end
SPEED_FRACTION_CAP = 0.2  # of each joint's maximum speed: 95 deg/s at the Nao's shoulder
# pitch (8.27 rad/s), about the 90 deg/s the in-process controller is held to
# (ImitationConfig.max_speed_deg_s); NAOqi's own joint-control examples use 0.1-0.2
REST_SPEED_FRACTION = 0.1  # the moves to and from rest, slower still
REST_RAD = (1.45, -0.12, 0.0, 0.05)  # the right arm hanging at the side (RShoulderPitch,
# RShoulderRoll, RElbowYaw, RElbowRoll); clamped to the limits in use
_URL = re.compile(r"^tcp://[^:/\s]+:(\d{1,5})$")


class RobotLost(RuntimeFailure):
    """The connection to the robot broke during the job (exit 1)."""


def check_url(url: str) -> str:
    """A NAOqi URL, ``tcp://HOST:PORT`` (BadInput otherwise)."""
    m = _URL.match(url)
    if m is None or not 0 < int(m.group(1)) < 65536:
        raise BadInput(f"--robot-url must look like tcp://HOST:{api.DEFAULT_PORT}, got {url!r}")
    return url


class NaoqiRobot:
    """A libqi session to a robot and the services the job uses. Every call that fails because
    the connection broke raises `RobotLost`; other failures are a RuntimeFailure.

    What libqi 3.1 (the `qi` wheel) does, found by trying it on 127.0.0.1:
    - ``Session.connect(url)`` to a closed port fails at once ("Connection refused"); to a port
      that accepts but never speaks it waits without end, so the connection is made with
      ``_async=True`` and the future waited on for `CONNECT_TIMEOUT_S`.
    - Python lists, floats, ints, bools and str cross as such (a list arrives as a list, a str
      argument where NAOqi takes "names" as a str). A Python ``bytes`` inside an untyped list
      arrives as the text of its repr: the simulated robot types its image container so that its
      pixels cross as a raw buffer (a ``bytearray`` on this side); this module takes the pixels as
      any bytes-like value.
    - When the robot's process dies, a pending call fails with "Session closed", later calls with
      "Socket is not connected", and the session reports ``isConnected() == False``: the job ends
      with `RobotLost`.
    """

    def __init__(self, url: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
        self.url = check_url(url)
        qi.logging.setLevel(qi.logging.SILENT)  # libqi's own log lines: what we say in one
        self.session = qi.Session()
        try:
            self.session.connect(url, _async=True).value(int(timeout_s * 1000))
            self._services = {name: self.session.service(name, _async=True).value(
                int(timeout_s * 1000)) for name in (api.MOTION, api.VIDEO, api.POSTURE,
                                                    api.MEMORY)}
        except RuntimeError as exc:
            self.close()
            raise BadInput(f"{url}: no NAOqi robot answers ({_one_line(exc)})") from None

    def call(self, service: str, method: str, *args: Any,
             timeout_s: float | None = CALL_TIMEOUT_S) -> Any:
        """``timeout_s`` None: a blocking move, waited for as long as it runs (in steps, so
        that Ctrl-C is seen)."""
        try:
            fut = getattr(self._services[service], method)(*args, _async=True)
            if timeout_s is not None:
                return fut.value(int(timeout_s * 1000))
            while not fut.isFinished():
                time.sleep(0.05)
            return fut.value()
        except RuntimeError as exc:
            if not self.session.isConnected():
                raise RobotLost(f"{self.url}: the connection to the robot was lost "
                                f"({_one_line(exc)})") from None
            raise RuntimeFailure(f"{self.url}: {service}.{method} failed: {_one_line(exc)}"
                                 ) from None

    def memory(self, key: str) -> Any | None:
        """ALMemory's value of ``key``, or None where the robot has no such key."""
        try:
            return self.call(api.MEMORY, "getData", key)
        except RobotLost:
            raise
        except RuntimeFailure:
            return None

    @property
    def time_scale(self) -> float:
        """Robot seconds per wall-clock second: 1 on a robot; the simulated one can run
        faster."""
        v = self.memory(api.SIM_TIME_SCALE)
        return 1.0 if v is None else float(v)

    @property
    def simulated(self) -> bool:
        return self.memory(api.SIM_TIME_SCALE) is not None

    def close(self) -> None:
        try:
            self.session.close()
        except RuntimeError:
            pass


def _one_line(exc: BaseException) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__


# --- the arm ---------------------------------------------------------------------------------

def tighter_limits(arm: Arm, reported: Sequence[Sequence[float]]
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(lo, hi) per joint: the tighter of the robot's reported [min, max, ...] and the
    description's limits (BadInput if they leave a joint no range)."""
    ours = np.asarray(arm.limits, dtype=float)
    theirs = np.array([[float(r[0]), float(r[1])] for r in reported])
    if theirs.shape != ours.shape:
        raise BadInput(f"the robot reports limits for {len(theirs)} joints, the arm has "
                       f"{len(ours)}")
    lo, hi = np.maximum(ours[:, 0], theirs[:, 0]), np.minimum(ours[:, 1], theirs[:, 1])
    if np.any(lo >= hi):
        bad = [n for n, a, b in zip(arm.joint_names, lo, hi, strict=True) if a >= b]
        raise BadInput(f"the robot's limits and the description's leave no range for "
                       f"{', '.join(bad)}")
    return lo, hi


class NaoqiBackend(RobotBackend):
    """The right arm of a Nao through ALMotion: position targets by ``setAngles`` at a capped
    speed fraction, measured joints by ``getAngles(names, True)``, the control loop paced by the
    wall clock (times the simulated robot's time scale). Use as a context manager: on entry
    the arm's stiffness is read and turned on (these joints only), on exit (every path) the
    motion is stopped, the arm brought to rest and its stiffness put back as it was found."""

    def __init__(self, robot: NaoqiRobot, arm: Arm,
                 speed_fraction: float = SPEED_FRACTION_CAP) -> None:
        if not 0 < speed_fraction <= SPEED_FRACTION_CAP:
            raise BadInput(f"--speed-fraction must be in (0, {SPEED_FRACTION_CAP:g}], got "
                           f"{speed_fraction:g}")
        super().__init__(arm)
        self.robot = robot
        self.names = list(arm.joint_names)
        reported = [robot.call(api.MOTION, "getLimits", n)[0] for n in self.names]
        self.lo, self.hi = tighter_limits(arm, reported)
        self.robot_limits = np.array([[float(r[0]), float(r[1])] for r in reported])
        self.speed_fraction = speed_fraction
        self.max_speed_rad_s = speed_fraction * np.array([float(r[2]) for r in reported])
        self.scale = robot.time_scale
        self.found_stiffness: list[float] | None = None
        self._deadline = time.monotonic()
        self.round_trips_s: list[float] = []
        self._ink_from_s: float | None = None
        self.last_measured: tuple[float, NDArray[np.float64]] | None = None  # (time_s, q)

    # --- the session's life -------------------------------------------------------------
    def __enter__(self) -> NaoqiBackend:
        self.found_stiffness = [float(s) for s in
                                self.robot.call(api.MOTION, "getStiffnesses", self.names)]
        self.robot.call(api.MOTION, "setStiffnesses", self.names, [1.0] * len(self.names))
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def release(self) -> None:
        """Stop, rest, restore the stiffness (as far as the connection allows)."""
        if self.found_stiffness is None:
            return
        found, self.found_stiffness = self.found_stiffness, None
        try:
            self.stop()
            self.move_to(self.rest, REST_SPEED_FRACTION)
        except RuntimeFailure:
            pass  # the stiffness is put back even if the arm could not be rested
        try:
            self.robot.call(api.MOTION, "setStiffnesses", self.names, found)
        except RuntimeFailure:
            pass

    def stop(self) -> None:
        """Hold the arm where it is: the running target replaced by the measured joints."""
        q = self.measured()
        self.robot.call(api.MOTION, "setAngles", self.names, [float(x) for x in q],
                        self.speed_fraction)

    @property
    def rest(self) -> NDArray[np.float64]:
        return np.clip(np.array(REST_RAD), self.lo, self.hi)

    def move_to(self, q: ArrayLike, fraction: float) -> None:
        """A blocking timed move to q (angleInterpolation), at ``fraction`` of the speed."""
        goal = np.clip(np.asarray(q, dtype=float), self.lo, self.hi)
        now = self.measured()
        speed = fraction * self.max_speed_rad_s / self.speed_fraction
        duration_s = float(np.max(np.abs(goal - now) / speed)) + 0.2
        self.robot.call(api.MOTION, "angleInterpolation", self.names,
                        [float(x) for x in goal], [duration_s] * len(self.names), True,
                        timeout_s=None)

    # --- RobotBackend ---------------------------------------------------------------------
    def command(self, targets: ArrayLike) -> CommandReport:
        """Clamp to the tighter limits (the robot's and the description's), then send."""
        t = np.asarray(targets, dtype=float)
        accepted = np.clip(t, self.lo, self.hi)
        self._set_targets(accepted)
        return CommandReport(accepted=accepted, clamped=tuple(
            n for n, a, b in zip(self.names, t, accepted, strict=True) if a != b))

    def _set_targets(self, targets: NDArray[np.float64]) -> None:
        self.robot.call(api.MOTION, "setAngles", self.names, [float(x) for x in targets],
                        self.speed_fraction)

    def measured(self) -> NDArray[np.float64]:
        t0 = time.perf_counter()
        q = self.robot.call(api.MOTION, "getAngles", self.names, True)
        self.round_trips_s.append(time.perf_counter() - t0)
        self.last_measured = (self.time_s, np.array([float(x) for x in q]))
        return self.last_measured[1].copy()

    def step(self, dt_s: float) -> None:
        """Wait until the robot's clock has moved on by dt (the control rate)."""
        self._deadline = max(self._deadline + dt_s / self.scale, time.monotonic())
        time.sleep(max(0.0, self._deadline - time.monotonic()))
        self.time_s += dt_s

    def _reset(self, q: NDArray[np.float64]) -> None:
        # a real arm cannot be put anywhere at once: it moves there, slowly; the simulated
        # robot's ink counts from there on (the offline job's arm starts at the first target)
        self.move_to(q, REST_SPEED_FRACTION)
        t = self.robot.memory(api.SIM_TIME)
        self._ink_from_s = None if t is None else float(t)
        self._deadline = time.monotonic()

    # --- the board and the ink of the simulated robot ---------------------------------------
    @property
    def can_draw(self) -> bool:
        return self.robot.simulated

    def place_board(self, board: BoardPose) -> None:
        """Tell the simulated robot where its board stands (a real robot's board is where it
        is: the key is only a note in its memory)."""
        self.robot.call(api.MEMORY, "insertData", api.SIM_BOARD, board.to_list())

    def pen_trace(self) -> PenTrace | None:
        rows = self.robot.memory(api.SIM_PEN_TRACE)
        board = self.robot.memory(api.SIM_BOARD)
        if rows is None or board is None or not rows:
            return None
        a = np.array(rows, dtype=float).reshape(-1, 7)
        if self._ink_from_s is not None:
            a = a[a[:, 0] >= self._ink_from_s]
        pose = BoardPose.from_list(board)
        return PenTrace(times_s=a[:, 0], uv_m=a[:, 1:3], force_n=a[:, 3],
                        penetration_m=a[:, 4], compression_m=a[:, 5], down=a[:, 6] > 0.5,
                        board=pose)


# --- the camera -------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class RobotFrame:
    """One image from the robot's camera: the frame, its camera model (field of view from the
    container, pose from ALMotion), and the robot's timestamp (s)."""

    frame: YUV422Frame
    camera: Camera
    stamp_s: float
    received_s: float  # time.time() when it arrived here


class NaoqiCamera:
    """The top camera, subscribed at QVGA YUV422 and ``fps``; a context manager that
    unsubscribes on every exit path. `frames` yields each new image as it arrives."""

    def __init__(self, robot: NaoqiRobot, spec: CameraSpec, fps: int = 15,
                 name: str = "robotlib") -> None:
        if fps not in api.CAMERA_RATES_FPS:
            raise BadInput(f"the Nao's camera runs at 15 or 30 fps, got {fps}")
        self.robot, self.spec, self.fps, self.name = robot, spec, fps, name
        self.handle: str | None = None
        self.polls = 0

    def __enter__(self) -> NaoqiCamera:
        self.handle = str(self.robot.call(api.VIDEO, "subscribeCamera", self.name,
                                          api.TOP_CAMERA, api.K_QVGA,
                                          api.K_YUV422_COLOR_SPACE, self.fps))
        return self

    def __exit__(self, *exc: object) -> None:
        if self.handle is not None:
            handle, self.handle = self.handle, None
            try:
                self.robot.call(api.VIDEO, "unsubscribe", handle)
            except RuntimeFailure:
                pass  # the robot is gone: its subscription went with it

    def pose(self) -> NDArray[np.float64]:
        """The top camera's 4x4 pose in the torso frame, from the joint sensors."""
        m = self.robot.call(api.MOTION, "getTransform", api.CAMERA_TOP, api.FRAME_TORSO, True)
        return np.array([float(x) for x in m]).reshape(4, 4)

    def grab(self) -> tuple[Any, float]:
        """The latest image container and when it arrived."""
        assert self.handle is not None, "subscribe first (with NaoqiCamera(...))"
        img = self.robot.call(api.VIDEO, "getImageRemote", self.handle)
        received = time.time()
        self.robot.call(api.VIDEO, "releaseImage", self.handle)
        self.polls += 1
        return img, received

    def to_frame(self, img: Any, received_s: float, pose: NDArray[np.float64]) -> RobotFrame:
        """A container read field by field (BadInput if it is not QVGA YUV422)."""
        if img is None or len(img) < api.IMAGE_FIELDS:
            raise RuntimeFailure("the camera returned no image")
        w, h = int(img[api.IMG_WIDTH]), int(img[api.IMG_HEIGHT])
        if (w, h) != api.QVGA_PX or int(img[api.IMG_COLOR_SPACE]) != api.K_YUV422_COLOR_SPACE \
                or int(img[api.IMG_LAYERS]) != 2:
            raise BadInput(f"the camera sent {w}x{h}, colour space {img[api.IMG_COLOR_SPACE]},"
                           f" {img[api.IMG_LAYERS]} layers; subscribed QVGA YUV422")
        data = bytes(img[api.IMG_DATA])
        hfov = abs(float(img[api.IMG_LEFT_RAD]) - float(img[api.IMG_RIGHT_RAD]))
        vfov = abs(float(img[api.IMG_TOP_RAD]) - float(img[api.IMG_BOTTOM_RAD]))
        spec = replace(self.spec, width_px=w, height_px=h, hfov_deg=float(np.degrees(hfov)),
                       vfov_deg=float(np.degrees(vfov)))
        stamp = int(img[api.IMG_TS_S]) + 1e-6 * int(img[api.IMG_TS_US])
        return RobotFrame(YUV422Frame.from_bytes(data, w, h), camera_model(spec, pose), stamp,
                          received_s)

    def frames(self, poll_s: float = 0.004) -> Iterator[RobotFrame]:
        """Each new image (a new timestamp) as it arrives, without end."""
        last: tuple[int, int] | None = None
        pose = self.pose()
        while True:
            img, received = self.grab()
            stamp = (int(img[api.IMG_TS_S]), int(img[api.IMG_TS_US]))
            if stamp != last:
                last = stamp
                yield self.to_frame(img, received, pose)
            else:
                time.sleep(poll_s)

"""The live job on a robot through NAOqi (DESIGN.md §17): `imitate --robot-url` and `record
--robot-url`.

`imitate_live` watches a demonstration through the robot's top camera (`watch_live`, each
frame perceived as it arrives, its end found online by `EndFinder`), then runs the rest of the
offline job with the arm driven through `robotlib.backends.naoqi_client.NaoqiBackend`;
`record_live` only watches and logs; `dry_run` connects and moves nothing. A lost connection
is `RobotLost` (exit 1), with the perception log so far kept; Ctrl-C and SIGTERM stop and rest
the arm.
"""

from __future__ import annotations

import contextlib
import os
import signal
import time
from collections.abc import Generator, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotlib.backends import naoqi_api as api
from robotlib.backends.base import RobotBackend
from robotlib.backends.camera_sensor import camera_model
from robotlib.backends.naoqi_client import (
    SPEED_FRACTION_CAP,
    NaoqiBackend,
    NaoqiCamera,
    NaoqiRobot,
    RobotLost,
)
from robotlib.backends.world import BoardPose
from robotlib.common.errors import BadInput
from robotlib.common.output_files import check_output_folder, staged_outputs
from robotlib.log import topics
from robotlib.log.schema import CameraModel
from robotlib.pipeline import messages
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.demonstration import DEMONSTRATION, REGISTRATION
from robotlib.pipeline.frame_step import CAMERA, rebuilt_demonstration
from robotlib.pipeline.job import (
    IMITATE_OUTPUTS,
    NO_HOOKS,
    Extra,
    Hooks,
    finish,
    load_inputs,
)
from robotlib.pipeline.messages import open_log
from robotlib.pipeline.recorded import check_record_destination
from robotlib.pipeline.records import Observation, PerceivedFrame, Perception
from robotlib.pipeline.stick_figure_step import SOURCES
from robotlib.pipeline.watch import Watched, perceive
from robotlib.robots import Arm, load_robot
from vision.frame import YUV422Frame
from vision.stick_figure import stick_directions

REGISTRATION_FRAMES = 10  # the arm stretched out at the start, as in the offline job
REST_TOLERANCE_DEG = 20.0  # both segments within this of straight down: the arm at rest
REST_HOLD_S = 1.0  # the arm at rest this long, after it moved, ends the demonstration
MAX_WATCH_S = 180.0  # robot seconds: a demonstration whose end is not found stops here


@dataclass
class LiveCamera:
    """What the camera link did while watching."""

    fps: int
    received: int = 0
    lost: int = 0
    stamps_s: dict[int, float] = field(default_factory=dict)  # frame -> robot timestamp
    received_s: dict[int, float] = field(default_factory=dict)  # frame -> arrival (wall)
    perceived_s: dict[int, float] = field(default_factory=dict)  # frame -> perceived (wall)


def live_observations(camera: NaoqiCamera, counts: LiveCamera
                      ) -> Generator[Observation, None, None]:
    """The camera's frames as observations, numbered by the robot's timestamps from the first
    (a skipped number is a lost frame, yielded as such in its place). The camera is subscribed
    when the first observation is asked for (the perception is ready by then: no frame waits
    for it) and unsubscribed when the generator is closed."""
    with camera:
        yield from _numbered(camera, counts)


def _numbered(camera: NaoqiCamera, counts: LiveCamera) -> Iterator[Observation]:
    first: float | None = None
    last = -1
    for rf in camera.frames():
        first = rf.stamp_s if first is None else first
        index = int(round((rf.stamp_s - first) * counts.fps))
        if index <= last:
            continue  # the same frame again (a clock step back): nothing new
        for k in range(last + 1, index):
            counts.lost += 1
            yield Observation(k, _phase(k), lost=True)
        counts.received += 1
        counts.stamps_s[index] = rf.stamp_s
        counts.received_s[index] = rf.received_s
        record = CameraModel.from_camera(rf.camera, CAMERA)
        yield Observation(index, _phase(index), rf.frame, record.to_camera(), None, record,
                          time_s=rf.stamp_s - first)
        last = index


def _phase(i: int) -> str:
    return REGISTRATION if i < REGISTRATION_FRAMES else DEMONSTRATION


def at_rest(stick: NDArray[np.float64]) -> bool:
    """Both segments pointing down within `REST_TOLERANCE_DEG` (the arm hanging)."""
    if not np.all(np.isfinite(stick)):
        return False
    d = stick_directions(np.asarray(stick, dtype=float)[None])[0]
    return bool(np.all(-d[:, 2] >= np.cos(np.radians(REST_TOLERANCE_DEG))))


class EndFinder:
    """Whether a perceived frame ends the demonstration; ``end``: the number of frames that
    make it (the rest run that ended it left out).

    The end is the arm back at rest (`at_rest`) for `REST_HOLD_S` after it moved, or
    ``duration_s`` (``--duration``) when given.
    """

    def __init__(self, counts: LiveCamera, duration_s: float | None) -> None:
        self.counts, self.duration_s = counts, duration_s
        self.moved = False
        self.rest_from: int | None = None
        self.end: int | None = None

    def __call__(self, obs: Observation, p: PerceivedFrame) -> bool:
        if not obs.lost:
            self.counts.perceived_s[obs.index] = time.time()
        fps = self.counts.fps
        t_s = obs.index / fps
        if self.duration_s is not None:
            if obs.index + 1 >= max(1, round(self.duration_s * fps)):
                self.end = obs.index + 1
                return True
            return False
        if t_s >= MAX_WATCH_S:
            self.end = obs.index + 1
            return True
        if obs.index < REGISTRATION_FRAMES or not p.has_figure:
            return False
        if not at_rest(p.stick):
            self.moved, self.rest_from = True, None
            return False
        if not self.moved:
            return False
        self.rest_from = obs.index if self.rest_from is None else self.rest_from
        if (obs.index - self.rest_from + 1) / fps >= REST_HOLD_S:
            self.end = self.rest_from
            return True
        return False


def warm_up(config: ImitationConfig, table: Any, camera: NaoqiCamera) -> None:
    """Perceive a blank frame once with a throwaway source, so that the vision's compiled
    kernels are ready before the first live frame arrives."""
    spec = camera.spec
    model = camera_model(spec, camera.pose())
    blank = YUV422Frame(np.zeros((spec.height_px, spec.width_px, 2), dtype=np.uint8))
    record = CameraModel.from_camera(model, CAMERA)
    source = SOURCES[config.perception].build(table, REGISTRATION_FRAMES)
    for i in range(2):  # registering frames: the whole vision chain, no registration yet
        source.perceive(Observation(i, _phase(i), blank, record.to_camera(), None, record))


def watch_live(robot: NaoqiRobot, camera: NaoqiCamera, config: ImitationConfig,
               sink: messages.Sink | None, table: Any, duration_s: float | None,
               counts: LiveCamera) -> Watched:
    """The demonstration as the robot's camera delivers it, perceived frame by frame."""
    t0 = time.perf_counter()
    finder = EndFinder(counts, duration_s)
    warm_up(config, table, camera)
    observations = live_observations(camera, counts)
    try:
        perception = perceive(observations, config, REGISTRATION_FRAMES, table, sink,
                              until=finder)
    finally:
        observations.close()  # unsubscribed
    n = finder.end if finder.end is not None else len(perception.frames)
    print(f"watched {len(perception.frames)} frames: the demonstration is the first {n}")
    if n <= REGISTRATION_FRAMES:
        raise BadInput(f"the demonstration ended after {n} frames, within the registration")
    perception = Perception(perception.frames[:n], perception.tracking,
                            perception.segment_lengths)
    phases = [_phase(i) for i in range(n)]
    truth_q: dict[int, list[float]] = {}
    truth_s: dict[int, list[float]] = {}
    rows = robot.memory(api.SIM_TRUTH)
    for row in rows or ():
        k = int(row[0])
        if k < n:
            phases[k] = api.SIM_PHASES[int(row[1])]
            truth_q[k], truth_s[k] = list(row[3:7]), list(row[7:11])
            counts.stamps_s[k] = float(row[2])  # the wall clock when it was taken
    kept = {i for i in range(n) if i in counts.perceived_s}
    demo = rebuilt_demonstration(phases, truth_q, truth_s, kept, config, robot.url)
    return Watched(demo, perception, watch_s=time.perf_counter() - t0)


def _spread_ms(values_s: list[float]) -> dict[str, float] | None:
    v = np.array([x for x in values_s if np.isfinite(x)])
    if not v.size:
        return None
    return {"median": float(np.median(v) * 1e3), "p95": float(np.percentile(v, 95) * 1e3)}


def camera_record(counts: LiveCamera, n: int) -> dict[str, Any]:
    """What metrics.json says of the camera link: frames received and lost, and how old a
    frame was when perceived (its robot timestamp, or on the simulated robot the wall-clock
    time it was taken, to the end of its perception)."""
    ages = [counts.perceived_s[k] - counts.stamps_s[k] for k in range(n)
            if k in counts.perceived_s and k in counts.stamps_s]
    return {"fps": counts.fps, "frames_received": sum(1 for k in counts.perceived_s if k < n),
            "frames_lost": sum(1 for k in range(n) if k not in counts.perceived_s),
            "frame_age_ms": _spread_ms(ages)}


class _AfterTheFrames:
    """A sink whose messages never go back in time: the frames perceived after the end of the
    demonstration (the rest that found it) came before the execution, which the offline job
    logs from the demonstration's last frame on."""

    def __init__(self, sink: messages.Sink) -> None:
        self.sink, self.last_ns, self.shift_ns = sink, 0, 0

    def write(self, topic: str, message: Any, log_time_ns: int) -> None:
        t = log_time_ns + self.shift_ns
        if t < self.last_ns:
            self.shift_ns += self.last_ns - t
            t = self.last_ns
        self.last_ns = t
        self.sink.write(topic, message, t)


@contextlib.contextmanager
def terminated_as_interrupt() -> Iterator[None]:
    """SIGTERM handled as Ctrl-C while the arm may move (the backend's exit rests it)."""
    def handler(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


@dataclass(frozen=True)
class LiveOptions:
    """How the live job runs: the robot, the camera rate, the arm's speed fraction (at most
    `SPEED_FRACTION_CAP`), the demonstration's length if not found online, a start posture."""

    url: str
    fps: int = 15
    speed_fraction: float = SPEED_FRACTION_CAP
    duration_s: float | None = None
    dry_run: bool = False
    start_posture: str | None = None


def dry_run(robot: NaoqiRobot, arm: Arm, options: LiveOptions) -> dict[str, Any]:
    """Connect, read the limits and one camera image; move nothing."""
    backend = NaoqiBackend(robot, arm, options.speed_fraction)
    spec = load_robot(arm.robot.name).description.cameras["top"]
    with NaoqiCamera(robot, spec, options.fps) as camera:
        rf = next(camera.frames())
    height_px, width_px = rf.frame.data.shape[:2]
    limits = {n: [float(a), float(b)] for n, a, b in
              zip(arm.joint_names, backend.lo, backend.hi, strict=True)}
    print(f"{robot.url}: {'simulated' if robot.simulated else 'a'} Nao; right arm limits "
          + ", ".join(f"{n} [{a:.3f}, {b:.3f}]" for n, (a, b) in limits.items())
          + f" rad; camera {width_px}x{height_px} YUV422, field of view "
          f"{rf.camera.hfov_deg:.1f} x {rf.camera.vfov_deg:.1f} deg; nothing moved")
    return {"url": robot.url, "simulated": robot.simulated, "limits_rad": limits,
            "camera": {"width_px": width_px, "height_px": height_px,
                       "hfov_deg": rf.camera.hfov_deg, "vfov_deg": rf.camera.vfov_deg,
                       "stamp_s": rf.stamp_s},
            "speed_fraction": options.speed_fraction}


def imitate_live(config: ImitationConfig, out: Path, options: LiveOptions,
                 write_log: bool = True, force: bool = False, hooks: Hooks = NO_HOOKS
                 ) -> dict[str, Any]:
    """`robotlib imitate --robot-url`: watch live, imitate on the robot, write the results to
    ``out`` as the offline job does: a folder holding a previous run's files is refused before
    the robot is touched unless ``force``.

        connect (a URL that does not answer: BadInput within 5 s) -> the arm's limits
        -> watch: the top camera subscribed; each frame perceived as it arrives (steps 2-5 of
           `robotlib.pipeline.watch.perceive`), logged with the robot's timestamps; the
           registration first (the first `REGISTRATION_FRAMES`, the arm stretched out, as in
           the offline job); the end found online (`EndFinder`); unsubscribed
        -> steps 6-11 of the offline job (`robotlib.pipeline.job.finish`) with the arm driven
           through `robotlib.backends.naoqi_client.NaoqiBackend`.

    The demonstration's frames are numbered by the robot's timestamps, so that a frame the
    camera link dropped is counted (``robot.camera.frames_lost``) and perceived as lost in its
    place. Where the robot is the simulated one (`robotlib naoqi-sim`), its ALMemory gives what
    a robot cannot: each frame's ground truth and phase (so that the perception and the drawing
    are measured as in the offline job), and the pen's ink (``drawing.source`` "ink"); on a
    real robot the drawing is the measured joints' forward model and no perception error is
    measured.

    A lost connection ends the job with `RobotLost` (exit 1): the perception log written so far
    is kept beside the output folder (``OUT-perception.mcap.partial``, every closed chunk
    readable: `robotlib log recover`). Ctrl-C and SIGTERM stop the arm, rest it and give its
    stiffness back as it was found (`NaoqiBackend`), and unsubscribe the camera.
    """
    config.check_files(motion=False)  # the robot's camera watches: --figure or --motion only
    # names what is demonstrated (the level's defaults, the truth the metrics compare with)
    out = check_output_folder(Path(out), IMITATE_OUTPUTS, force=force)
    t_start = time.perf_counter()
    robot = NaoqiRobot(options.url)  # first: a robot that does not answer is told at once
    arm = load_robot(config.robot).arm("right")
    try:
        inputs = load_inputs(config)
        with terminated_as_interrupt():
            if options.dry_run:
                return dry_run(robot, arm, options)
            return _imitate(robot, arm, config, out, options, inputs, t_start, write_log,
                            force, hooks)
    finally:
        robot.close()


def _imitate(robot: NaoqiRobot, arm: Arm, config: ImitationConfig, out: Path,
             options: LiveOptions, inputs: Any, t_start: float, write_log: bool,
             force: bool, hooks: Hooks) -> dict[str, Any]:
    backend = NaoqiBackend(robot, arm, options.speed_fraction)
    spec = load_robot(config.robot).description.cameras["top"]
    counts = LiveCamera(options.fps)
    out.parent.mkdir(parents=True, exist_ok=True)
    kept_log = out.parent / f"{out.name}-perception.mcap.partial"

    @contextlib.contextmanager
    def on_robot(arm: Arm, max_speed_rad_s: float | None, board: BoardPose | None
                 ) -> Iterator[RobotBackend]:
        if board is not None and robot.simulated:
            backend.place_board(board)
        with backend:
            yield backend

    with staged_outputs(out, IMITATE_OUTPUTS, force=force) as staging:
        stage = staging.path
        log = stage / "perception.mcap"
        try:
            with contextlib.ExitStack() as stack:
                writer = stack.enter_context(open_log(log, config)) if write_log else None
                sink = None if writer is None else _AfterTheFrames(writer)
                if options.start_posture is not None and not robot.call(
                        api.POSTURE, "goToPosture", options.start_posture, 0.3,
                        timeout_s=60.0):
                    raise BadInput(f"the robot does not know the posture "
                                   f"{options.start_posture!r}")
                camera = NaoqiCamera(robot, spec, options.fps)
                watched = watch_live(robot, camera, config, sink, inputs.table,
                                     options.duration_s, counts)
                n = watched.demo.n_frames
                robot_section = {
                    "url": robot.url, "simulated": robot.simulated,
                    "speed_fraction": options.speed_fraction,
                    "limits_rad": [[float(a), float(b)] for a, b in
                                   zip(backend.lo, backend.hi, strict=True)],
                    "robot_limits_rad": backend.robot_limits.tolist(),
                    "camera": {**camera_record(counts, n), "polls": camera.polls}}
                try:
                    m = finish(watched, config, stage, sink, inputs.model, on_robot,
                               Extra(t_start=t_start, sections={"robot": robot_section},
                                     config={"backend": "naoqi", "robot_url": robot.url}),
                               hooks)
                except RobotLost:
                    if sink is not None and backend.last_measured is not None:
                        # the execution is logged when it ends: the arm's last known state
                        # is logged now, so that the kept log says where it was
                        t_s, q = backend.last_measured
                        sink.write(topics.JOINT_STATE, {
                            "names": list(arm.joint_names),
                            "positions_rad": [float(x) for x in q]},
                            int(round((n / config.camera_fps + t_s) * 1e9)))
                    raise
        except (RobotLost, KeyboardInterrupt) as exc:
            partial = log.with_name(log.name + ".partial")
            if partial.exists():  # kept, beside the output folder (the stage goes)
                os.replace(partial, kept_log)
                if isinstance(exc, RobotLost):
                    raise RobotLost(f"{exc}; the perception log so far is {kept_log}"
                                    ) from None
            raise
    if hooks.wrote is not None:
        hooks.wrote(out, staging.written)
    return m


def record_live(config: ImitationConfig, out: Path, options: LiveOptions,
                force: bool = False) -> Watched:
    """`robotlib record --robot-url`: watch a live demonstration and log it, without
    imitating it (the log is visibly partial while it is written, as `record`'s)."""
    if out.suffix != ".mcap":
        raise BadInput(f"--out must name a .mcap file, got {out}")
    check_record_destination(out, "file", overwrite=force)
    robot = NaoqiRobot(options.url)
    try:
        spec = load_robot(config.robot).description.cameras["top"]
        table = load_inputs(config).table
        out.parent.mkdir(parents=True, exist_ok=True)
        counts = LiveCamera(options.fps)
        with terminated_as_interrupt(), open_log(out, config, overwrite=force) as writer:
            watched = watch_live(robot, NaoqiCamera(robot, spec, options.fps), config,
                                 writer, table, options.duration_s, counts)
    finally:
        robot.close()
    seen = sum(p.has_figure for p in watched.perception.frames)
    print(f"wrote {out}: {watched.demo.n_frames} frames, {seen} with a stick figure, "
          f"{counts.lost} lost by the camera link")
    return watched

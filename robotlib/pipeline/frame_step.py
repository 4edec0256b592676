"""Step 1 of DESIGN.md §3: the demonstration as the robot's camera sees it.

Requires: the `Demonstration` and the run's configuration (scene, camera noise, seed).
Provides: one `Observation` per frame, in order: the YUV422 frame (320x240, with sensor
noise) rendered in the simulated world (`robotlib.backends.world.SimWorld`), the camera model
as the perception log records it (so that a replay of the log sees exactly the same camera),
and the frame's ground truth. A source that needs no frames (the oracle) gets observations with
the ground truth only, and no world is built. `observe_log` delivers the same observations
from a recorded perception log instead.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robotlib.backends.camera_sensor import NoiseModel, sense
from robotlib.backends.scene import default_scene
from robotlib.backends.world import DEMONSTRATOR, ROBOT, RenderedView, open_world
from robotlib.common.errors import BadInput
from robotlib.log import LogReader, Recovery, topics
from robotlib.log.schema import CameraFrame, CameraModel
from robotlib.motion import ArmMotion
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.demonstration import (
    DEMONSTRATION,
    PERFORMING,
    REGISTRATION,
    Demonstration,
)
from robotlib.pipeline.records import GroundTruth, Observation
from robotlib.robots import load_robot
from vision.frame import YUV422Frame
from vision.stick_figure import stick_directions

CAMERA = "top"  # the thesis used the Nao's top camera


@dataclass
class RenderClock:
    """Seconds spent rendering, summed over the frames (the watch's own cost, not vision's)."""

    seconds: float = 0.0


def observe(demo: Demonstration, config: ImitationConfig, with_frames: bool = True,
            clock: RenderClock | None = None) -> Iterator[Observation]:
    """The observations of the demonstration (see the module doc)."""
    if not with_frames:
        for i in range(demo.n_frames):
            yield Observation(i, demo.phase(i), truth=GroundTruth(demo.demo_q[i],
                                                                  demo.true_stick[i]))
        return
    rng = np.random.default_rng(config.seed)
    noise = NoiseModel(config.noise_sigma, config.noise_sigma)
    scene = default_scene(config.robot, recording=config.motion_path is not None)
    names = load_robot("demonstrator").arm("right").joint_names
    spec = load_robot(config.robot).description.cameras[CAMERA]
    clock = clock if clock is not None else RenderClock()
    with open_world(scene) as world:
        for i in range(demo.n_frames):
            t0 = time.perf_counter()
            world.pose(DEMONSTRATOR, dict(zip(names, demo.demo_q[i], strict=True)))
            seen = sense(world.render(CAMERA, viewer=ROBOT, target=DEMONSTRATOR), spec, rng,
                         noise)
            clock.seconds += time.perf_counter() - t0
            record = CameraModel.from_camera(seen.camera, CAMERA)
            truth = GroundTruth(demo.demo_q[i], demo.true_stick[i], seen.view.marker_positions)
            yield Observation(i, demo.phase(i), seen.frame, record.to_camera(), truth, record)


@dataclass(frozen=True, eq=False)
class LoggedDemonstration:
    """What a perception log holds of a demonstration: its frames as observations (in order),
    the demonstration rebuilt from the ground truth (NaN where the log has none), and what the
    reader could not recover."""

    demo: Demonstration
    observations: tuple[Observation, ...]
    recovery: Recovery | None


def observe_log(path: Path, config: ImitationConfig) -> LoggedDemonstration:
    """Step 1 from a recorded log: its camera frames with their recorded cameras, phases and
    ground truth (the thesis ran the networks on its logs offline, §4.6)."""
    wanted = (topics.FRAME, topics.TRUTH_JOINTS, topics.TRUTH_STICK_FIGURE,
              topics.CONTROLLER_STATE)
    with LogReader(path) as reader:
        frames: dict[int, CameraFrame] = {}
        truth_q: dict[int, list[float]] = {}
        truth_s: dict[int, list[float]] = {}
        phase: dict[int, str] = {}
        seq = -1
        for m in reader.messages(wanted):
            if m.topic == topics.FRAME:
                seq = int(m.data["seq"])
                frames[seq] = CameraFrame.from_message(m.data)
            elif seq >= 0 and m.topic == topics.TRUTH_JOINTS:
                truth_q[seq] = m.data["positions_rad"]
            elif seq >= 0 and m.topic == topics.TRUTH_STICK_FIGURE:
                truth_s[seq] = m.data["stick_rad"]
            elif seq >= 0 and m.topic == topics.CONTROLLER_STATE and \
                    m.data["state"] == "watching":
                phase[seq] = m.data.get("detail", "")
        recovery = reader.info.recovery
    if not frames:
        raise BadInput(f"{path} holds no camera frames to replay")
    # a damaged log can lose chunks in the middle: their frames are replayed as lost (no
    # frame, no truth), in their place, so that the frames after them keep their times
    n = max(frames) + 1
    phases = _fill_phases([phase.get(i, "") if i in frames else None for i in range(n)])
    demo = rebuilt_demonstration(phases, truth_q, truth_s, set(frames), config, str(path))
    with_truth = {i for i in frames if i in truth_s and i in truth_q}
    stick, demo_q = demo.true_stick, demo.demo_q
    obs = []
    for i in range(n):
        if i not in frames:
            obs.append(Observation(i, phases[i], lost=True))
            continue
        cf = frames[i]
        truth = GroundTruth(demo_q[i], stick[i]) if i in with_truth else None
        obs.append(Observation(i, phases[i],
                               YUV422Frame.from_bytes(cf.data, cf.width_px, cf.height_px),
                               cf.camera.to_camera(), truth, cf.camera))
    return LoggedDemonstration(demo, tuple(obs), recovery)


def rebuilt_demonstration(phases: list[str], truth_q: Mapping[int, Sequence[float]],
                          truth_s: Mapping[int, Sequence[float]], kept: set[int],
                          config: ImitationConfig, name: str) -> Demonstration:
    """A demonstration of ``len(phases)`` frames rebuilt from what a log or a live robot gave:
    each frame's phase, and the ground truth (joints, stick figure) of the frames in ``kept``
    that have it (NaN elsewhere, and ``has_truth`` False without any)."""
    n = len(phases)
    n_reg = sum(p == REGISTRATION for p in phases) or 10
    drawing = np.array([p == DEMONSTRATION for p in phases]) if any(phases) else \
        np.arange(n) >= n_reg
    performed = drawing | np.array([p == PERFORMING for p in phases])
    # the truth of every frame kept with its frame (a frame's truth can sit in the next chunk)
    truthful = [i for i in sorted(kept) if i in truth_s and i in truth_q]
    has_truth = bool(truthful)
    stick = np.full((n, 4), np.nan)
    demo_q = np.full((n, 4), np.nan)
    wrist = np.full((n, 3), np.nan)
    dirs = np.tile(np.array([[0.0, -1.0, 0.0]]), (n, 2, 1))  # placeholders, not truth
    if has_truth:
        stick[truthful] = [truth_s[i] for i in truthful]
        demo_q[truthful] = [truth_q[i] for i in truthful]
        pts = load_robot("demonstrator").arm("right").points(demo_q[truthful])
        wrist[truthful] = pts["wrist"] - pts["shoulder"]
        dirs[truthful] = stick_directions(stick[truthful])
    motion = ArmMotion(np.arange(n) / config.camera_fps, dirs[:, 0], dirs[:, 1], name,
                       config.camera_fps, registration_frames=n_reg)
    return Demonstration(motion=motion, demo_q=demo_q, true_stick=stick, wrist_body_m=wrist,
                         drawing=drawing, performed=performed, has_truth=has_truth,
                         scripted=config.motion_path is None and config.figure is not None)


def _fill_phases(phases: list[str | None]) -> list[str]:
    """Each lost frame's phase (None) taken from the frame before it (the first frames' from
    the first frame kept)."""
    first = next((p for p in phases if p is not None), "")
    out, last = [], first
    for p in phases:
        last = last if p is None else p
        out.append(last)
    return out


def camera_view(robot: str, demo_q: NDArray[np.float64]) -> RenderedView:
    """The robot's top camera view of the main job's scene, the demonstrator at ``demo_q``."""
    names = load_robot("demonstrator").arm("right").joint_names
    with open_world(default_scene(robot)) as world:
        world.pose(DEMONSTRATOR, dict(zip(names, demo_q, strict=True)))
        return world.render(CAMERA, viewer=ROBOT, target=DEMONSTRATOR)

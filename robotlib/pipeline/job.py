"""The main job, every step in order (DESIGN.md §3): `imitate`, `replay` and `record`.

    watch:      demonstration -> 1 frames (frame.py) -> 2-5 stick figures (classify.py,
                blobs.py, markers.py, stick_figure.py) -> bridged gaps        => Watched
    reproduce:  6 inverse models (inverse.py) -> 7 moving average (smooth.py)
                -> 8 targets (targets.py) -> 9 execution (execute.py)         => Reproduction
    measure:    10 drawing (drawing.py) -> 11 metrics (metrics.py)            => Metrics

`imitate` runs all of it, logging every message to a perception log and/or a live stream to a
station (messages.py); `replay` starts from a log's frames (step 1 from the log, the thesis's
offline run, §4.6); `record` stops after watching. The configuration (config.py) is checked
before any work, and the files it names before any output is touched.
"""

from __future__ import annotations

import contextlib
import gc
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotlib.backends.registry import BACKENDS
from robotlib.backends.scene import default_scene
from robotlib.backends.world import BoardPose
from robotlib.common.errors import BadInput
from robotlib.common.output_files import (
    Kind,
    check_destination,
    check_output_folder,
    staged_outputs,
)
from robotlib.gesture import pen_down_strokes
from robotlib.log import LogReader, LogWriter, Recovery
from robotlib.models import load_colour_table
from robotlib.pipeline import messages, plots
from robotlib.pipeline.board import pen_contact_points, place_board
from robotlib.pipeline.config import JOINTS, ImitationConfig
from robotlib.pipeline.demonstration import Demonstration, demonstration
from robotlib.pipeline.drawing import (
    Drawing,
    compare,
    drawn_path,
    joined,
    no_ink_reason,
    reference_drawing,
    robot_drawing,
    shape_error_or_none,
    true_figure,
)
from robotlib.pipeline.execute import Execution, OpenBackend, run_targets
from robotlib.pipeline.frame import LoggedDemonstration, RenderClock, observe, observe_log
from robotlib.pipeline.goal import GoalPlan, plan_goal, read_demonstration, target_demo_frames
from robotlib.pipeline.inverse import INVERSE_MODELS, InverseModel, solve
from robotlib.pipeline.metrics import (
    FrameCounts,
    InverseErrors,
    Metrics,
    ReproductionMetrics,
    StickErrors,
    Timing,
    TrackingErrors,
)
from robotlib.pipeline.records import (
    LOST,
    JointTrajectory,
    Observation,
    PerceivedFrame,
    Perception,
)
from robotlib.pipeline.records import Targets as TargetPoints
from robotlib.pipeline.smooth import WINDOW
from robotlib.pipeline.stick_figure import SOURCES, bridge_gaps, max_gap_frames
from robotlib.pipeline.targets import postprocess
from robotlib.robots import load_robot
from vision.colour_table import ColourTable

Progress = Callable[[int, int], None]

#: The files `imitate` writes to its folder; one of them there already is a previous run's
#: (refused without ``force``: `robotlib.common.output_files.check_output_folder`).
IMITATE_OUTPUTS = ("metrics.json", "drawing.png", "joints.png", "scene.png", "perception.mcap")
#: The files `replay` writes (its log is never among them, nor replaced).
REPLAY_OUTPUTS = ("metrics.json", "drawing.png", "joints.png", "scene.png")


@dataclass(frozen=True, eq=False)
class Watched:
    """What the robot saw: the demonstration and its perception, and what watching cost."""

    demo: Demonstration
    perception: Perception
    render_s: float = 0.0
    watch_s: float | None = None
    log_recovery: Recovery | None = None  # a replayed log that was damaged: what was lost


@dataclass(frozen=True, eq=False)
class Reproduction:
    """Steps 6-9: what the robot made of what it saw, and what it did."""

    joints: JointTrajectory  # the inverse model's output per frame
    closed_form: JointTrajectory  # the closed form on the same figures (the limit)
    smoothed: JointTrajectory
    targets: TargetPoints
    board: BoardPose  # where the robot's board stood (the planned one, moved by
    # `ImitationConfig.board_offset_m`)
    execution: Execution
    pen_m: NDArray[np.float64]  # (S, 3) the pen's tip in V at every control step (the model)
    inverse_s: float
    postprocess_s: float
    execution_s: float
    goal: GoalPlan | None = None  # the path and figure levels' plan (steps 6-8)


@dataclass(frozen=True, eq=False)
class Inputs:
    """Everything a run reads, loaded before any output is touched: the colour table (when the
    perception sees frames) and the inverse model."""

    table: ColourTable | None
    model: InverseModel


def load_inputs(config: ImitationConfig) -> Inputs:
    """Read the run's artefacts (BadInput, one line, for a missing or damaged one)."""
    spec = SOURCES[config.perception]
    table = load_colour_table(config.colour_table) if spec.needs_frames else None
    arm = load_robot(config.robot).arm("right")
    model = INVERSE_MODELS[config.inverse].build(arm, config.inverse_models,
                                                 config.inverse_workspace)
    return Inputs(table, model)


# --- watch: steps 1-5 ---------------------------------------------------------------------

def perceive(observations: Any, config: ImitationConfig, n_register: int,
             table: ColourTable | None, sink: messages.Sink | None = None,
             progress: Progress | None = None, n_frames: int = 0,
             until: Callable[[Observation, PerceivedFrame], bool] | None = None) -> Perception:
    """Steps 2-5 over the observations (an iterable of `Observation`), then the gaps bridged;
    every frame's messages go to ``sink``. ``until(observation, perceived)``: whether that
    frame ends the demonstration (a live camera's observations have no end of their own); the
    frame is kept."""
    source = SOURCES[config.perception].build(table, n_register)
    names = load_robot("demonstrator").arm("right").joint_names
    frames: list[PerceivedFrame] = []
    obs: Observation
    # the loop makes short-lived objects only: a full garbage collection of everything loaded
    # so far (numba's, PyBullet's) would land inside some frame's perception
    gc.collect()
    gc.freeze()
    try:
        for obs in observations:
            p = source.lost(obs) if obs.lost else source.perceive(obs)
            frames.append(p)
            if sink is not None and not obs.lost:
                messages.write_frame(sink, obs, p, config.camera_fps, names)
            if progress is not None:
                progress(obs.index + 1, n_frames)
            if until is not None and until(obs, p):
                break
    finally:
        gc.unfreeze()
    finder = getattr(source, "finder", None)
    tracking = finder.counts.as_dict() if finder is not None else None
    return Perception(bridge_gaps(frames, max_gap_frames(config.camera_fps),
                                  source.upper_directions, source.wrist_ray),
                      tracking, source.segment_lengths())


def watch(config: ImitationConfig, sink: messages.Sink | None = None,
          progress: Progress | None = None, demo: Demonstration | None = None,
          table: ColourTable | None = None) -> Watched:
    """The demonstration, as the robot saw and perceived it (steps 1-5); ``demo`` and
    ``table`` when they are already loaded."""
    t0 = time.perf_counter()
    demo = demonstration(config) if demo is None else demo
    with_frames = SOURCES[config.perception].needs_frames
    if with_frames and table is None:
        table = load_colour_table(config.colour_table)
    clock = RenderClock()
    observations: Iterable[Observation] = observe(demo, config, with_frames, clock)
    if with_frames:
        # The camera's frames first, then perception over them back to back, as from a
        # camera's frame buffer (the thesis, too, ran its networks on its logs, §4.6). The
        # renderer stands in for the camera, which costs the robot's CPU nothing; rendered
        # between two frames it left the perceiving core cold, and the same vision cost 3-7
        # times what it does on frames in memory (`robotlib bench vision`: in_loop).
        rendered = []
        for obs in observations:
            rendered.append(obs)
            if progress is not None:
                progress(obs.index + 1, demo.n_frames)
        observations = rendered
        progress = None  # the bar followed the rendering; perception takes a blink after it
    perception = perceive(observations, config, demo.registration_frames, table,
                          sink if with_frames else None, progress, demo.n_frames)
    return Watched(demo, perception, clock.seconds, watch_s=time.perf_counter() - t0)


def watch_log(logged: LoggedDemonstration, config: ImitationConfig, table: ColourTable | None,
              progress: Progress | None = None) -> Watched:
    """A recorded log's demonstration, perceived again with this configuration."""
    if not SOURCES[config.perception].needs_frames and not logged.demo.has_truth:
        raise BadInput(f"the log has no ground truth: --perception {config.perception} "
                       "needs it")
    perception = perceive(logged.observations, config, logged.demo.registration_frames,
                          table, progress=progress, n_frames=logged.demo.n_frames)
    return Watched(logged.demo, perception, log_recovery=logged.recovery)


# --- reproduce: steps 6-9 -------------------------------------------------------------------

def reproduce(watched: Watched, config: ImitationConfig,
              on_step: Callable[[float, NDArray[np.float64]], None] | None = None,
              model: InverseModel | None = None, open_backend: OpenBackend | None = None
              ) -> Reproduction:
    """Steps 6-9 of what was watched, at the configured level: the joints level's inverse
    models, moving average and targets, or the path and figure levels' goal plan (`goal`);
    then the execution (``model``: the configured inverse model, when it is already loaded;
    ``open_backend``: the robot to run on, if not the configured backend).
    The inverse models run at every level, so that `measure` can compare them."""
    arm = load_robot(config.robot).arm("right")
    demo = watched.demo
    sticks = watched.perception.sticks.copy()
    # the joints level imitates the demonstration's drawing (the thesis cropped it by hand; a
    # recording is all drawing), the others read the drawing out of everything performed
    frames = demo.drawing if config.level == JOINTS else demo.performed
    ok = np.all(np.isfinite(sticks), axis=1) & frames
    if ok.sum() < 2:
        raise BadInput(f"only {int(ok.sum())} frames of the demonstration have a perceived stick "
                       "figure: nothing to imitate")
    sticks[~ok] = np.nan
    t0 = time.perf_counter()
    if model is None:
        model = INVERSE_MODELS[config.inverse].build(arm, config.inverse_models,
                                                     config.inverse_workspace)
    joints = solve(model, arm, sticks)
    inverse_s = time.perf_counter() - t0
    closed = solve(INVERSE_MODELS["closed-form"].build(arm, None, ""), arm, sticks)
    t0 = time.perf_counter()
    smooth_q, target_q, target_frames = postprocess(joints.q, window=WINDOW,
                                                    step=config.target_step)
    smoothed = JointTrajectory(arm.joint_names, smooth_q)
    plan: GoalPlan | None = None
    if config.level == JOINTS:
        targets = TargetPoints(arm.joint_names, target_q, target_frames)
        board = place_board(arm, targets.q)
    else:
        plan = plan_goal(arm, config.level, sticks, ok, watched.perception.segment_lengths,
                         default_scene(config.robot).robot_board,
                         in_air=watched.demo.in_air)
        targets = TargetPoints(arm.joint_names, plan.pen.q, target_demo_frames(plan))
        board = plan.board
    postprocess_s = time.perf_counter() - t0
    board = board.moved(config.board_offset_m) if config.board_offset_m else board
    pen: list[NDArray[np.float64]] = []

    def step(t: float, q: NDArray[np.float64]) -> None:
        pen.append(arm.pen(q)[0])
        if on_step is not None:
            on_step(t, q)

    t0 = time.perf_counter()
    execution = run_targets(config.backend, arm, targets, np.radians(config.max_speed_deg_s),
                            step, board, open_backend)
    return Reproduction(joints, closed, smoothed, targets, board, execution, np.array(pen),
                        inverse_s, postprocess_s, time.perf_counter() - t0, plan)


# --- measure: steps 10-11 -------------------------------------------------------------------

def draw(watched: Watched, rep: Reproduction, config: ImitationConfig) -> Drawing:
    """Step 10: the robot's ink on its board against the demonstrated drawing (see
    `reference_drawing`), both read as figures."""
    arm = load_robot(config.robot).arm("right")
    plan = rep.goal
    if plan is None:
        planned_m = pen_contact_points(arm, rep.targets.q)
        pressing = None
    else:
        planned_m = pen_contact_points(arm, rep.targets.q)
        planned_m[~plan.pen.pressed] = np.nan  # pen-up travel is not part of the drawing
        pressing = plan.pen.pressed[rep.execution.step_target]
    can_draw = BACKENDS[config.backend].can_draw
    path, strokes, planned, source, pen = robot_drawing(
        rep.execution.pen, rep.board, rep.pen_m, planned_m, pressing, can_draw)
    demo_uv, reference = reference_drawing(watched.demo)
    drawing = compare(demo_uv, path, strokes, planned, source, pen,
                      no_ink_reason(rep.execution.pen) if can_draw else None)
    reading = None
    if plan is not None:
        reading = plan.reading
    else:
        with contextlib.suppress(BadInput):
            reading = read_demonstration(watched.perception.sticks, watched.demo.performed,
                                         watched.perception.segment_lengths,
                                         in_air=watched.demo.in_air)[1]
    return replace(drawing, level=config.level,
                   drawn_from=JOINTS if plan is None else plan.drawn_from,
                   demo_figure=None if reading is None else reading.figure.as_dict(),
                   perceived_shape_error=shape_error_or_none(
                       demo_uv, None if reading is None else joined(pen_down_strokes(reading))),
                   plan_shape_error=shape_error_or_none(planned, drawn_path(strokes, path)),
                   true_figure=true_figure(watched.demo, config), reference=reference)


def _spread_ms(seconds: NDArray[np.float64]) -> dict[str, float] | None:
    if not seconds.size:
        return None
    ms = 1e3 * seconds
    return {"median": float(np.median(ms)), "p95": float(np.percentile(ms, 95))}


def config_record(config: ImitationConfig) -> dict[str, Any]:
    """The configuration as metrics.json reports it."""
    workspace = None if config.inverse != "nets" else (
        "given file" if config.inverse_models is not None else config.inverse_workspace)
    out = {"figure": config.figure,
           "motion": str(config.motion_path) if config.motion_path else None,
           "perception": config.perception, "robot": config.robot, "backend": config.backend,
           "inverse": config.inverse, "seed": config.seed, "noise_sigma": config.noise_sigma,
           "fps": config.camera_fps, "inverse_workspace": workspace}
    if config.board_offset_m:
        out["board_offset_m"] = config.board_offset_m
    if config.motion_path is not None:  # how the recording was read
        out.update(phase=config.phase, motion_frame=config.motion_frame)
    return out


def measure(watched: Watched, rep: Reproduction, drawing: Drawing, config: ImitationConfig
            ) -> Metrics:
    """Step 11: everything measured (robotlib.pipeline.metrics)."""
    demo = watched.demo
    arm = load_robot(config.robot).arm("right")
    sticks = watched.perception.sticks
    seen = np.all(np.isfinite(sticks), axis=1) & demo.drawing
    perception, reproduction = StickErrors.none(), StickErrors.none()
    if demo.has_truth:
        known = np.all(np.isfinite(demo.true_stick), axis=1)  # all but frames a log lost
        perception = StickErrors.of(sticks[seen & known], demo.true_stick[seen & known])
        at = known[rep.targets.frames]
        reproduction = StickErrors.of(arm.stick(rep.execution.reached)[at],
                                      demo.true_stick[rep.targets.frames][at])
    ex = rep.execution
    n_seen = int(seen.sum())
    perceive_s = watched.perception.seconds[
        np.array([p.status != LOST for p in watched.perception.frames], dtype=bool)]
    timing = Timing(
        render_ms_per_frame=1e3 * watched.render_s / max(demo.n_frames, 1),
        perception_ms_per_frame=1e3 * float(np.mean(perceive_s)) if perceive_s.size else 0.0,
        inverse_ms_per_frame=1e3 * rep.inverse_s / n_seen,
        postprocess_ms=1e3 * rep.postprocess_s, execution_s=rep.execution_s,
        watch_s=watched.watch_s, perception_ms=_spread_ms(
            perceive_s[demo.registration_frames:]),
        vision_tracking=watched.perception.tracking)
    return Metrics(
        config=config_record(config),
        frames=FrameCounts(demo.n_frames, demo.registration_frames, int(demo.drawing.sum()),
                           n_seen, watched.perception.status_counts,
                           watched.perception.markers_unseen),
        perception=perception,
        reproduction=ReproductionMetrics(reproduction, int(len(rep.targets.q)),
                                         int(ex.reached_in_time.sum()),
                                         len(ex.clamped_targets)),
        drawing=drawing,
        inverse=InverseErrors.of(rep.joints.q, rep.closed_form.q, seen),
        timing=timing, log_recovery=watched.log_recovery,
        tracking=TrackingErrors.of(ex, rep.targets.q,
                                   np.minimum(arm.velocity_limits,
                                              np.radians(config.max_speed_deg_s))),
        board=rep.board, collisions=ex.collisions)


# --- the jobs ---------------------------------------------------------------------------------

def _progress(desc: str, total: int, quiet: bool = False) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="frame", file=sys.stderr, leave=False,
                disable=True if quiet else None)


class _Bar:
    """A progress bar made on the first report (the total is known only then)."""

    def __init__(self, desc: str, quiet: bool = False) -> None:
        self.desc = desc
        self.quiet = quiet
        self.bar: Any = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            self.bar = _progress(self.desc, total, self.quiet)
        self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def summary_table(m: dict[str, Any]) -> str:
    """The run's headline figures, for the terminal."""
    p, r, d = (m["perception"]["stick_error_deg"], m["reproduction"]["stick_error_deg"],
               m["drawing"])

    def f(x: float | None) -> str:
        return "-" if x is None else f"{x:6.2f}"

    rows = [
        "                      upper   lower  overall   (mean angle error, deg)",
        f"perception          {f(p['upper']['mean'])}  {f(p['lower']['mean'])}  "
        f"{f(p['overall']['mean'])}",
        f"reproduction        {f(r['upper']['mean'])}  {f(r['lower']['mean'])}  "
        f"{f(r['overall']['mean'])}",
        f"drawing: demonstrator '{d['demo_class']}', robot '{d['robot_class']}', "
        f"shape error {f(d['shape_error'])}, closure {f(d['closure'])}",
        f"  shape error of the perceived drawing part {f(d.get('perceived_shape_error'))}, "
        f"of the ink against the planned pen path {f(d.get('plan_shape_error'))}",
        f"inverse vs closed form: RMS {f(m['inverse']['joint_error_deg']['rms'])} deg; "
        f"frames {m['frames']['with_figure']}/{m['frames']['demonstration']} perceived",
    ]
    hits = m.get("execution", {}).get("collisions")
    if hits is not None:
        rows.append(f"collisions (links against the board or the body): {hits['count']}"
                    + (f", first at {hits['first_time_s']:.2f} s, max {hits['max_force_n']:.1f} "
                       f"N, links {', '.join(hits['links'])}" if hits["count"] else ""))
    return "\n".join(rows)


def finish(watched: Watched, config: ImitationConfig, out: Path,
           sink: messages.Sink | None = None, source: str | None = None,
           t_start: float | None = None, model: InverseModel | None = None,
           quiet: bool = False, open_backend: OpenBackend | None = None,
           extra: dict[str, Any] | None = None,
           config_extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Steps 6-11 of what was watched; writes metrics.json, drawing.png, joints.png and
    scene.png to ``out``, the execution's messages to ``sink``, and prints the summary (unless
    ``quiet``); ``open_backend``: the robot to draw on, if not the configured backend;
    ``extra``: more sections for metrics.json, ``config_extra``: more of its configuration."""
    t0 = time.perf_counter()
    bar = _progress("executing", 0, quiet)
    rep = reproduce(watched, config, on_step=lambda t, q: bar.update(1), model=model,
                    open_backend=open_backend)
    bar.close()
    drawing = draw(watched, rep, config)
    metrics = measure(watched, rep, drawing, config)
    timing = replace(metrics.timing, reproduce_s=time.perf_counter() - t0,
                     total_s=None if t_start is None else time.perf_counter() - t_start)
    metrics = replace(metrics, timing=timing, replayed_from=source,
                      extra={**metrics.extra, **(extra or {})},
                      config={**metrics.config, **(config_extra or {})})
    if sink is not None:
        messages.write_execution(sink, watched.demo.n_frames, config.camera_fps,
                                 rep.targets, rep.execution)
    m = metrics.to_json()
    title = (f"{config.name}: {config.perception} perception, {config.inverse} inverse, "
             f"{config.robot} on {(config_extra or {}).get('backend', config.backend)}")
    pen_spec = load_robot(config.robot).description.pen
    plots.plot_drawing(out / "drawing.png", drawing, title, rep.execution.pen, pen_spec)
    if rep.execution.scene_rgb is not None:
        plots.save_scene(out / "scene.png", rep.execution.scene_rgb,
                         None if rep.execution.collisions is None
                         else rep.execution.collisions.summary())
    ex = rep.execution
    plots.plot_joints(out / "joints.png", rep.joints.names, rep.joints.q, rep.smoothed.q,
                      rep.targets.q, rep.targets.frames, rep.closed_form.q, ex.measured,
                      rep.targets.frames[ex.step_target], title, config.camera_fps)
    metrics.write(out / "metrics.json")
    if not quiet:
        print(summary_table(m))
        if drawing.no_drawing_reason is not None:
            print(f"nothing was drawn: {drawing.no_drawing_reason} (metrics.json: "
                  "drawing.no_drawing_reason)", file=sys.stderr)
    return m


def check_record_destination(path: Path, kind: Kind, overwrite: bool = True) -> Path:
    """Where `record` writes its log: `check_destination`, except that missing parent folders
    are fine (they are made once every input has been read) if the nearest existing one is a
    folder."""
    if path.parent.exists():
        return check_destination(path, kind, overwrite=overwrite)
    ancestor = path.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if ancestor.is_symlink() or not ancestor.is_dir():
        raise BadInput(f"{path}: {ancestor} is not a folder")
    return path


def open_log(path: Path, config: ImitationConfig, overwrite: bool = True) -> LogWriter:
    """A new log for this run (visibly partial until it is closed complete: `LogWriter`)."""
    return LogWriter(path, metadata={messages.CONFIG_KEY: config.to_json()},
                     overwrite=overwrite)


class _Publisher:
    """The live stream as a sink."""

    def __init__(self, port: int) -> None:
        from robotlib.stream import Publisher

        self.pub = Publisher(port, queue_size=4096)
        if not self.pub.wait_connected(5.0):
            print(f"no station is listening on 127.0.0.1:{port} yet; streaming anyway "
                  "(messages are dropped until one connects)", file=sys.stderr)

    def write(self, topic: str, message: Any, log_time_ns: int) -> None:
        self.pub.publish(topic, message, log_time_ns)

    def close(self) -> None:
        self.pub.close(flush_timeout_s=10.0)
        st = self.pub.stats
        print(f"stream: published {st.published}, sent {st.sent}, dropped {st.dropped}")


def imitate(config: ImitationConfig, out: Path, write_log: bool = True,
            publish_port: int | None = None, quiet: bool = False, force: bool = False,
            names: tuple[str, ...] = IMITATE_OUTPUTS,
            extra: Callable[[Path], None] | None = None) -> dict[str, Any]:
    """The whole job; writes metrics.json, drawing.png, joints.png, scene.png (and
    perception.mcap) to the folder ``out``; with ``publish_port``, streams every message to a
    station on 127.0.0.1 too; ``quiet``: no progress bars and nothing printed (a `robotlib
    evaluate` cell).

    Nothing is lost: every input is read before any output is touched (a bad one is a
    BadInput); the results are written to a staging folder and moved into ``out`` only when
    the job has succeeded, one file at a time, leaving every other file there alone. A folder
    that holds a previous run's files (``names``) is refused before any work unless
    ``force``."""
    config.check_files()
    if publish_port is not None and not 0 < publish_port < 65536:
        raise BadInput(f"--publish needs a port in 1..65535, got {publish_port}")
    t_start = time.perf_counter()
    inputs_read = [p for p in (config.motion_path, config.colour_table,
                               config.inverse_models) if p is not None]
    out = check_output_folder(Path(out), names, force=force, inputs=inputs_read)
    demo = demonstration(config)
    inputs = load_inputs(config)
    logged = write_log and SOURCES[config.perception].needs_frames
    publisher = _Publisher(publish_port) if publish_port is not None else None
    try:
        with staged_outputs(out, names, force=force, inputs=inputs_read) as staging, \
                contextlib.ExitStack() as stack:
            stage = staging.path
            writer = (stack.enter_context(open_log(stage / "perception.mcap", config))
                      if logged else None)
            targets = [s for s in (writer, publisher) if s is not None]
            sink = messages.Sinks(targets) if targets else None
            bar = _Bar("watching", quiet)
            watched = watch(config, sink, bar, demo=demo, table=inputs.table)
            bar.close()
            m = finish(watched, config, stage, sink, t_start=t_start, model=inputs.model,
                       quiet=quiet)
            if extra is not None:  # a command's own files beside the run's (``names``)
                extra(stage)
    finally:
        if publisher is not None:
            publisher.close()
    if not quiet:
        print(f"wrote {out}: {', '.join(staging.written)}")
    return m


def recorded_config(path: Path) -> ImitationConfig:
    """The configuration of the run that recorded a log (defaults if it does not say)."""
    with LogReader(path) as reader:
        raw = reader.info.metadata.get(messages.CONFIG_KEY)
    if raw is None:
        return ImitationConfig(figure=None)
    return ImitationConfig.from_json(raw, str(path))


def replay(path: Path, out: Path, overrides: dict[str, Any], force: bool = False
           ) -> dict[str, Any]:
    """`robotlib replay`: perceive a log's frames again and imitate; write the results into
    ``out`` as `imitate` does (a previous run's files refused without ``force``; the log
    itself, even inside ``out``, never replaced). A damaged log is replayed from what can be
    read, and the console and metrics.json say what was lost."""
    out = check_output_folder(Path(out), REPLAY_OUTPUTS, force=force, inputs=[path])
    config = replace(recorded_config(path), **{k: v for k, v in overrides.items()
                                               if v is not None})
    config.check_files(motion=False)
    inputs_read = [path, *(p for p in (config.colour_table, config.inverse_models)
                           if p is not None)]
    check_output_folder(out, REPLAY_OUTPUTS, force=force, inputs=inputs_read)
    inputs = load_inputs(config)
    logged = observe_log(Path(path), config)
    if logged.recovery is not None:
        print(f"{path}: {logged.recovery.describe()}", file=sys.stderr)
    with staged_outputs(out, REPLAY_OUTPUTS, force=force, inputs=inputs_read) as staging:
        bar = _Bar("perceiving")
        watched = watch_log(logged, config, inputs.table, bar)
        bar.close()
        m = finish(watched, config, staging.path, source=str(path), model=inputs.model)
    print(f"wrote {out}: {', '.join(staging.written)}")
    return m


def record(config: ImitationConfig, out: Path, force: bool = False) -> Watched:
    """`robotlib record`: watch a demonstration and log it, without imitating it. The log is
    visibly partial while it is written (`LogWriter`); it replaces an old one (``force``) only
    when it is complete."""
    config.check_files()
    if not SOURCES[config.perception].needs_frames:
        raise BadInput(f"--perception {config.perception} sees no frames: nothing to record")
    if out.suffix != ".mcap":
        raise BadInput(f"--out must name a .mcap file, got {out}")
    check_record_destination(out, "file", overwrite=force)
    demo = demonstration(config)
    table = load_colour_table(config.colour_table)
    out.parent.mkdir(parents=True, exist_ok=True)
    bar = _Bar("watching")
    with open_log(out, config, overwrite=force) as writer:
        watched = watch(config, writer, bar, demo=demo, table=table)
    bar.close()
    seen = sum(p.has_figure for p in watched.perception.frames)
    print(f"wrote {out}: {watched.demo.n_frames} frames, {seen} with a stick figure")
    return watched

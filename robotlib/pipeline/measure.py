"""Measuring (steps 10-11 of DESIGN.md §3): the robot's drawing against the demonstrated one
(`draw`), everything measured (`measure`), and the run's files (`write_results`).
"""

from __future__ import annotations

import contextlib
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotlib.backends.registry import BACKENDS
from robotlib.backends.world import runs
from robotlib.common.errors import BadInput
from robotlib.pipeline import run_plots
from robotlib.pipeline.board import pen_contact_points
from robotlib.pipeline.config import JOINTS, ImitationConfig
from robotlib.pipeline.drawing import (
    Drawing,
    compare,
    drawn_path,
    figure_shape_errors,
    ink_program,
    joined,
    no_ink_reason,
    reference_drawing,
    robot_drawing,
    script_strokes_per_figure,
    shape_error_or_none,
    true_figure,
    true_program,
)
from robotlib.pipeline.goal import GoalPlan, perceived_hand_path, read_hand_path
from robotlib.pipeline.ink_file import INK_FILE, write_ink
from robotlib.pipeline.metrics import (
    FrameCounts,
    InverseErrors,
    Metrics,
    ReproductionMetrics,
    StickErrors,
    Timing,
    TrackingErrors,
)
from robotlib.pipeline.records import LOST
from robotlib.pipeline.reproduce import Reproduction
from robotlib.pipeline.watch import Watched
from robotlib.robots import load_robot


def draw(watched: Watched, rep: Reproduction, config: ImitationConfig) -> Drawing:
    """Step 10: the robot's ink on its board against the demonstrated drawing (see
    `reference_drawing`), both read as figures."""
    arm = load_robot(config.robot).arm("right")
    plan = rep.goal
    planned_m = pen_contact_points(arm, rep.targets.q)
    pressing = None
    if plan is not None:
        planned_m[~plan.pen.pressed] = np.nan  # pen-up travel is not part of the drawing
        pressing = plan.pen.pressed[rep.execution.step_target]
    can_draw = BACKENDS[config.backend].can_draw
    path, strokes, planned, source, pen = robot_drawing(
        rep.execution.pen, rep.board, rep.pen_m, planned_m, pressing, can_draw)
    ref = reference_drawing(watched.demo, script_strokes_per_figure(config))
    demo_uv = ref.uv
    drawing = compare(demo_uv, path, strokes, planned, source, pen,
                      no_ink_reason(rep.execution.pen) if can_draw else None)
    program = None
    if plan is not None:
        program = plan.program
    else:
        with contextlib.suppress(BadInput):
            program = read_hand_path(perceived_hand_path(
                watched.perception.sticks, watched.demo.performed,
                watched.perception.segment_lengths), in_air=watched.demo.in_air)
    reading = None if program is None else program.readings[0]
    perceived = None if program is None else joined(  # a single figure's are its own
        tuple(s for f in program.strokes(False) for s in f))
    drawn_in = None if plan is None else strokes_drawn_in(rep, plan, can_draw)
    ink = None if drawing.no_drawing_reason is not None else ink_program(
        drawing.robot_strokes or (drawing.robot_uv,), drawn_in)
    stroke_figures = (tuple(drawn_in) if drawn_in is not None
                      and len(drawn_in) == len(drawing.robot_strokes) else None)
    return replace(drawing, level=config.level,
                   drawn_from=JOINTS if plan is None else plan.drawn_from,
                   demo_figure=None if reading is None else reading.figure.as_dict(),
                   program=None if program is None else program.program.as_json(),
                   program_text=None if program is None else program.program.text,
                   layout=None if program is None else program.layout.as_dict(),
                   robot_program=None if ink is None else ink.program.as_json(),
                   robot_program_text=None if ink is None else ink.program.text,
                   robot_layout=None if ink is None else ink.layout.as_dict(),
                   robot_stroke_figures=stroke_figures,
                   figure_shape_errors=figure_shape_errors(ref.figures, drawing.robot_strokes,
                                                           stroke_figures),
                   true_program=true_program(config),
                   perceived_shape_error=shape_error_or_none(demo_uv, perceived),
                   plan_shape_error=shape_error_or_none(planned, drawn_path(strokes, path)),
                   true_figure=true_figure(watched.demo, config), reference=ref.description)


def strokes_drawn_in(rep: Reproduction, plan: GoalPlan, can_draw: bool) -> list[int] | None:
    """For each stroke of the robot's drawing (its ink, or on a backend without contact its
    pressing runs), the figure of the program it was drawn in: the figure of the target the
    controller pursued when the stroke began (a pen-up target belongs to the figure it moves
    to). None without a drawing to tell."""
    figure_of_stroke = plan.layout.figure_of_stroke
    last = len(plan.layout.figures) - 1
    stroke = plan.pen.stroke
    figure = np.full(len(stroke), last)
    upcoming = last
    for i in range(len(stroke) - 1, -1, -1):  # a pen-up target: the figure it moves to
        if stroke[i] >= 0:
            upcoming = int(figure_of_stroke[stroke[i]])
        figure[i] = upcoming
    ex = rep.execution
    if not can_draw:
        starts = [int(r[0]) for r in runs(plan.pen.pressed[ex.step_target]) if len(r) >= 2]
        return [int(figure[ex.step_target[s]]) for s in starts]
    if ex.pen is None:
        return None
    steps = np.searchsorted(ex.times_s, ex.pen.times_s[[int(r[0]) for r in ex.pen.strokes()]])
    steps = np.clip(steps, 0, len(ex.step_target) - 1)
    return [int(figure[ex.step_target[s]]) for s in steps]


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
           **({"motions": [str(p) for p in config.motion_paths]} if config.more_motions
              else {}),
           **({} if config.rest_between else {"rest_between": False}),
           "perception": config.perception, "robot": config.robot, "backend": config.backend,
           "inverse": config.inverse, "seed": config.seed, "noise_sigma": config.noise_sigma,
           "fps": config.camera_fps, "inverse_workspace": workspace}
    if config.board_offset_m:
        out["board_offset_m"] = config.board_offset_m
    if config.level != "joints":  # the robot's board (robotlib.backends.scene.robot_board)
        out["board"] = config.board
        out.update({name: getattr(config, name) for name in (
            "board_size_m", "board_distance_m", "board_height_m", "board_tilt_deg",
            "board_keep_out", "arm_start") if getattr(config, name) is not None})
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
        board=rep.board, collisions=ex.collisions,
        layout=None if rep.goal is None else rep.goal.layout.describe())


def write_results(out: Path, watched: Watched, rep: Reproduction, drawing: Drawing,
                  metrics: Metrics, config: ImitationConfig, backend: str) -> None:
    """metrics.json, ink.csv, drawing.png, joints.png and (where the backend renders)
    scene.png."""
    title = (f"{config.name}: {config.perception} perception, {config.inverse} inverse, "
             f"{config.robot} on {backend}")
    pen_spec = load_robot(config.robot).description.pen
    ex = rep.execution
    run_plots.plot_drawing(out / "drawing.png", drawing, title, ex.pen, pen_spec)
    if ex.scene_rgb is not None:
        run_plots.save_scene(out / "scene.png", ex.scene_rgb,
                             None if ex.collisions is None else ex.collisions.summary(),
                             rep.board)
    run_plots.plot_joints(out / "joints.png", rep.joints.names, rep.joints.q, rep.smoothed.q,
                      rep.targets.q, rep.targets.frames, rep.closed_form.q, ex.measured,
                      rep.targets.frames[ex.step_target], title, config.camera_fps)
    metrics.write(out / "metrics.json")
    write_ink(out / INK_FILE, drawing.robot_strokes, drawing.robot_stroke_figures)

"""Reproducing (steps 6-9 of DESIGN.md §3): each level a registered chain from the perception
to the robot's targets, then `reproduce` runs the configured level's chain and the execution.

Every chain starts with the inverse models and the moving average, which `measure` compares
at every level; ``joints`` then takes targets of the smoothed joints, ``path`` and ``figure``
read the hand path and plan the pen (`robotlib.pipeline.goal`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from robotlib.backends.world import BoardPose
from robotlib.common.errors import BadInput
from robotlib.gesture import GestureReading
from robotlib.gesture.program import ProgramReading
from robotlib.pipeline.board import place_board
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.demonstration import Demonstration
from robotlib.pipeline.execute import Execution, OpenBackend, run_targets
from robotlib.pipeline.goal import (
    BoardStrokes,
    GoalPlan,
    board_strokes,
    perceived_hand_path,
    plan_pen_of,
    program_strokes,
    read_hand_path,
    target_demo_frames,
)
from robotlib.pipeline.inverse import INVERSE_MODELS, InverseModel, solve
from robotlib.pipeline.pen_plan import approach_from
from robotlib.pipeline.records import (
    HandPath,
    InverseJoints,
    JointTrajectory,
    Perception,
    SmoothedJoints,
    Targets,
)
from robotlib.pipeline.smooth import WINDOW, moving_average
from robotlib.pipeline.steps import CHAINS, Chain, Context, Records
from robotlib.pipeline.targets import target_indices
from robotlib.pipeline.watch import Watched
from robotlib.robots import load_robot


@dataclass(frozen=True, eq=False)
class Reproduction:
    """Steps 6-9: what the robot made of what it saw, and what it did."""

    joints: JointTrajectory  # the inverse model's output per frame
    closed_form: JointTrajectory  # the closed form on the same figures (the limit)
    smoothed: JointTrajectory
    targets: Targets
    board: BoardPose  # where the robot's board stood (the planned one, moved by
    # `ImitationConfig.board_offset_m`)
    execution: Execution
    pen_m: NDArray[np.float64]  # (S, 3) the pen's tip in V at every control step (the model)
    inverse_s: float
    postprocess_s: float
    execution_s: float
    goal: GoalPlan | None = None  # the path and figure levels' plan (steps 6-8)


class Inverse:
    """The inverse model's joints of the frames imitated: the demonstration's ``drawing``
    (the joints level; the thesis cropped it by hand) or all it ``performed`` (read later)."""

    name, module = "inverse", "robotlib.pipeline.inverse"
    requires, provides = (Demonstration, Perception), (InverseJoints,)

    def __init__(self, frames: str) -> None:
        self.frames = frames

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        demo, arm, config = records[Demonstration], context.arm, context.config
        sticks = records[Perception].sticks.copy()
        frames = demo.drawing if self.frames == "drawing" else demo.performed
        ok = np.all(np.isfinite(sticks), axis=1) & frames
        if ok.sum() < 2:
            raise BadInput(f"only {int(ok.sum())} frames of the demonstration have a perceived "
                           "stick figure: nothing to imitate")
        sticks[~ok] = np.nan
        t0 = time.perf_counter()
        model = context.model
        if model is None:
            model = INVERSE_MODELS[config.inverse].build(arm, config.inverse_models,
                                                         config.inverse_workspace)
        joints = solve(model, arm, sticks)
        seconds = time.perf_counter() - t0
        closed = solve(INVERSE_MODELS["closed-form"].build(arm, None, ""), arm, sticks)
        return (InverseJoints(joints, closed, sticks, seconds),)


class Smooth:
    name, module = "smooth", "robotlib.pipeline.smooth"
    requires, provides = (InverseJoints,), (SmoothedJoints,)

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        joints = records[InverseJoints].joints
        return (SmoothedJoints(joints.names, moving_average(joints.q, WINDOW)),)


class EquallySpaced:
    name, module = "targets", "robotlib.pipeline.targets"
    requires, provides = (SmoothedJoints,), (Targets, BoardPose)

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        smoothed = records[SmoothedJoints]
        frames = target_indices(smoothed.q, step=context.config.target_step)
        targets = Targets(smoothed.names, smoothed.q[frames], frames)
        return targets, place_board(context.arm, targets.q)


class ToHandPath:
    name, module = "hand path", "robotlib.gesture.read"
    requires, provides = (Demonstration, InverseJoints, Perception), (HandPath,)

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        return (HandPath(perceived_hand_path(records[InverseJoints].sticks,
                                             records[Demonstration].performed,
                                             records[Perception].segment_lengths)),)


class Read:
    name, module = "read", "robotlib.gesture.program"
    requires, provides = (HandPath, Demonstration), (ProgramReading, GestureReading)

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        program = read_hand_path(records[HandPath].path_m, records[Demonstration].in_air)
        return program, program.readings[0]


class Retarget:
    """The reading's strokes in the board's comfortable region: the clean figure's
    (``figure``) or the path's."""

    name, module = "retarget", "robotlib.gesture.retarget"
    requires, provides = (ProgramReading,), (BoardStrokes,)

    def __init__(self, figure: bool) -> None:
        self.figure = figure

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        program = records[ProgramReading]
        strokes, drawn_from = program_strokes(program, self.figure)
        return (board_strokes(context.arm, strokes, context.config.robot_board, drawn_from,
                              [r.figure.kind for r in program.readings]),)


class PenPlanned:
    name, module = "pen plan", "robotlib.pipeline.pen_plan"
    requires, provides = (HandPath, ProgramReading, BoardStrokes), (GoalPlan, Targets, BoardPose)

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        plan = plan_pen_of(context.arm, records[HandPath].path_m, records[ProgramReading],
                           records[BoardStrokes])
        start = context.config.start_q
        if start is not None:  # from the start posture to the board, clear of it
            plan = replace(plan, pen=approach_from(context.arm, plan.board, start, plan.pen))
        return (plan, Targets(context.arm.joint_names, plan.pen.q, target_demo_frames(plan)),
                plan.board)


FROM_PERCEPTION = (Demonstration, Perception)
for chain in (
        Chain("joints", "steps 6-8 at the joints level: the arm's posture, frame by frame",
              FROM_PERCEPTION, (Inverse("drawing"), Smooth(), EquallySpaced())),
        Chain("path", "steps 6-8 at the path level: the hand's path on the board",
              FROM_PERCEPTION, (Inverse("performed"), Smooth(), ToHandPath(), Read(),
                                Retarget(figure=False), PenPlanned())),
        Chain("figure", "steps 6-8 at the figure level: the clean figure read from the path",
              FROM_PERCEPTION, (Inverse("performed"), Smooth(), ToHandPath(), Read(),
                                Retarget(figure=True), PenPlanned()))):
    CHAINS.register(chain.name, chain)


def reproduce(watched: Watched, config: ImitationConfig,
              on_step: Callable[[float, NDArray[np.float64]], None] | None = None,
              model: InverseModel | None = None, open_backend: OpenBackend | None = None
              ) -> Reproduction:
    """The configured level's chain on what was watched, then the execution (step 9;
    ``model``: the configured inverse model, when it is already loaded; ``open_backend``: the
    robot to run on, if not the configured backend)."""
    arm = load_robot(config.robot).arm("right")
    context = Context(config, arm, model=model)
    records = CHAINS[config.level].run(Records(watched.demo, watched.perception), context)
    inverse, targets = records[InverseJoints], records[Targets]
    board = records[BoardPose]
    board = board.moved(config.board_offset_m) if config.board_offset_m else board
    pen: list[NDArray[np.float64]] = []

    def step(t: float, q: NDArray[np.float64]) -> None:
        pen.append(arm.pen(q)[0])
        if on_step is not None:
            on_step(t, q)

    t0 = time.perf_counter()
    execution = run_targets(config.backend, arm, targets, np.radians(config.max_speed_deg_s),
                            step, board, open_backend)
    postprocess_s = sum(s for name, s in context.seconds.items() if name != "inverse")
    return Reproduction(inverse.joints, inverse.closed_form, records[SmoothedJoints], targets,
                        board, execution, np.array(pen), inverse.seconds, postprocess_s,
                        time.perf_counter() - t0, records.get(GoalPlan))

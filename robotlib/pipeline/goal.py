"""The path and figure levels' steps (DESIGN.md §14), as the ``path`` and ``figure`` chains
run them (`robotlib.pipeline.reproduce`): `perceived_hand_path` -> `read_hand_path` ->
`program_strokes` -> `board_strokes` -> `plan_pen_of`, and `target_demo_frames` for the metrics.

The perceived segment lengths are a ratio only (pixels, or registration units): the hand path
is scaled to the demonstrator model's arm (`ARM_LENGTH_M`), the size the recogniser's
tolerances are stated for. The strokes (the path's pen-down strokes, or the clean figure's)
keep their aspect, orientation and direction of travel in the board's comfortable region
(README: imitating the goal).
"""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotlib.arc_length import cumulative_arc_length
from robotlib.backends.world import BoardPose
from robotlib.common.errors import BadInput, RuntimeFailure
from robotlib.gesture import hand_path
from robotlib.gesture.layout import BoardLayout, plan_layout
from robotlib.gesture.program import ProgramReading, read_program
from robotlib.pipeline.config import FIGURE, PATH
from robotlib.pipeline.pen_plan import PenPlan, lift_height, plan_pen
from robotlib.pipeline.pen_reach import comfortable_region
from robotlib.robots import Arm, load_robot
from vision.stick_figure import stick_directions

REGION_MARGIN_M = 0.01  # free border kept inside the comfortable region
#: On a thin region the border is at most this share of its shorter side: the region's edges
#: are verified reachable (`pen_reach.comfortable_region`), and a full 1 cm border left a
#: 1.5 cm strip of the 3.5 cm region of the board tilted 30 deg back, where the robot's
#: circle, triangle and cross were read as `other` (`robotlib evaluate --figures circle,
#: triangle,cross,line-left --level figure --from-rest --boards all`, README).
SMALL_REGION_MARGIN_SHARE = 0.15
#: The least border: the pen's largest deviation from its planned path, 2.7 mm
#: (metrics.json `drawing.pen.ink_from_plan_max_mm`, `square*2` from rest on the default
#: board), rounded up. A program that cannot be laid out legibly inside the border above is
#: laid out again inside this one, on the thin boards: the region's edges are reachable.
PEN_BORDER_M = 0.003


def arm_length_m() -> tuple[float, float]:
    """The demonstrator model's upper and lower arm lengths (metres)."""
    return load_robot("demonstrator").arm("right").segment_lengths()


# the demonstrator model's arm, shoulder to wrist (robotlib/robots/data/demonstrator.toml)
ARM_LENGTH_M = float(sum(arm_length_m()))


def perceived_hand_path(sticks: NDArray[np.float64], performed: NDArray[np.bool_],
                        lengths: tuple[float, float] | None) -> NDArray[np.float64]:
    """The hand path of the performed frames' perceived figures (N, 3), metres, NaN elsewhere
    (see the module doc); ``lengths`` None: the demonstrator model's own proportions."""
    s = np.asarray(sticks, dtype=float)
    if s.ndim != 2 or s.shape[1] != 4:
        raise BadInput(f"stick figures are (N, 4), got {s.shape}")
    d = stick_directions(s)
    try:
        path = hand_path(d[:, 0], d[:, 1], arm_length_m() if lengths is None else lengths,
                         ARM_LENGTH_M)
    except BadInput:
        raise BadInput(f"the registered segment lengths must be positive, got {lengths}"
                       ) from None
    path[~np.asarray(performed, dtype=bool)] = np.nan
    return path


def read_hand_path(path_m: NDArray[np.float64], in_air: bool = False) -> ProgramReading:
    """The hand path's reading as a program (each figure's drawing part, plane and figure;
    ``in_air`` for a recording, `robotlib.gesture.program.read_program`: a path without a rest
    between figures is read as one, as `robotlib.gesture.read_gesture` reads it); BadInput when
    no drawing can be read."""
    try:
        return read_program(path_m, in_air)
    except BadInput as exc:
        raise BadInput(f"no drawing could be read from the perceived hand path: {exc}") from None


#: Each figure's strokes of a program, in order (each (K, 2), board metres).
ProgramStrokes = tuple[tuple[NDArray[np.float64], ...], ...]


@dataclass(frozen=True, eq=False)
class BoardStrokes:
    """The strokes to draw (as read: ``drawn_from`` "path" or "figure"), on the demonstrator's
    drawing plane, and their layout in the comfortable region of the robot's board, figure by
    figure."""

    drawn_from: str  # PATH or FIGURE (the figure level falls back to the path for `other`)
    figure_strokes_uv_m: ProgramStrokes  # each figure's, laid out on the demonstrator's plane
    layout: BoardLayout  # each figure's placement on the robot's board
    board: BoardPose


def program_strokes(program: ProgramReading, figure: bool) -> tuple[ProgramStrokes, str]:
    """Each figure's strokes to draw and what they are drawn from: the clean figures'
    (``figure``; the path's for a figure read as ``other``: FIGURE only when every figure is
    clean) or the path's pen-down strokes (PATH), laid out as demonstrated."""
    clean = figure and all(r.figure.kind != "other" for r in program.readings)
    return program.strokes(figure), FIGURE if clean else PATH


def board_strokes(arm: Arm, strokes: ProgramStrokes, board: BoardPose, drawn_from: str,
                  kinds: Sequence[str] | None = None) -> BoardStrokes:
    """The program's strokes (each figure's, as `program_strokes` lays them out) placed on the
    robot's board by `robotlib.gesture.layout.plan_layout`, each figure no smaller than its
    kind (``kinds``, in order) is legible at: in the board's comfortable region,
    beside its keep-out regions, the demonstrated layout kept, scaled as one or re-laid (a
    RuntimeFailure when it cannot be drawn inside a border of `PEN_BORDER_M` either)."""
    try:
        region = comfortable_region(arm.robot.name, board, lift_height(arm))
    except BadInput as exc:
        raise RuntimeFailure(f"nothing can be drawn on this board: {exc}") from None
    margin = min(REGION_MARGIN_M, SMALL_REGION_MARGIN_SHARE * min(region.size_m))
    # too thin for legible figures inside the border: inside the pen's own (a single figure
    # is drawn as large as it fits, legible or not)
    try:
        layout = plan_layout(strokes, region, board.keep_out_m, margin, kinds)
    except RuntimeFailure:
        if margin <= PEN_BORDER_M:
            raise
        layout = plan_layout(strokes, region, board.keep_out_m, PEN_BORDER_M, kinds)
    else:
        if margin > PEN_BORDER_M and not layout.legible(kinds):
            with contextlib.suppress(RuntimeFailure):
                layout = plan_layout(strokes, region, board.keep_out_m, PEN_BORDER_M, kinds)
    return BoardStrokes(drawn_from, strokes, layout, board)


@dataclass(frozen=True, eq=False)
class GoalPlan:
    """Steps 6-8 at the path and figure levels: the hand path read (``program``), the strokes
    drawn (as read, and laid out on the robot's board: ``placed``) and the pen's targets."""

    hand_path_m: NDArray[np.float64]  # (N, 3), NaN outside the performed frames
    program: ProgramReading
    placed: BoardStrokes
    pen: PenPlan

    @property
    def drawn_from(self) -> str:
        """PATH or FIGURE (the figure level falls back to the path for `other`)."""
        return self.placed.drawn_from

    @property
    def layout(self) -> BoardLayout:
        """The program's figures on the board."""
        return self.placed.layout

    @property
    def board(self) -> BoardPose:
        return self.placed.board


def plan_pen_of(arm: Arm, path_m: NDArray[np.float64], program: ProgramReading,
                placed: BoardStrokes) -> GoalPlan:
    """The pen's plan for the placed strokes (`robotlib.pipeline.pen_plan`), with all that
    led to it."""
    pen = plan_pen(arm, placed.board, placed.layout.strokes)
    return GoalPlan(path_m, program, placed, pen)


def target_demo_frames(plan: GoalPlan) -> NDArray[np.int64]:
    """The demonstration frame each pen target stands for (M,): each figure's pressing
    targets, in order, map by their share of that figure's ink length onto its drawing part's
    frames by their share of its path (exact at the path level, proportional for a clean
    figure); a target off the board takes the frame of the pressing target nearest before it
    (the first ones, the first's). This lines the robot's posture up with the demonstrator's
    (`reproduction`)."""
    pressed = np.flatnonzero(plan.pen.pressed)
    figure_of_stroke = np.array(plan.layout.figure_of_stroke)
    mapped = np.zeros(len(pressed), dtype=np.int64)
    for k, reading in enumerate(plan.program.readings):
        mine = figure_of_stroke[plan.pen.stroke[pressed]] == k
        if not mine.any():
            continue
        part, uv = reading.part, reading.path_uv_m
        demo_arc = cumulative_arc_length(uv)
        frames_of_part = np.arange(part.first, part.first + len(uv))
        ink = plan.pen.uv_m[pressed[mine]]
        ink_arc = cumulative_arc_length(ink, counted=np.diff(plan.pen.stroke[pressed[mine]]) == 0)
        share = ink_arc / ink_arc[-1] if ink_arc[-1] > 0 else np.zeros_like(ink_arc)
        mapped[mine] = np.rint(np.interp(share * demo_arc[-1], demo_arc, frames_of_part))
    out = np.empty(len(plan.pen.q), dtype=np.int64)
    last = mapped[0]
    j = 0
    for i in range(len(out)):
        if j < len(pressed) and pressed[j] == i:
            last = mapped[j]
            j += 1
        out[i] = last
    return out

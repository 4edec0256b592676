"""The path and figure levels' steps (DESIGN.md §14), as the ``path`` and ``figure`` chains
run them (`robotlib.pipeline.reproduce`): `perceived_hand_path` -> `read_hand_path` ->
`board_strokes` -> `plan_pen_of`, and `target_demo_frames` for the metrics.

The perceived segment lengths are a ratio only (pixels, or registration units): the hand path
is scaled to the demonstrator model's arm (`ARM_LENGTH_M`), the size the recogniser's
tolerances are stated for. The strokes (the path's pen-down strokes, or the clean figure's)
keep their aspect, orientation and direction of travel in the board's comfortable region
(README: imitating the goal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotlib.arc_length import cumulative_arc_length
from robotlib.backends.world import BoardPose
from robotlib.common.errors import BadInput, RuntimeFailure
from robotlib.gesture import (
    GestureReading,
    Placement,
    Region,
    hand_path,
    pen_down_strokes,
    read_gesture,
)
from robotlib.gesture.layout import Layout, plan_layout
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


def arm_length_m() -> tuple[float, float]:
    """The demonstrator model's upper and lower arm lengths (metres)."""
    return load_robot("demonstrator").arm("right").segment_lengths()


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


def read_hand_path(path_m: NDArray[np.float64], in_air: bool = False) -> GestureReading:
    """The hand path's reading (the drawing part, its plane and its figure; ``in_air`` for a
    recording, `robotlib.gesture.read_gesture`); BadInput when no drawing can be read."""
    try:
        return read_gesture(path_m, in_air)
    except BadInput as exc:
        raise BadInput(f"no drawing could be read from the perceived hand path: {exc}") from None


@dataclass(frozen=True, eq=False)
class BoardStrokes:
    """The strokes to draw (as read: ``drawn_from`` "path" or "figure"), on the demonstrator's
    drawing plane and placed in the comfortable region of the robot's board."""

    drawn_from: str  # PATH or FIGURE (the figure level falls back to the path for `other`)
    strokes_uv_m: tuple[NDArray[np.float64], ...]  # on the demonstrator's drawing plane
    region: Region
    placement: Placement  # the strokes on the robot's board
    board: BoardPose
    layout: Layout | None = None  # the program's figures on the board


def board_strokes(arm: Arm, reading: GestureReading, board: BoardPose, figure: bool
                  ) -> BoardStrokes:
    """The reading's strokes on the board: the clean figure's (``figure``; the path's for a
    drawing read as ``other``) or the path's pen-down strokes (see the module doc), laid out
    as a program of one figure in the board's comfortable region beside its keep-out regions
    (`robotlib.gesture.layout.plan_layout`; a RuntimeFailure when it cannot be drawn)."""
    if figure and reading.figure.kind != "other":
        strokes, drawn_from = tuple(reading.figure.strokes), FIGURE
    else:
        strokes, drawn_from = pen_down_strokes(reading), PATH
    try:
        region = comfortable_region(arm.robot.name, board, lift_height(arm))
    except BadInput as exc:
        raise RuntimeFailure(f"nothing can be drawn on this board: {exc}") from None
    margin = min(REGION_MARGIN_M, SMALL_REGION_MARGIN_SHARE * min(region.size_m))
    layout = plan_layout((strokes,), region, board.keep_out_m, margin)
    placement = layout.figures[0]
    return BoardStrokes(drawn_from, strokes, region, placement, board, layout)


@dataclass(frozen=True, eq=False)
class GoalPlan:
    """Steps 6-8 at the path and figure levels: the hand path read, the strokes drawn (as
    read: ``drawn_from`` "path" or "figure"; and placed on the robot's board) and the pen's
    targets."""

    hand_path_m: NDArray[np.float64]  # (N, 3), NaN outside the performed frames
    reading: GestureReading
    drawn_from: str  # PATH or FIGURE (the figure level falls back to the path for `other`)
    strokes_uv_m: tuple[NDArray[np.float64], ...]  # on the demonstrator's drawing plane
    region: Region
    placement: Placement  # the strokes on the robot's board
    board: BoardPose
    pen: PenPlan
    layout: Layout | None = None  # the program's figures on the board


def plan_pen_of(arm: Arm, path_m: NDArray[np.float64], reading: GestureReading,
                placed: BoardStrokes) -> GoalPlan:
    """The pen's plan for the placed strokes (`robotlib.pipeline.pen_plan`), with all that
    led to it."""
    pen = plan_pen(arm, placed.board, placed.placement.strokes)
    return GoalPlan(path_m, reading, placed.drawn_from, placed.strokes_uv_m, placed.region,
                    placed.placement, placed.board, pen, placed.layout)


def target_demo_frames(plan: GoalPlan) -> NDArray[np.int64]:
    """The demonstration frame each pen target stands for (M,): the pressing targets, in
    order, map by their share of the ink's length onto the drawing part's frames by their
    share of its path (exact at the path level, proportional for a clean figure); a target off
    the board takes the frame of the pressing target nearest before it (the first ones, the
    first's). This lines the robot's posture up with the demonstrator's (`reproduction`)."""
    part, uv = plan.reading.part, plan.reading.path_uv_m
    demo_arc = cumulative_arc_length(uv)
    frames_of_part = np.arange(part.first, part.first + len(uv))
    pressed = np.flatnonzero(plan.pen.pressed)
    ink = plan.pen.uv_m[pressed]
    ink_arc = cumulative_arc_length(ink, counted=np.diff(plan.pen.stroke[pressed]) == 0)
    share = ink_arc / ink_arc[-1] if ink_arc[-1] > 0 else np.zeros_like(ink_arc)
    at = share * demo_arc[-1]
    mapped = np.rint(np.interp(at, demo_arc, frames_of_part)).astype(np.int64)
    out = np.empty(len(plan.pen.q), dtype=np.int64)
    last = mapped[0]
    j = 0
    for i in range(len(out)):
        if j < len(pressed) and pressed[j] == i:
            last = mapped[j]
            j += 1
        out[i] = last
    return out

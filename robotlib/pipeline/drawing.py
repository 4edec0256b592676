"""Step 10 of DESIGN.md §3: the drawn figures, compared (DESIGN.md §8).

Requires: the demonstrated drawing and the robot's pen path (its ink on a backend that draws).
Provides: a `Drawing`: both drawings on their boards, the shape error (`shape_error`: 100
points by arc length a side, centred, unit RMS radius, no rotation removed, either traversal;
the robot's ink at the precision its pen is placed to, `INK_RESOLUTION_M`),
the closure, both read as figures by `robotlib.gesture`'s recogniser (the hline/vline/circle
class is derived from those figures), and how the pen pressed.

A board point is (u, v) = (-y, z) of the drawer's frame (`board_uv`): u right, v up. NaN rows
separate pen-down strokes; a pen-up move has no length. No ink, no drawing: a run whose pen
left none has no class, figure or shape error, and ``no_drawing_reason`` says why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.arc_length import resample_by_arc_length
from robotlib.backends.world import BoardPose, PenTrace, runs
from robotlib.common.errors import BadInput
from robotlib.gesture import FigureName, recognise_strokes
from robotlib.gesture.program import InkProgram, read_ink_program, read_program
from robotlib.motion.figures import figure_truth, figure_waypoints
from robotlib.motion.program import parse_program
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.demonstration import Demonstration
from robotlib.pipeline.pen_plan import TRACE_STEP_M

RESAMPLE_POINTS = 100  # DESIGN.md §8: the shape error compares 100 points a side
# A drawing that ends this near its start (`closure`, a fraction of the figure's own size, its
# bounding box's diagonal) is closed: a line's closure is 1, a cross's of two strokes crossing
# at right angles 0.7, a circle or a polygon closed within a third of its size below 0.3.
CLOSED_MAX_CLOSURE = 0.3
# The robot's ink is measured at the precision its pen is placed to: its targets lie
# `pen_plan.TRACE_STEP_M` (2 mm, twice the pen's 1 mm reach tolerance) apart. Finer than that
# the ink's samples (one a physics step, 0.1 mm apart) hold the tip slipping back and forth
# where it lands and lifts, about 1 mm twice over (a10_s4_t3's circle, 6 cm across), over
# board points it has already inked: the ink on the board is the same, but its arc length
# grew by 2-4 mm at each end and every point resampled after it moved along, by up to 0.15 of
# the figure's RMS radius (ink against plan 0.083, 0.026 at this resolution; against the
# demonstration 0.109 and 0.058, the plan against it 0.064). So each stroke of the ink is
# thinned to points this far apart before it is resampled (`resolved`).
INK_RESOLUTION_M = TRACE_STEP_M


def board_uv(points_m: ArrayLike) -> NDArray[np.float64]:
    """Points (N, 3) in the drawer's frame -> board coordinates (N, 2): u = -y (right), v = z."""
    p = np.asarray(points_m, dtype=float)
    return np.stack([-p[:, 1], p[:, 2]], axis=-1)


def _check(path: ArrayLike, what: str) -> NDArray[np.float64]:
    """A board path (N, 2) with at least two finite rows (NaN rows separate strokes)."""
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise BadInput(f"{what}: a board path is (N, 2), got {p.shape}")
    if np.count_nonzero(np.all(np.isfinite(p), axis=1)) < 2:
        raise BadInput(f"{what}: a board path needs at least two finite points")
    return p


def _resampled(path: ArrayLike, n: int) -> NDArray[np.float64]:
    return resample_by_arc_length(_check(path, "resample"), n)


def joined(strokes: tuple[NDArray[np.float64], ...]) -> NDArray[np.float64]:
    """Strokes (each (K, 2)) as one board path with a NaN row between strokes."""
    gap = np.full((1, 2), np.nan)
    parts = [x for s in strokes for x in (gap, np.asarray(s, dtype=float))][1:]
    return np.concatenate(parts) if parts else np.zeros((0, 2))


def normalise(path: ArrayLike) -> NDArray[np.float64]:
    """Centred and scaled to unit RMS radius (no rotation)."""
    return _unit(_resampled(path, RESAMPLE_POINTS))


def _unit(p: NDArray[np.float64]) -> NDArray[np.float64]:
    p = p - p.mean(axis=0)
    rms = np.sqrt(np.mean(np.sum(p**2, axis=1)))
    return p / rms if rms > 0 else p


def _strokes_of(path: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """The finite runs of a path whose NaN rows separate strokes."""
    return [path[r] for r in runs(np.all(np.isfinite(path), axis=1))]


def resolved(stroke: ArrayLike, resolution_m: float = INK_RESOLUTION_M) -> NDArray[np.float64]:
    """A stroke's points (K, 2) thinned to ``resolution_m``: each point kept is that far from
    the one kept before it, the last point kept too (`INK_RESOLUTION_M`)."""
    p = np.asarray(stroke, dtype=float)
    if len(p) < 2:
        return p
    keep = [0]
    for i in range(1, len(p)):
        if np.linalg.norm(p[i] - p[keep[-1]]) >= resolution_m:
            keep.append(i)
    if keep[-1] != len(p) - 1:
        keep.append(len(p) - 1)
    return p[keep]


def drawn_path(strokes: tuple[NDArray[np.float64], ...], path: NDArray[np.float64]
               ) -> NDArray[np.float64]:
    """What a robot drew, for the shape errors: its strokes with the pen lifted between them
    (`joined`), or ``path`` when it has none, each stroke at the ink's resolution
    (`resolved`)."""
    parts = tuple(strokes) if strokes else tuple(_strokes_of(np.asarray(path, dtype=float)))
    return joined(tuple(resolved(s) for s in parts)) if parts else path


def resampled_pair(path_a: ArrayLike, path_b: ArrayLike, n: int = RESAMPLE_POINTS
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Both paths resampled to n points by arc length. Two drawings of as many strokes are
    resampled stroke by stroke, each stroke given the same number of points on both sides
    (by its mean share of the pen-down length): so a point never falls at one drawing's
    stroke end and the other's next stroke start."""
    a, b = np.asarray(path_a, dtype=float), np.asarray(path_b, dtype=float)
    sa, sb = _strokes_of(a), _strokes_of(b)
    if not (len(sa) == len(sb) > 1):
        return _resampled(a, n), _resampled(b, n)
    la = np.array([path_length(s) for s in sa])
    lb = np.array([path_length(s) for s in sb])
    if la.sum() == 0 or lb.sum() == 0:
        return _resampled(a, n), _resampled(b, n)
    share = 0.5 * (la / la.sum() + lb / lb.sum()) * n
    counts = np.maximum(np.floor(share).astype(int), 1)
    for k in np.argsort(counts - share)[:max(n - int(counts.sum()), 0)]:
        counts[k] += 1  # the largest remainders get the points left
    pick = [(_resampled(x, c), _resampled(y, c))
            for x, y, c in zip(sa, sb, counts, strict=True) if len(x) >= 2 and len(y) >= 2]
    if not pick:
        return _resampled(a, n), _resampled(b, n)
    return np.concatenate([x for x, _ in pick]), np.concatenate([y for _, y in pick])


def shape_error(path_a: ArrayLike, path_b: ArrayLike) -> float:
    """DESIGN.md §8's shape error between two board paths (0 = the same shape)."""
    b = np.asarray(path_b, dtype=float)
    best = np.inf
    for other in (b, b[::-1]):  # backwards: the strokes in reverse order, each reversed
        pa, pb = resampled_pair(path_a, other)
        best = min(best, float(np.sqrt(np.mean(np.sum((_unit(pa) - _unit(pb)) ** 2, axis=1)))))
    return best


def loop_shape_error(path_a: ArrayLike, path_b: ArrayLike) -> float | None:
    """`shape_error` with the start of a closed drawing free: for a closed ``path_a`` (closure
    at most `CLOSED_MAX_CLOSURE`) the least over every start point of ``path_b``, taken round
    it either way; None for an open ``path_a``. Beside `shape_error`, which counts a closed
    figure begun elsewhere as a different shape, it tells a mis-cut start from a mis-drawn
    shape (not DESIGN.md §8's metric: a diagnostic)."""
    if closure(path_a) > CLOSED_MAX_CLOSURE:
        return None
    a, b = normalise(path_a), normalise(path_b)
    best = np.inf
    for c in (b, b[::-1]):
        for k in range(len(c)):
            best = min(best, float(np.mean(np.sum((a - np.roll(c, k, axis=0)) ** 2, axis=1))))
    return float(np.sqrt(best))


def closure(path: ArrayLike) -> float:
    """Start-end gap divided by the figure's size (its bounding-box diagonal)."""
    p = _check(path, "closure")
    p = p[np.all(np.isfinite(p), axis=1)]
    size = float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))
    return float(np.linalg.norm(p[-1] - p[0]) / size) if size > 0 else 0.0


# what a drawing's robot path was measured from: the pen's ink on the board, or the forward
# model of the joints where a backend draws no ink
INK = "ink"
FORWARD_MODEL = "forward-model path (the kinematic backend: no contact)"
MM_PER_M = 1e3  # the pen's penetration is reported in millimetres
# a planned segment's squared length is at least this (m^2): a repeated target is a point
_TINY_M2 = 1e-24
INK_LENGTH_STEP = 8  # physics samples per point when measuring ink length (30 Hz at 240 Hz)


@dataclass(frozen=True)
class PenStats:
    """How the pen pressed (DESIGN.md §15)."""

    max_force_n: float
    mean_force_n: float  # over the samples with the pen down
    max_penetration_mm: float
    strokes: int
    inked_fraction: float  # ink length over the planned pen path's length
    # how far the ink lies from the planned pen path (its pen-down strokes), millimetres:
    # the median and the largest over the ink's points; None without a planned stroke
    ink_from_plan_median_mm: float | None = None
    ink_from_plan_max_mm: float | None = None


@dataclass(frozen=True, eq=False)
class Drawing:
    """Step 10's output: the two drawings and how they compare (None where there is no
    demonstrated figure, e.g. a replayed log without ground truth). The robot's drawing is its
    ink (``source`` "ink"); a backend without contact reports its pen's forward-model path."""

    demo_uv: NDArray[np.float64] | None  # (K, 2) the demonstrator's wrist on their board
    robot_uv: NDArray[np.float64]  # (S, 2) the robot's ink, its strokes in time order
    robot_strokes: tuple[NDArray[np.float64], ...]  # each (K, 2), board coordinates
    planned_uv: NDArray[np.float64]  # (M, 2) where the targets put the pen on the board
    source: str  # INK or FORWARD_MODEL
    shape_error: float | None
    closure: float | None
    demo_closure: float | None
    inked_fraction: float | None
    pen: PenStats | None
    # the goal levels (DESIGN.md §14): what was imitated, what the robot drew from, and the
    # figures recognised (`robotlib.gesture`), each as `Figure.as_dict` (the robot's without a
    # segment); what the demonstrated drawing (``demo_uv``) is
    level: str = "joints"
    drawn_from: str = "joints"
    demo_figure: dict[str, object] | None = None
    robot_figure: dict[str, object] | None = None
    true_figure: dict[str, object] | None = None  # a scripted figure: what it is
    reference: str | None = None
    # where the shape error comes from: the drawing part read from the perceived hand path
    # against the reference (perception and segmentation), and the ink against the pen's
    # planned path on the board (execution)
    perceived_shape_error: float | None = None
    plan_shape_error: float | None = None
    # `loop_shape_error`: a closed demonstrated drawing's shape error with its start free
    loop_shape_error: float | None = None
    no_drawing_reason: str | None = None  # why the robot drew nothing (None: it drew)
    # several figures (`robotlib.gesture.program`): the demonstration read as a program
    # (`Program.as_json`, its ``text`` and `Layout.as_dict`), the robot's ink read as one by
    # the same recogniser, and a scripted program's truth (each figure's kind, direction,
    # corners, in order); a single figure is a program of one
    program: list[dict[str, object]] | None = None
    program_text: str | None = None
    layout: dict[str, object] | None = None
    robot_program: list[dict[str, object]] | None = None
    robot_program_text: str | None = None
    robot_layout: dict[str, object] | None = None
    true_program: list[dict[str, object]] | None = None
    # for each of `robot_strokes`, the program's figure it was drawn in (None: no program)
    robot_stroke_figures: tuple[int, ...] | None = None
    # each demonstrated figure's shape error against the robot's ink of that figure
    # (`figure_shape_errors`): the figures' own shapes, wherever the layout put them; None
    # for a figure the robot left no ink of
    figure_shape_errors: tuple[float | None, ...] | None = None

    @property
    def figure_shape_error_max(self) -> float | None:
        """The worst figure's shape error; None without per-figure errors or when the robot
        left no ink of some figure."""
        e = self.figure_shape_errors
        if not e or any(x is None for x in e):
            return None
        return max(x for x in e if x is not None)

    @property
    def demo_class(self) -> str | None:
        """The demonstrated figure's class (`FigureName.drawing_class`); None: none was read."""
        name = FigureName.of(self.demo_figure)
        return None if name is None else name.drawing_class

    @property
    def robot_class(self) -> str | None:
        """The robot's figure's class; ``other`` for ink too small to read, None when the
        robot drew nothing (``no_drawing_reason``)."""
        if self.no_drawing_reason is not None:
            return None
        name = FigureName.of(self.robot_figure)
        return "other" if name is None else name.drawing_class


def path_length(uv: NDArray[np.float64]) -> float:
    """Length of a board path (N, 2); NaN rows separate strokes (no length across them)."""
    if len(uv) < 2:
        return 0.0
    step = np.linalg.norm(np.diff(uv, axis=0), axis=1)
    return float(step[np.isfinite(step)].sum())


def ink_strokes(trace: PenTrace) -> tuple[NDArray[np.float64], ...]:
    """The pen-down runs of a trace as board paths."""
    return tuple(trace.uv_m[run] for run in trace.strokes())


def pen_stats(trace: PenTrace, strokes: tuple[NDArray[np.float64], ...],
              planned_uv: NDArray[np.float64]) -> PenStats:
    down = trace.down
    ink = sum(path_length(np.concatenate([s[::INK_LENGTH_STEP], s[-1:]])) for s in strokes)
    planned = path_length(planned_uv)
    off = distances_to_path(np.concatenate(strokes), planned_uv) if strokes else np.zeros(0)
    off = off[np.isfinite(off)]
    return PenStats(
        max_force_n=float(trace.force_n.max(initial=0.0)),
        mean_force_n=float(trace.force_n[down].mean()) if down.any() else 0.0,
        max_penetration_mm=MM_PER_M * float(trace.penetration_m.max(initial=0.0)),
        strokes=len(strokes), inked_fraction=ink / planned if planned > 0 else 0.0,
        ink_from_plan_median_mm=MM_PER_M * float(np.median(off)) if off.size else None,
        ink_from_plan_max_mm=MM_PER_M * float(off.max()) if off.size else None)


def distances_to_path(points: NDArray[np.float64], path: NDArray[np.float64],
                      chunk: int = 512) -> NDArray[np.float64]:
    """(K,) each point's distance to the nearest segment of ``path`` (N, 2), whose NaN rows
    separate strokes (no segment across them); inf for every point when it has none.

    >>> distances_to_path(np.array([[0.5, 1.0], [3.0, 0.0]]),
    ...                   np.array([[0.0, 0.0], [1.0, 0.0], [np.nan, np.nan], [2.0, 0.0]])).tolist()
    [1.0, 2.0]
    """
    a, b = path[:-1], path[1:]
    keep = np.all(np.isfinite(a), axis=1) & np.all(np.isfinite(b), axis=1)
    a, b = a[keep], b[keep]
    if len(a) == 0:
        return np.full(len(points), np.inf)
    d = b - a
    dd = np.maximum(np.einsum("ij,ij->i", d, d), _TINY_M2)
    out = np.empty(len(points))
    for k in range(0, len(points), chunk):
        p = points[k:k + chunk, None, :] - a[None]
        t = np.clip(np.einsum("kij,ij->ki", p, d) / dd, 0.0, 1.0)
        out[k:k + chunk] = np.linalg.norm(p - t[..., None] * d, axis=2).min(axis=1)
    return out


def no_ink_reason(trace: PenTrace | None) -> str | None:
    """Why a pen left no ink (at least two inked samples), or None when it inked."""
    if trace is None:
        return "there was no board in the robot's world"
    if int(trace.down.sum()) >= 2:
        return None
    if not (trace.force_n > 0).any():
        return "the pen never touched the board"
    return ("the pen touched the board but never pressed on it harder than its inking "
            "threshold")


def robot_drawing(trace: PenTrace | None, board: BoardPose, pen_path_m: NDArray[np.float64],
                  planned_m: NDArray[np.float64], pressing: NDArray[np.bool_] | None = None,
                  can_draw: bool = True
                  ) -> tuple[NDArray[np.float64], tuple[NDArray[np.float64], ...],
                             NDArray[np.float64], str, PenStats | None]:
    """The robot's drawing on its board: its ink (``can_draw``: a backend whose pen meets the
    board; no trace, no board: no ink), or on a backend without contact its pen's path
    (``pressing``: the control steps that pursued a target on the board; the rest is pen-up
    travel, not drawn). NaN rows of ``planned_m`` separate planned strokes.

    Returns (the path, its strokes, the planned path, the source, the pen's figures)."""
    planned = board.to_board(planned_m)[:, 1:]
    if not can_draw:
        path = board.to_board(pen_path_m)[:, 1:]
        if pressing is None:
            return path, (path,), planned, FORWARD_MODEL, None
        strokes = tuple(path[r] for r in runs(pressing) if len(r) >= 2)
        drawn = np.concatenate(strokes) if strokes else np.zeros((0, 2))
        return drawn, strokes, planned, FORWARD_MODEL, None
    if trace is None:
        return np.zeros((0, 2)), (), planned, INK, None
    strokes = ink_strokes(trace)
    path = np.concatenate(strokes) if strokes else np.zeros((0, 2))
    return path, strokes, planned, INK, pen_stats(trace, strokes, planned)


def compare(demo_uv: NDArray[np.float64] | None, robot_uv: NDArray[np.float64],
            strokes: tuple[NDArray[np.float64], ...] = (),
            planned_uv: NDArray[np.float64] | None = None, source: str = INK,
            pen: PenStats | None = None, no_drawing_reason: str | None = None) -> Drawing:
    """The drawings compared (see the module doc). A robot that left no ink (or less than two
    points of it) has drawn nothing: no class, no closure, no shape error, and
    ``no_drawing_reason`` (or a plain one) says why. The shape errors measure the ink's
    ``strokes`` (``robot_uv`` when none are given) with the pen lifted between them, and
    ``demo_uv``'s NaN rows separate the demonstrated pen-down strokes."""
    planned = np.zeros((0, 2)) if planned_uv is None else planned_uv
    inked = None if pen is None else pen.inked_fraction
    if len(robot_uv) < 2:
        reason = no_drawing_reason or "the robot's drawing has fewer than two points"
        return Drawing(demo_uv, robot_uv, strokes, planned, source, None, None,
                       None if demo_uv is None else closure(demo_uv), inked, pen,
                       no_drawing_reason=reason)
    figure = ink_figure(strokes or (robot_uv,))
    if demo_uv is None:
        return Drawing(None, robot_uv, strokes, planned, source, None, closure(robot_uv), None,
                       inked, pen, robot_figure=figure)
    drawn = drawn_path(strokes, robot_uv)
    return Drawing(demo_uv, robot_uv, strokes, planned, source, shape_error(demo_uv, drawn),
                   closure(robot_uv), closure(demo_uv), inked, pen, robot_figure=figure,
                   loop_shape_error=loop_shape_error(demo_uv, drawn))


def shape_error_or_none(path_a: ArrayLike | None, path_b: ArrayLike | None) -> float | None:
    """`shape_error`, or None when either path is missing or has fewer than two points."""
    if path_a is None or path_b is None:
        return None
    try:
        return shape_error(path_a, path_b)
    except BadInput:
        return None


@dataclass(frozen=True, eq=False)
class Reference:
    """The demonstrated drawing the robot's is compared with (`reference_drawing`): ``uv``
    (K, 2), NaN rows between its pen-down strokes, or None without ground truth; what it is
    (``description``); and ``figures``, the same drawing split into its figures in the order
    drawn (each joined like ``uv``), or None where it cannot be split."""

    uv: NDArray[np.float64] | None
    description: str | None
    figures: tuple[NDArray[np.float64], ...] | None = None


def reference_drawing(demo: Demonstration, strokes_per_figure: tuple[int, ...] | None = None
                      ) -> Reference:
    """The demonstrated drawing the robot's is compared with, on the demonstrator's board or
    drawing plane, and what it is: a script's drawing frames (its truth), or the drawing part
    read from a recording's true hand path (`robotlib.gesture`); None without ground truth.
    NaN rows separate its pen-down strokes: a cross's pen-up move is not part of the drawing.

    Its figures: a recording's are the figures read from its true hand path; a script's are
    its drawing strokes taken in order, ``strokes_per_figure`` of them for each figure (the
    script's own: `robotlib.motion.figures.figure_waypoints`), when the counts agree."""
    if not demo.has_truth:
        return Reference(None, None)
    if demo.scripted:
        what = "the script's drawing frames"
        frames = np.flatnonzero(demo.drawing)
        if not frames.size:
            return Reference(board_uv(demo.wrist_body_m[demo.drawing]), what)
        span = slice(frames[0], frames[-1] + 1)
        uv = board_uv(demo.wrist_body_m[span])
        uv[~demo.drawing[span]] = np.nan
        return Reference(uv, what, _split_strokes(_strokes_of(uv), strokes_per_figure))
    path = demo.wrist_body_m.copy()
    path[~demo.performed] = np.nan
    try:
        program = read_program(path, demo.in_air)
    except BadInput:
        return Reference(board_uv(demo.wrist_body_m[demo.performed]), "every performed "
                         "frame (no drawing part could be read from the true hand path)")
    # each figure's pen-down strokes (a single figure's are its reading's, unmoved)
    strokes = program.strokes(False)
    uv = joined(tuple(s for f in strokes for s in f))
    figures = tuple(joined(f) for f in strokes)
    if len(program.readings) > 1:
        parts = ", ".join(f"{r.part.first}-{r.part.last}" for r in program.readings)
        return Reference(uv, (
            f"the drawing parts read from the true hand path (frames {parts}, pen-down "
            "strokes), each on its fitted plane, laid out on the first one's"), figures)
    part = program.readings[0].part
    return Reference(uv, (
        f"the drawing part read from the true hand path (frames {part.first}-{part.last}, "
        f"pen-down strokes) on its fitted plane"), figures)


def _split_strokes(strokes: list[NDArray[np.float64]], counts: tuple[int, ...] | None
                   ) -> tuple[NDArray[np.float64], ...] | None:
    """Strokes taken in order, ``counts[k]`` of them joined for figure k; None when the
    counts do not add up to the strokes."""
    if counts is None or sum(counts) != len(strokes) or min(counts, default=0) < 1:
        return None
    ends = np.cumsum((0, *counts))
    return tuple(joined(tuple(strokes[a:b])) for a, b in zip(ends[:-1], ends[1:], strict=True))


def figure_shape_errors(figures: tuple[NDArray[np.float64], ...] | None,
                        strokes: tuple[NDArray[np.float64], ...],
                        stroke_figures: tuple[int, ...] | None
                        ) -> tuple[float | None, ...] | None:
    """Each demonstrated figure's `shape_error` against the robot's strokes drawn in it (each
    at the ink's resolution, `drawn_path`): the figures' own shapes, wherever the layout put
    them and at whatever scale. None for a figure the robot drew no stroke of (or a single
    point); None altogether without figures or without each stroke's figure."""
    if figures is None or stroke_figures is None or len(stroke_figures) != len(strokes):
        return None
    out: list[float | None] = []
    for k, reference in enumerate(figures):
        own = tuple(s for s, f in zip(strokes, stroke_figures, strict=True) if f == k)
        out.append(shape_error_or_none(reference, drawn_path(own, np.zeros((0, 2))))
                   if own else None)
    return tuple(out)


def ink_figure(strokes: tuple[NDArray[np.float64], ...]) -> dict[str, object] | None:
    """The robot's ink read by the demonstration's recogniser (no segment: DESIGN.md §8);
    None when there is no ink to read."""
    inked = [s for s in strokes if len(s) >= 2]
    if not inked:
        return None
    try:
        figure = recognise_strokes(inked).as_dict()
    except BadInput:
        return None
    figure.pop("segment", None)
    return figure


def ink_program(strokes: tuple[NDArray[np.float64], ...],
                drawn_in: list[int] | None = None) -> InkProgram | None:
    """The robot's ink read as a program (`read_ink_program`; ``drawn_in``: each stroke's
    figure, by when it was drawn); None when there is no ink to read."""
    try:
        return read_ink_program(strokes, drawn_in)
    except BadInput:
        return None


def true_program(config: ImitationConfig) -> list[dict[str, object]] | None:
    """A scripted program's truth: each figure's kind, direction and corners, in order."""
    if config.figure is None or config.motion_path is not None:
        return None
    return [{"kind": k, "direction": d, "corners": c}
            for k, d, c in parse_program(config.figure, from_rest=config.from_rest).truth()]


def script_strokes_per_figure(config: ImitationConfig) -> tuple[int, ...] | None:
    """A scripted demonstration's strokes per figure, in order (a cross draws two, every other
    figure one: `figure_waypoints`); None for a recording."""
    if config.figure is None or config.motion_path is not None:
        return None
    return tuple(len(figure_waypoints(spec))
                 for spec in parse_program(config.figure, from_rest=config.from_rest).specs)


def true_figure(demo: Demonstration, config: ImitationConfig) -> dict[str, object] | None:
    """A scripted figure's truth: what it should be read as, and its drawing frames (None for
    a program of several figures: `true_program`)."""
    if not demo.scripted or config.figure is None or not demo.drawing.any():
        return None
    specs = parse_program(config.figure, from_rest=config.from_rest).specs
    if len(specs) > 1:
        return None
    kind, direction, corners = figure_truth(specs[0])
    frames = np.flatnonzero(demo.drawing)
    return {"kind": kind, "direction": direction, "corners": corners,
            "segment": [int(frames[0]), int(frames[-1])]}

"""The figure models and their description lengths (the explained-path score).

Every hypothesis "points a..b of the path are figure X" (`Hypothesis`) gets a cost in metres
of path, a description length in the spirit of Rissanen's minimum description length
(Rissanen 1978, "Modeling by shortest data description", Automatica 14); the cheapest
hypothesis wins. No model is trained: the constants below are geometric and each has a
physical reading.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import partial

import numpy as np
from numpy.typing import NDArray

from robotlib.gesture.ellipse import Ellipse, fit_ellipse
from robotlib.gesture.pieces import (
    PathMeasure,
    PieceTables,
    chain_breaks,
    chain_costs,
    sphere_depth,
    turning,
)
from robotlib.gesture.reach import REACH_PRICE, move_cost
from robotlib.gesture.records import (
    LINE_DIRECTIONS,
    CrossFit,
    EllipseFit,
    FreeFit,
    Geometry,
    LineFit,
    PolygonFit,
    WaveFit,
)

# The tolerance within which a point counts as explained: the larger of an absolute part and a
# relative one. The absolute part is three times the path's own jitter (`jitter_m`: a Kinect
# skeleton jitters by a few centimetres; 2-3° of perception noise per arm segment move the hand
# by about 2 cm), and never below a centimetre. The relative part: people draw in the air to
# about a tenth of the figure's size.
TAU_FLOOR_M = 0.01
JITTER_SIGMAS = 3.0
TAU_REL = 0.10
# A robot's ink is no Kinect's skeleton: its line lies where the pen put it, and the pen puts
# it within `PEN_PRECISION_M` of where it was meant: half the ballpoint's 1.5 mm line
# (`robotlib.backends.ink.LINE_WIDTH_M`), the pen IK's 1 mm reach tolerance
# (`robotlib.pipeline.pen_reach.REACH_TOLERANCE_M`) and a few mm of the spring-loaded tip's
# slip along the board (assumed). Ink is read to that floor: at the human floor a circle
# smaller than 4 cm lies within a centimetre of its inscribed triangle (half its radius), and
# the robot's small circles were read as triangles, its squares as circles.
PEN_PRECISION_M = 0.005
INK_TAU_FLOOR_M = PEN_PRECISION_M
# Out of the plane a figure drawn in the air wobbles more: the hand moves on a sphere about the
# shoulder, whose sagitta over a figure as wide as the arm is long is about a fifth of it; and a
# depth sensor (Kinect) is noisiest along its viewing axis, which is the demonstrator's depth:
# twice the absolute in-plane tolerance.
TAU_DEPTH_REL = 0.20
TAU_DEPTH_ABS_FACTOR = 2.0
# The price of one model parameter, in metres of path: one tolerance. A parameter coded to the
# tolerance's precision is worth having only if it explains more path than the tolerance band is
# wide (minimum description length: parameter and data are coded at the same precision).
PARAM_PRICE_TAUS = 1.0
# A cross is two strokes that meet, the pen lifted between them: their lines intersect on both
# strokes, each extended by one tolerance at its ends (a stroke drawn to the other's line, or
# stopping a tolerance short of it, touches it: people draw to a tolerance, and the X some
# people draw meets at the top like a caret); and the pen-up move is a move, not a corner: the
# second stroke starts at least `CLOSURE_FRACTION` of the longer stroke from where the first
# ended (an L or a V drawn in one go turns a corner there). Among the figures only the cross has
# two strokes with the pen lifted between them.
CROSS_MIN_ANGLE_DEG = 30.0  # and not nearly parallel
# Closed or open: a figure is closed when it ends nearer its start than this fraction of its
# longest stroke or side. An X of two strokes crossing at their middles at 90° ends 0.7 stroke
# lengths from its start; a triangle whose last side overshoots its first corner, about 0.3.
# A polygon drawn through the corner where it closes is closed too when both its ends lie
# within this fraction of that corner: its first side started before the corner and its last
# runs on past it, so its ends are two such tails apart (a triangle of s4 whose last side
# crosses its first a third of the way down: its ends 27 cm apart, each 16-22 cm from the
# corner, on sides of 60 cm; geometry, the same fraction as the tails `polygon_cost` allows).
# A tail is measured to where its stroke ends, not to where the part is cut: a stroke that
# runs on straight past the cut is drawn (`_tail`). An X crossing at its middles has tails of
# half a stroke, its ends (0.7 of the move between them for a right-angled X): still open,
# wherever the search cuts it (a scripted 0.2 m cross, cut 5 and 3 cm from its crossing, was a
# right-angled triangle closing there). Polygons must be closed, crosses open.
CLOSURE_FRACTION = 0.4
# A polygon's corner turns by about a k-th of a turn (a square's by 90 degrees, a triangle's by
# 120): a corner that turns by less than half of that is a side drawn bent (a triangle whose
# side sags in the middle is no square), so every corner must turn by at least this fraction of
# the regular polygon's turn. Chosen from the geometry alone; a11_s3_t3 (a triangle with a bent
# side, read as a square) is the case it settles.
MIN_CORNER_TURN_FRACTION = 0.5
# A wave is a stroke that goes back and forth along one line at least three times, each sweep
# covering at least a third of the wave's width.
WAVE_MIN_SWEEPS = 3
WAVE_SWEEP_FRACTION = 1.0 / 3.0
# A closed figure turns once. Counted at the points between its ends, a path misses the turn at
# its start and end: a polygon drawn from a corner turns at all its corners but that one (2/3
# of a turn for a triangle), a circle sampled 12 times a turn by 11/12, less if it is closed
# loosely. So a closed figure turns by at least half a turn, and at most one and a half (a human
# overshoots; more is a figure drawn twice round, or a wave). The ellipse's uncovered part
# prices an unfinished circle.
CLOSED_TURNS = (0.5, 1.5)
# A straight stroke drawn in the air is an arc: the hand turns about the shoulder or the elbow.
# A swipe across the body turns the arm by up to about a quarter turn, so a stroke may be an
# arc that turns by at most this much about its centre (paths of a hand; a robot's ink is
# straight).
MAX_STROKE_TURN_RAD = np.pi / 2
# A figure must explain at least two thirds of its own path; otherwise it is `other`.
MIN_EXPLAINED = 2.0 / 3.0
# Unexplained path costs its length: a free-form drawing (`other`) is priced at 1 per metre,
# plus the 4 parameters that say where it starts and ends (as many as the simplest figure).
OTHER_PRICE = 1.0
OTHER_PARAMS = 4
MIN_STEPS = 2  # a figure is at least three points
# Where a closed figure starts and ends is nearly free: people draw a circle or a triangle on
# past its start, and the approach runs into it, so splits a frame or two apart differ in cost
# by less than a parameter's price, and the cheapest one jumps with the noise. The split is
# instead the mean over the candidate splits, each weighted exp(-extra cost / temperature):
# the temperature is the price of the split's own two parameters (first and last point), the
# precision at which it is coded. Measured on the UTD clips' true and perceived hand paths, the
# two readings' drawing parts then agree to a fraction of a frame (DESIGN.md §14; the issue 13
# note gives the figures for 0.5, 1 and 2 parameters). A single stroke is split the same way: a
# swipe lasts three to five frames at 15 fps, the rise runs into it and the fall out of it, and
# its cheapest split jumped by two frames between a true and a perceived hand path that agree
# to 1-2 cm (a1_s1_t3 at half a frame's phase: frames 29-31 and 31-33 of the swipe 29-33).
SPAN_TEMPERATURE_PARAMS = 2.0
SPAN_CUTOFF = 4.0  # candidates dearer than this many temperatures weigh under 2 %: not kept
# The mean is over the cheapest split's neighbourhood: candidates whose ends lie within this
# many points of its ends. Further off they belong to another explanation (a second loop, the
# fall back to rest), and a mean between two explanations is neither (an earlier reader's mean
# over all candidates cut a9_s1_t1's circle of frames 35-44 to 35-52). The neighbourhood is the
# length of the shortest figure people draw, a swipe: its drawing part spans a median of 4
# steps (3 to 8) over the 32 swipes of s1-s4 at 15 fps, 0.27 s (python -m
# robotlib.gesture.evaluate); an end moved further than a whole swipe explains another stretch
# of the path. Measured on the 111 true hand paths of s1-s4 (the same command): 3, 4, 6 points
# and no window at all read the same 105 clips right; the parts of 15, 10 and 15 clips move by
# a frame or two from those at 4 (and with no window a scripted square's by one frame).
SPAN_WINDOW_POINTS = 4
_POLYGON_CANDIDATES = 12  # the cheapest chains per polygon model that are checked exactly
# The parameters of each figure, as `Hypothesis` counts them: a stroke's two end points, an
# ellipse's centre, two semi-axes, rotation and start angle, a cross's two strokes, and the
# axis of a wave (one more per sweep after the first); a polygon has two per corner. An
# ellipse is fitted to at least as many points as it has parameters.
LINE_PARAMS = 4
ELLIPSE_PARAMS = 6
CROSS_PARAMS = 8
WAVE_PARAMS = 4
CROSS_POINTS = 4  # a cross's points: the first stroke's ends and the second's
POLYGON_KINDS = {3: "triangle", 4: "square"}  # the polygon models, by their corners
# Guards against dividing by zero, each far below anything a drawn path holds (its points are
# known to a millimetre at best): a length (m), a squared length (m^2), a weight or a product of
# two lengths, and the sine of the angle between two unit directions below which they are
# parallel.
_TINY_M = 1e-9
_TINY_M2 = 1e-18
_TINY = 1e-12
_PARALLEL_SINE = 1e-9


@dataclass(frozen=True, eq=False)
class Hypothesis:
    """One explanation of points first..last of a path as a figure.

    Its ``cost_m`` adds up:

    - path the figure does not explain costs its length (robust residuals, `pieces`);
    - figure the path does not cover costs its length (a circle drawn three quarters round, a
      triangle whose last side is missing): so closure needs no threshold of its own;
    - each parameter costs one tolerance (`PARAM_PRICE_TAUS`): a line has 4 (two end points),
      an ellipse 6 (centre, axes, rotation, start), a k-gon 2k, a cross 8, a wave 4 + one per
      extra sweep (or two per turning point when each sweep has its own line);
    - what lies outside first..last costs whatever the caller says (`Context.outside`: the
      approach and the retreat as reaches in `segment`; nothing, or forbidden, when a whole
      path is recognised).

    Attributes
    ----------
    kind, direction, corners : as in `records.Figure`.
    first, last : the figure's first and last point (inclusive).
    cost_m : description length of the whole path under this hypothesis, metres.
    figure_cost_m : the figure's own part of it, metres.
    explained : fraction (0..1) of the figure's path that the figure explains.
    geometry : the fitted primitive.
    strokes : point ranges (first, last) of the pen-down strokes inside the figure.
    span : a closed figure's start and end as fractional points (`boundary_span`), or None.
    """

    kind: str
    direction: str | None
    corners: int | None
    first: int
    last: int
    cost_m: float
    figure_cost_m: float
    explained: float
    geometry: Geometry
    strokes: tuple[tuple[int, int], ...]
    span: tuple[float, float] | None = None


@dataclass(frozen=True, eq=False)
class Context:
    """What the models need: the path, its pieces and the price of what lies outside a..b.

    ``outside`` (N, N) is the cost of explaining everything but points a..b (inf where a..b is
    not a candidate); ``turning`` (N,) the cumulative turning of the path (`pieces.turning`),
    ``corner_turning`` (N,) the same with a hook at a corner read the way the path came into it
    (``hooks``), which the polygons count.
    """

    measure: PathMeasure
    tables: PieceTables
    outside: NDArray[np.float64]
    turning: NDArray[np.float64]
    corner_turning: NDArray[np.float64]
    reaches: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    @property
    def arc_length(self) -> NDArray[np.float64]:
        return np.concatenate([[0.0], np.cumsum(self.measure.step)])

    @property
    def price(self) -> float:
        """Price of one model parameter, metres of path."""
        return param_price(self.measure.tau)


def make_context(measure: PathMeasure, tables: PieceTables, outside: NDArray[np.float64],
                 reaches: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
                 ) -> Context:
    return Context(measure, tables, outside, turning(measure.q, measure.tau),
                   turning(measure.q, measure.tau, hooks=True), reaches)


def param_price(tau_m: float) -> float:
    """Price of one model parameter (metres of path) at in-plane tolerance ``tau_m``."""
    return PARAM_PRICE_TAUS * tau_m


# Savitzky-Golay smoothing weights over 5 samples (quadratic/cubic fit), and the standard
# deviation of (sample - smoothed) for white noise of unit standard deviation.
_SG5 = np.array([-3.0, 12.0, 17.0, 12.0, -3.0]) / 35.0
_SG5_NOISE = float(np.sqrt((1 - _SG5[2]) ** 2 + 2 * _SG5[1] ** 2 + 2 * _SG5[0] ** 2))
_CHI_MEDIAN = {2: 1.1774, 3: 1.5382}  # median length of a 2-D, 3-D standard Gaussian vector


def jitter_m(points: NDArray[np.float64]) -> float:
    """Robust estimate of the per-axis jitter (standard deviation, metres) of a sampled path.

    Each point is compared with a local cubic fit through it and its four neighbours (a
    5-point Savitzky-Golay filter, Savitzky and Golay 1964): motion, even a circle sampled 12
    times a turn, fits to a few millimetres, noise does not. The median length of the residual
    (robust to corners) is divided by that of the residual of white noise.
    """
    p = np.asarray(points, dtype=float)
    if len(p) < len(_SG5):
        return 0.0
    smooth = np.zeros_like(p[2:-2])
    for k, w in enumerate(_SG5):
        smooth += w * p[k:len(p) - len(_SG5) + 1 + k]
    r = np.linalg.norm(p[2:-2] - smooth, axis=1)
    chi_median = _CHI_MEDIAN.get(p.shape[1], float(np.sqrt(p.shape[1])))
    return float(np.median(r) / (_SG5_NOISE * chi_median))


def tolerances(size_m: float, jitter: float, floor_m: float = TAU_FLOOR_M
               ) -> tuple[float, float]:
    """(in-plane, out-of-plane) tolerance for a figure of ``size_m`` on a path of ``jitter``,
    never below ``floor_m`` (`TAU_FLOOR_M` for a hand in the air, `INK_TAU_FLOOR_M` for ink)."""
    absolute = max(floor_m, JITTER_SIGMAS * jitter)
    return (max(absolute, TAU_REL * size_m),
            max(TAU_DEPTH_ABS_FACTOR * absolute, TAU_DEPTH_REL * size_m))


def line_direction(vector: NDArray[np.float64]) -> str:
    """The 45° sector of a stroke's direction (u right, v up): ``right``, ``up-left``, ..."""
    angle = float(np.arctan2(vector[1], vector[0]))
    sector = 2 * np.pi / len(LINE_DIRECTIONS)
    return LINE_DIRECTIONS[int(np.round(angle / sector)) % len(LINE_DIRECTIONS)]


def _explained(ctx: Context, first: int, last: int, unexplained: float) -> float:
    length = float(np.sum(ctx.measure.step[first:last]))
    return float(np.clip(1.0 - unexplained / length, 0.0, 1.0)) if length > 0 else 0.0


def _candidates(ctx: Context, min_steps: int) -> NDArray[np.bool_]:
    n = ctx.measure.n
    a, b = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    return np.asarray((b - a >= min_steps) & np.isfinite(ctx.outside))


def _closed(ctx: Context, mask: NDArray[np.bool_], turns_range: tuple[float, float],
            corners: bool = False) -> NDArray[np.bool_]:
    """``mask`` where the path from a to b turns by ``turns_range`` turns (either way); with
    ``corners`` as a polygon's corners count it (`Context.corner_turning`)."""
    n = ctx.measure.n
    a, b = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    t = ctx.corner_turning if corners else ctx.turning
    inner = t[np.maximum(b - 1, 0)] - t[a]
    turns = np.abs(inner) / (2 * np.pi)
    return mask & (b > a + 1) & (turns >= turns_range[0]) & (turns <= turns_range[1])


def retraced_outside(ctx: Context) -> NDArray[np.float64]:
    """(N, N) ``outside`` for a stroke a..b whose approach may end in a wind-up and whose
    retreat may begin with a return: a stretch that moves back along the stroke, within its
    extent, no higher above its line than the tolerance, and below it only as far as it hangs
    straight down from it (on the drawing plane; like the reach
    it belongs to, it swings back on the sphere about the shoulder, out of the plane, as the
    stroke's ends do).

    The arm is raised to draw: before and after the stroke it is held no higher than for the
    stroke itself, and a swipe's return sinks as the arm is let down, so only the distance
    above the line is charged, not the sag below it. A step's motion back along the stroke is
    explained at the reach's price, the rest of it (sinking, moving on) costs its length; the
    point where the retrace turns into the reach is one parameter. A stroke is retraced once, a
    wind-up or a return: retraced on both sides it goes back and forth three times, a wave
    (`WAVE_MIN_SWEEPS`); for the same reason a retrace goes back one way, moving the stroke's
    way by at most a tolerance, and the stroke goes its own way, moving back by at most a
    tolerance (else they hold sweeps of a wave). Where ``ctx.reaches`` is None (a whole
    drawing), ``outside`` itself.
    """
    if ctx.reaches is None:
        return ctx.outside
    approach, retreat = ctx.reaches
    m, t = ctx.measure, ctx.tables
    d = t.end - t.start  # (N, N, 2)
    length = np.linalg.norm(d, axis=-1)
    u = d / np.maximum(length, _TINY_M)[..., None]
    up = np.stack([-u[..., 1], u[..., 0]], axis=-1)
    up = np.where(up[..., 1:2] < 0, -up, up)  # the line's normal towards +v (up)
    rel = m.q[None, None, :, :] - t.start[:, :, None, :]  # (N, N, K, 2)
    above = np.einsum("abkc,abc->abk", rel, up)
    # a point below the line is raised by its sag onto it, which moves it along a slanted line
    # (and, on a steep one, past its ends: a steep stroke's return hangs below it nowhere)
    lift = np.maximum(-above, 0.0) / np.maximum(up[..., 1:2], _TINY)
    raw = np.einsum("abkc,abc->abk", rel, u) + lift * u[..., 1:2]
    ok = (above <= m.tau) & (raw >= -m.tau) & (raw <= length[..., None] + m.tau)
    along = np.clip(raw, 0.0, length[..., None])
    back = np.maximum(along[..., :-1] - along[..., 1:], 0.0)
    explained = np.where(ok[..., :-1] & ok[..., 1:], np.minimum(back, m.step), 0.0)
    step_cost = m.step - (1.0 - REACH_PRICE) * explained  # (N, N, K - 1)
    cum = np.concatenate([np.zeros(step_cost.shape[:2] + (1,)), np.cumsum(step_cost, -1)], -1)
    n = m.n
    k = np.arange(n)
    a_idx, b_idx = np.meshgrid(k, k, indexing="ij")
    at_b = np.take_along_axis(cum, b_idx[..., None], -1)  # (N, N, 1)
    at_a = np.take_along_axis(cum, a_idx[..., None], -1)
    later = k[None, None, :] > b_idx[..., None]
    fwd = np.maximum(along[..., 1:] - along[..., :-1], 0.0)  # motion the stroke's way
    sweep = np.concatenate([np.zeros(fwd.shape[:2] + (1,)), np.cumsum(fwd, -1)], -1)
    later &= sweep - np.take_along_axis(sweep, b_idx[..., None], -1) <= m.tau  # one way back
    ret = np.where(later, cum - at_b + retreat[None, None, :], np.inf).min(-1) + ctx.price
    earlier = ((k[None, None, :] < a_idx[..., None])
               & (np.take_along_axis(sweep, a_idx[..., None], -1) - sweep <= m.tau))
    wind = np.where(earlier, at_a - cum + approach[None, None, :], np.inf).min(-1) + ctx.price
    best = np.minimum(wind + retreat[None, :], approach[:, None] + ret)  # one retrace, not two
    backs = np.concatenate([np.zeros(back.shape[:2] + (1,)), np.cumsum(back, -1)], -1)
    one_way = (np.take_along_axis(backs, b_idx[..., None], -1)
               - np.take_along_axis(backs, a_idx[..., None], -1))[..., 0] <= m.tau
    best = np.where(one_way, best, np.inf)  # a stroke that goes back on itself is no stroke
    return np.where(np.isfinite(ctx.outside), np.minimum(ctx.outside, best), np.inf)


def fit_line(ctx: Context) -> Hypothesis | None:
    """The cheapest single stroke (straight, or bowed no more than an arm's swing), with the
    span of the candidate strokes near it (`boundary_span`); its approach and retreat may
    retrace it (`retraced_outside`)."""
    mask = _candidates(ctx, MIN_STEPS)
    ctx = replace(ctx, outside=retraced_outside(ctx))
    total = np.where(mask, ctx.outside + ctx.tables.cost + LINE_PARAMS * ctx.price, np.inf)
    if not np.any(np.isfinite(total)):
        return None
    best = [int(x) for x in np.unravel_index(np.argmin(total), total.shape)]
    lo = [max(0, x - SPAN_WINDOW_POINTS) for x in best]
    found = [_line(ctx, a, b, float(total[a, b]))
             for a in range(lo[0], best[0] + SPAN_WINDOW_POINTS + 1)
             for b in range(lo[1], best[1] + SPAN_WINDOW_POINTS + 1)
             if a < ctx.measure.n and b < ctx.measure.n and np.isfinite(total[a, b])]
    return boundary_span(ctx, found)


def _line(ctx: Context, a: int, b: int, total: float) -> Hypothesis:
    start, end = ctx.tables.start[a, b], ctx.tables.end[a, b]
    fig = float(ctx.tables.cost[a, b] + LINE_PARAMS * ctx.price)
    return Hypothesis("line", line_direction(end - start), None, a, b, total, fig,
                      _explained(ctx, a, b, float(ctx.tables.cost[a, b])),
                      LineFit(start, end), ((a, b),))


def _tls(points: NDArray[np.float64], weights: NDArray[np.float64]
         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    w = weights + _TINY
    c = (w[:, None] * points).sum(axis=0) / w.sum()
    d = points - c
    _, vecs = np.linalg.eigh((w[:, None] * d).T @ d)
    return c, vecs[:, 1]


def _intersect(p: NDArray[np.float64], d: NDArray[np.float64], r: NDArray[np.float64],
               e: NDArray[np.float64]) -> NDArray[np.float64] | None:
    m = np.stack([d, -e], axis=1)
    if abs(np.linalg.det(m)) < _PARALLEL_SINE:
        return None
    t = np.linalg.solve(m, r - p)
    return np.asarray(p + t[0] * d)


def polygon_cost(ctx: Context, breaks: list[int], merge_ends: bool
                 ) -> tuple[float, NDArray[np.float64]] | None:
    """Exact cost of the closed polygon whose sides are the pieces between ``breaks``.

    Corners are the intersections of consecutive sides' lines (the last side meets the first);
    with ``merge_ends`` the first and last pieces are one side (drawing started mid-side). Each
    point is charged its distance to its own side, and its depth from the plane or (drawn in
    the air, `pieces.sphere_depth`) from the sphere of the arm's swing through the figure,
    whichever explains the figure better. A side may overshoot its corners by one
    tolerance, and at the corner where the drawing closes, the first side may start and the last
    end as far beyond it as the closure allows, `CLOSURE_FRACTION` of the longest side: a hand
    draws through the corner it closes on, and the closure rule already grants that the path may
    end that far from its start). Each side not covered by its points, beyond one tolerance
    at each end (a rounded corner), costs its length. Returns (cost, corners (K, 2) in the
    order drawn) or None for a polygon that is not convex, has a corner that hardly turns
    (`MIN_CORNER_TURN_FRACTION`), or a path that is not closed (`CLOSURE_FRACTION`: its ends
    near each other, or both near the closing corner, drawn through).
    """
    m, q = ctx.measure, ctx.measure.q
    w = np.concatenate([[0.0], m.step2]) + _TINY_M
    groups = [np.arange(breaks[i], breaks[i + 1] + 1) for i in range(len(breaks) - 1)]
    if merge_ends:
        groups = [np.concatenate([groups[-1], groups[0]])] + groups[1:-1]
    k = len(groups)
    lines = [_tls(q[g], w[g]) for g in groups]
    corners = []
    for i in range(k):
        x = _intersect(*lines[i - 1], *lines[i])
        if x is None:
            return None
        corners.append(x)
    v = np.array(corners)
    sides = np.roll(v, -1, axis=0) - v
    gap = float(np.linalg.norm(q[breaks[-1]] - q[breaks[0]]))
    if not merge_ends:  # or drawn through the closing corner: both drawn ends near it
        tails = (_tail(m, breaks[0], -1, v[0], v[1]), _tail(m, breaks[-1], 1, v[0], v[-1]))
        gap = min(gap, max(tails))
    closing = CLOSURE_FRACTION * float(np.max(np.linalg.norm(sides, axis=1)))
    if gap >= closing:
        return None  # an open path is no polygon
    nxt = np.roll(sides, -1, axis=0)
    turn = sides[:, 0] * nxt[:, 1] - sides[:, 1] * nxt[:, 0]
    if not (np.all(turn > 0) or np.all(turn < 0)):
        return None
    lengths = np.linalg.norm(sides, axis=1) * np.linalg.norm(nxt, axis=1)
    cos_turn = np.sum(sides * nxt, axis=1) / np.maximum(lengths, _TINY_M2)
    if np.any(cos_turn > np.cos(MIN_CORNER_TURN_FRACTION * 2 * np.pi / k)):
        return None  # a corner that hardly turns is a bent side: a polygon of fewer corners
    first, last = breaks[0], breaks[-1]
    resid = np.full(last - first + 1, np.inf)
    uncovered, perimeter, travel = 0.0, 0.0, 0.0
    for i, g in enumerate(groups):
        a, b = v[i], v[(i + 1) % k]
        length = float(np.linalg.norm(b - a))
        perimeter += length
        t = ((q[g] - a) @ (b - a)) / max(length**2, _TINY_M2)
        cover = float(np.clip(t.max(), 0, 1) - np.clip(t.min(), 0, 1))
        uncovered += max(length * (1.0 - cover) - 2 * m.tau, 0.0)
        slack = m.tau / max(length, _TINY_M)
        lo, hi = -slack, 1 + slack
        if not merge_ends:  # the closing corner is drawn through (`CLOSURE_FRACTION`)
            if i == 0:
                lo = -max(slack, closing / max(length, _TINY_M))
            if i == k - 1:
                hi = 1 + max(slack, closing / max(length, _TINY_M))
        near = a + np.clip(t, lo, hi)[:, None] * (b - a)
        resid[g - first] = np.minimum(resid[g - first], np.linalg.norm(q[g] - near, axis=1))
        travel += float(np.sum(np.abs(np.diff(t)))) * length
    points = slice(first, last + 1)
    cost, _ = m.path_cost(m.rho(resid, points), first)  # on the plane, or on the sphere
    on_sphere = sphere_depth(m, first, last)
    if on_sphere is not None:
        cost = min(cost, m.path_cost(m.rho(resid, points, on_sphere), first)[0])
    return cost + uncovered + max(travel - perimeter - 2 * m.tau * k, 0.0), v


def _tail(m: PathMeasure, end: int, way: int, corner: NDArray[np.float64],
          other: NDArray[np.float64]) -> float:
    """How far from ``corner`` the side from ``other`` to it is drawn on past it: the end point
    ``end``, and the points before it (``way`` -1) or after it (+1) as long as the side's line
    explains each (`PathMeasure.rho` below 1, in the plane and within a tolerance of the line),
    measured along the line beyond the corner.

    A polygon's part is cut where its cost is least, and the path beyond the cut is the
    reach's to explain; a stroke that runs on straight past the cut is still drawn, and still
    the side's tail (an X's strokes run on to their ends, half a stroke past the crossing).
    """
    u = corner - other
    u = u / max(float(np.linalg.norm(u)), _TINY_M)
    tail = float(np.linalg.norm(m.q[end] - corner))
    k = end + way
    while 0 <= k < m.n:
        rel = m.q[k] - corner
        across = abs(float(rel[0] * u[1] - rel[1] * u[0]))
        if m.rho(np.array([across]), np.array([k]))[0] >= 1.0:
            break
        tail = max(tail, float(rel @ u))
        k += way
    return tail


def fit_polygon(ctx: Context, corners: int) -> Hypothesis | None:
    """The cheapest closed convex polygon with ``corners`` corners (its span: `boundary_span`)."""
    kind = POLYGON_KINDS[corners]
    mask = _closed(ctx, _candidates(ctx, corners), CLOSED_TURNS, corners=True)
    found: list[Hypothesis] = []
    for pieces, merge in ((corners, False), (corners + 1, True)):
        chain, back = chain_costs(ctx.tables.line_cost, pieces)
        approx = np.where(mask, ctx.outside + chain, np.inf)
        order = np.argsort(approx, axis=None)[:_POLYGON_CANDIDATES]
        for flat in order:
            a, b = (int(x) for x in np.unravel_index(flat, approx.shape))
            if not np.isfinite(approx[a, b]):
                break
            breaks = chain_breaks(back, a, b)
            exact = polygon_cost(ctx, breaks, merge)
            if exact is None:
                continue
            cost, v = exact
            fig = cost + 2 * corners * ctx.price
            area = 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1)
                                      - np.roll(v[:, 0], -1) * v[:, 1]))
            edges = tuple((breaks[i], breaks[i + 1]) for i in range(len(breaks) - 1))
            found.append(Hypothesis(kind, "ccw" if area > 0 else "cw", corners, a, b,
                                    float(ctx.outside[a, b] + fig), fig,
                                    _explained(ctx, a, b, cost), PolygonFit(v), edges))
    return boundary_span(ctx, found)


def span_temperature(ctx: Context) -> float:
    """The temperature of `boundary_span`, metres (`SPAN_TEMPERATURE_PARAMS` prices)."""
    return SPAN_TEMPERATURE_PARAMS * ctx.price


def boundary_span(ctx: Context, found: Sequence[Hypothesis]) -> Hypothesis | None:
    """The cheapest of a closed model's candidate splits, with its ``span``: the mean first
    and last point over the candidates, each weighted exp(-(cost - least) / temperature)
    (`SPAN_TEMPERATURE_PARAMS`), over a range symmetric about the cheapest split
    (`SPAN_WINDOW_POINTS`)."""
    if not found:
        return None
    best = min(found, key=lambda h: h.cost_m)
    # as far on either side of the cheapest split as the path reaches on both (and at most
    # `SPAN_WINDOW_POINTS`): a figure that starts at the path's first point is not pulled
    # inward by the splits missing before it
    room = (min(best.first, SPAN_WINDOW_POINTS),
            min(ctx.measure.n - 1 - best.last, SPAN_WINDOW_POINTS))
    near = [h for h in found
            if abs(h.first - best.first) <= room[0] and abs(h.last - best.last) <= room[1]]
    cost = np.array([h.cost_m for h in near])
    w = np.exp(-(cost - best.cost_m) / span_temperature(ctx))
    ends = np.array([[h.first, h.last] for h in near], dtype=float)
    first, last = (w @ ends) / w.sum()
    return replace(best, span=(float(first), float(last)))


def fit_cross(ctx: Context) -> Hypothesis | None:
    """The cheapest pair of strokes that meet (each straight, or bowed no more than an arm's
    swing, like a line), joined by a pen-up move."""
    m, t = ctx.measure, ctx.tables
    n = m.n
    pts = np.concatenate([m.q, m.depth[:, None]], axis=1)
    moves = move_cost(pts, ctx.arc_length, *np.meshgrid(np.arange(n), np.arange(n), indexing="ij"))
    best: tuple[float, int, int, int, int] | None = None
    ii, jj, bb = (g.ravel() for g in np.meshgrid(np.arange(n), np.arange(n), np.arange(n),
                                                  indexing="ij"))
    order = (jj > ii) & (bb > jj)
    ii, jj, bb = ii[order], jj[order], bb[order]
    cos_max = np.cos(np.radians(CROSS_MIN_ANGLE_DEG))
    for a in range(n - CROSS_POINTS + 1):
        if not np.any(np.isfinite(ctx.outside[a])):
            continue
        ok = (ii > a) & np.isfinite(ctx.outside[a][bb])
        if not ok.any():
            continue
        i, j, b = ii[ok], jj[ok], bb[ok]
        p1, d1 = t.start[a, i], t.end[a, i] - t.start[a, i]
        p2, d2 = t.start[j, b], t.end[j, b] - t.start[j, b]
        den = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        r = p2 - p1
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (r[:, 0] * d2[:, 1] - r[:, 1] * d2[:, 0]) / den
            t2 = (r[:, 0] * d1[:, 1] - r[:, 1] * d1[:, 0]) / den
        n1, n2 = np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1)
        cos = np.abs(np.sum(d1 * d2, axis=1)) / np.maximum(n1 * n2, _TINY)
        longer = np.maximum(n1, n2)
        gap = np.linalg.norm(t.end[j, b] - t.start[a, i], axis=1)
        lift = np.linalg.norm(t.start[j, b] - t.end[a, i], axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            s1, s2 = m.tau / n1, m.tau / n2  # one tolerance, as a fraction of each stroke
        good = ((np.abs(den) > _TINY) & (t1 >= -s1) & (t1 <= 1 + s1) & (t2 >= -s2)
                & (t2 <= 1 + s2) & (cos < cos_max) & (gap >= CLOSURE_FRACTION * longer)
                & (lift >= CLOSURE_FRACTION * longer))
        if not good.any():
            continue
        cost = t.cost[a, i] + moves[i, j] + t.cost[j, b] + ctx.outside[a, b]
        cost = np.where(good, cost, np.inf)
        k = int(np.argmin(cost))
        if np.isfinite(cost[k]) and (best is None or cost[k] < best[0]):
            best = (float(cost[k]), a, int(i[k]), int(j[k]), int(b[k]))
    if best is None:
        return None
    _, a, i_, j_, b = best
    fig_resid = float(t.cost[a, i_] + moves[i_, j_] + t.cost[j_, b])
    fig = fig_resid + CROSS_PARAMS * ctx.price
    geometry = CrossFit(np.stack([t.start[a, i_], t.end[a, i_]]),
                        np.stack([t.start[j_, b], t.end[j_, b]]))
    return Hypothesis("cross", None, None, a, b, float(ctx.outside[a, b] + fig), fig,
                      _explained(ctx, a, b, fig_resid), geometry, ((a, i_), (j_, b)))


def sweeps(s: NDArray[np.float64], hysteresis: float) -> list[int]:
    """Turning points (indices, first and last included) of a back-and-forth coordinate ``s``:
    a turn is a reversal by more than ``hysteresis``."""
    turns = [0]
    extreme, heading = 0, 0  # heading: +1 increasing, -1 decreasing, 0 not yet known
    for k in range(1, len(s)):
        if heading >= 0 and s[k] >= s[extreme] or heading <= 0 and s[k] <= s[extreme]:
            extreme = k
            if heading == 0 and abs(s[k] - s[0]) > hysteresis:
                heading = 1 if s[k] > s[0] else -1
        elif abs(s[k] - s[extreme]) > hysteresis:
            if heading != 0:
                turns.append(extreme)
            heading = -1 if s[k] < s[extreme] else 1
            extreme = k
    if turns[-1] != len(s) - 1:
        turns.append(len(s) - 1)
    return turns


def _kasa(points: NDArray[np.float64]) -> tuple[NDArray[np.float64], float] | None:
    """Circle of least algebraic error through points (Kasa 1976): (centre, radius) or None."""
    a = np.stack([2 * points[:, 0], 2 * points[:, 1], np.ones(len(points))], axis=1)
    sol, *_ = np.linalg.lstsq(a, np.sum(points**2, axis=1), rcond=None)
    r2 = float(sol[2] + sol[0] ** 2 + sol[1] ** 2)
    return (sol[:2], float(np.sqrt(r2))) if r2 > 0 else None


def _wave_axis(ctx: Context, a: int, b: int
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Position along the wave's axis (n,), the residuals (n,) and the axis' points at given
    positions (a function's values for the turning points): a straight axis, or an arc when
    the hand swings about the elbow (the arc may cover at most half a turn)."""
    m, t = ctx.measure, ctx.tables
    pts = m.q[a:b + 1]
    s = (pts - t.mid[a, b]) @ t.axis[a, b]
    resid = np.abs((pts - t.mid[a, b]) @ np.array([-t.axis[a, b][1], t.axis[a, b][0]]))
    where = t.mid[a, b] + s[:, None] * t.axis[a, b]
    circle = _kasa(pts)
    if circle is not None:
        c, r = circle
        ang = np.unwrap(np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0]))
        r_arc = np.abs(np.linalg.norm(pts - c, axis=1) - r)
        if np.ptp(ang) <= np.pi and np.sum(r_arc**2) < np.sum(resid**2):
            return r * ang, r_arc, c + r * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    return s, resid, where


def fit_wave(ctx: Context) -> Hypothesis | None:
    """The cheapest stroke that goes back and forth along one line (or one swing's arc)."""
    m = ctx.measure
    mask = _candidates(ctx, WAVE_MIN_SWEEPS)
    best: Hypothesis | None = None
    floor = (WAVE_PARAMS + WAVE_MIN_SWEEPS - 1) * ctx.price
    for a, b in zip(*np.nonzero(mask), strict=True):
        a, b = int(a), int(b)
        if best is not None and ctx.outside[a, b] + floor >= best.cost_m:
            continue
        s, resid, on_axis = _wave_axis(ctx, a, b)
        turns = sweeps(s, WAVE_SWEEP_FRACTION * float(np.ptp(s)))
        count = len(turns) - 1
        if count < WAVE_MIN_SWEEPS:
            continue
        # one axis for all sweeps, or (a hand waving traces flat loops) a line per sweep
        cost, _ = m.path_cost(m.rho(resid, slice(a, b + 1)), a)
        fig = cost + (WAVE_PARAMS + count - 1) * ctx.price
        ends = [a + x for x in turns]
        zigzag = float(sum(ctx.tables.line_cost[ends[k], ends[k + 1]] for k in range(count)))
        points = on_axis[turns]
        if zigzag + 2 * (count + 1) * ctx.price < fig and _parallel_sweeps(ctx, ends):
            cost, fig = zigzag, zigzag + 2 * (count + 1) * ctx.price
            points = np.array([ctx.tables.start[ends[0], ends[1]]]
                              + [ctx.tables.end[ends[k], ends[k + 1]] for k in range(count)])
        total = float(ctx.outside[a, b] + fig)
        if best is None or total < best.cost_m:
            strokes = tuple((ends[k], ends[k + 1]) for k in range(count))
            best = Hypothesis("wave", None, None, a, b, total, fig, _explained(ctx, a, b, cost),
                              WaveFit(points), strokes)
    return best


def _parallel_sweeps(ctx: Context, ends: list[int]) -> bool:
    """Do the sweeps between turning points ``ends`` go back and forth along one direction
    (each within `CROSS_MIN_ANGLE_DEG` of the first, either way)?"""
    d = np.array([ctx.tables.axis[ends[k], ends[k + 1]] for k in range(len(ends) - 1)])
    return bool(np.all(np.abs(d @ d[0]) >= np.cos(np.radians(CROSS_MIN_ANGLE_DEG))))


def ellipse_cost(ctx: Context, first: int, last: int) -> tuple[float, Ellipse, NDArray] | None:
    """(cost, ellipse, parameter angles of the points) of the closed round figure on
    first..last: residuals, the uncovered part of the ellipse beyond two tolerances (the gap a
    human leaves when closing), and path beyond one turn."""
    m = ctx.measure
    pts = m.q[first:last + 1]
    e = fit_ellipse(pts)
    if e is None or e.semi_axes.max() > 2.0 * float(np.ptp(pts, axis=0).max()) + _TINY_M:
        return None
    ang = e.angles(pts)
    rho = m.rho(e.distance(pts), slice(first, last + 1))
    cost, _ = m.path_cost(rho, first)
    perimeter = e.perimeter
    cover = min(float(np.ptp(ang)), 2 * np.pi)
    uncovered = max(perimeter * (1.0 - cover / (2 * np.pi)) - 2 * m.tau, 0.0)
    good = 1.0 - 0.5 * (rho[1:] + rho[:-1])
    travel = float(np.sum(good * np.abs(np.diff(ang)))) * perimeter / (2 * np.pi)
    return cost + uncovered + max(travel - perimeter, 0.0), e, ang


def fit_circle(ctx: Context) -> Hypothesis | None:
    """The cheapest closed round figure (an ellipse, which keeps the demonstrated w:h), with
    its span (`boundary_span`)."""
    mask = _closed(ctx, _candidates(ctx, ELLIPSE_PARAMS - 1), CLOSED_TURNS)
    found: list[Hypothesis] = []
    least = np.inf
    cutoff = SPAN_CUTOFF * span_temperature(ctx)
    for a, b in zip(*np.nonzero(mask), strict=True):
        a, b = int(a), int(b)
        if ctx.outside[a, b] + ELLIPSE_PARAMS * ctx.price >= least + cutoff:
            continue
        got = ellipse_cost(ctx, a, b)
        if got is None:
            continue
        cost, e, ang = got
        fig = cost + ELLIPSE_PARAMS * ctx.price
        total = float(ctx.outside[a, b] + fig)
        if total >= least + cutoff:
            continue
        least = min(least, total)
        turn = float(ang[-1] - ang[0])
        axis0 = e.rotation[:, 0]
        geometry = EllipseFit(e.centre, e.semi_axes, float(np.arctan2(axis0[1], axis0[0])),
                              float(ang[0]), turn)
        found.append(Hypothesis("circle", "ccw" if turn > 0 else "cw", None, a, b, total, fig,
                                _explained(ctx, a, b, cost), geometry, ((a, b),)))
    return boundary_span(ctx, found)


def fit_other(ctx: Context) -> Hypothesis | None:
    """No figure: the path is drawn as it is, and all of it is unexplained."""
    mask = _candidates(ctx, MIN_STEPS)
    length = ctx.arc_length[None, :] - ctx.arc_length[:, None]
    total = np.where(mask, ctx.outside + OTHER_PRICE * length + OTHER_PARAMS * ctx.price,
                     np.inf)
    if not np.any(np.isfinite(total)):
        return None
    a, b = (int(x) for x in np.unravel_index(np.argmin(total), total.shape))
    return Hypothesis("other", None, None, a, b, float(total[a, b]), float(total[a, b]
                      - ctx.outside[a, b]), 0.0, FreeFit(ctx.measure.q[a:b + 1]), ((a, b),))


# each model's fitter, in the order the models are tried
FITTERS: dict[str, Callable[[Context], Hypothesis | None]] = {
    "line": fit_line,
    "circle": fit_circle,
    **{kind: partial(fit_polygon, corners=k) for k, kind in POLYGON_KINDS.items()},
    "cross": fit_cross,
    "wave": fit_wave,
    "other": fit_other,
}


def all_hypotheses(ctx: Context, kinds: Sequence[str] | None = None) -> list[Hypothesis]:
    """The best hypothesis of every model (or of ``kinds``, and ``other``), cheapest first."""
    chosen = list(FITTERS) if kinds is None else [k for k in FITTERS if k in kinds or k == "other"]
    found = [FITTERS[k](ctx) for k in chosen]
    return sorted((h for h in found if h is not None), key=lambda h: h.cost_m)

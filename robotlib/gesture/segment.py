"""Find the drawing part of a gesture: the part of the hand path that a figure explains.

A demonstration starts and ends with the arm hanging. `find_drawing` explains the path as an
**approach** (a reach from rest to the figure's first point), the **figure** (points
first..last, one of the models of `models`, or `other`) and a **retreat** (a reach back to
rest), and keeps the split and model of least description length (`models`, `reach`);
`search_drawing` also gives the search's own figure. `prepare_path`, `where_drawn`,
`stroke_frames`, `drawing_depth` and `swing_radius` are the measures it uses.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.arc_length import cumulative_arc_length
from robotlib.common.errors import BadInput
from robotlib.gesture import models
from robotlib.gesture.models import Hypothesis
from robotlib.gesture.pieces import PathMeasure, piece_tables
from robotlib.gesture.plane import DrawingPlane, fit_plane, frontal_plane
from robotlib.gesture.reach import reach_cost, sphere_arc_length
from robotlib.gesture.records import DrawingPart

# Fewer valid frames than this hold no gesture: the path's jitter is measured over windows of
# five frames (`models.jitter_m`).
MIN_FRAMES = 5
# Longer paths are searched at a reduced rate, then refined at the full rate: a search budget
# (the cross's search grows as the cube of the points). The UTD clips hold 24 to 42 frames at
# 15 fps (python -m robotlib.gesture.evaluate), so they are searched at the full rate; the
# scripted figures from rest (up to 150 frames) at a half or a third of it.
MAX_SEARCH_POINTS = 60
# tolerance <- size of the part found, until the part stops changing: the first pass sizes the
# tolerance on the whole path, the second on the part found, the third confirms it
SEARCH_PASSES = 3
# A pause is a stretch that moves at less than this fraction of the drawing's speed;
# pauses at the ends of the drawing part are not part of it. Neither is, at its ends, motion
# faster than this many times the drawing's speed: the end of the rise decelerating into
# the figure, or the start of the fall (people draw at a roughly even pace: by the two-thirds
# power law the speed changes by about two between a figure's straight and curved parts).
PAUSE_SPEED_FRACTION = 0.25
REACH_SPEED_FACTOR = 3.0
# The figures that span a plane of their own. The first pass searches the frontal plane at the
# drawing's depth; a person draws on a plane turned with the torso or bent towards the body
# where the arm crosses it (subject s4's triangles: their left corner 10-17 cm nearer the body
# than their right side), so the later passes search the plane fitted to the part found
# (`fit_plane`, with its frontal prior), as the tolerance follows its size. A stroke or a wave
# leaves the tilt about its own line undefined (`plane.LINE_SPREAD_RATIO`): its search stays
# frontal.
PLANE_KINDS = ("circle", "triangle", "square", "cross")
# The other kinds are searched in the frontal plane at the depth of the part found, a plane
# that follows the part as the tolerance follows its size: the first pass's depth is the
# path-length-weighted median over the front half of the hand's range, which a long reach
# behind the board pulls back (a scripted figure's rise swings up behind it; subject s4's
# swipes, a1_s4_t3 and t4, were read at a depth their swipe was not at). On a board the first
# pass also tries the depth where the hand dwells (the median over the frames, not the
# length) and keeps the one whose figure explains the path more cheaply: a hand draws on a
# board more slowly than it reaches it (a scripted figure at 0.10 m/s, its rise at up to
# 1 m/s). In the air people swipe as fast as they reach, and the dwelling depth read a swipe
# of a1_s1_t3 as `other`: it is not tried there.
# The size that sets the search's tolerance (`models.tolerances`) is that of the box of the
# points' 5th to 95th percentiles on each axis: a tracking glitch, or the last frames of a
# reach, do not count as the figure's size. A convention, not tuned on the clips: the tolerance
# is a tenth of the size (`models.TAU_REL`), so a box 10% too large moves it by 1%.
EXTENT_PERCENTILES = (5.0, 95.0)
_TINY_WEIGHT = 1e-12  # keeps a weighted median defined where every weight is zero



def prepare_path(path_m: ArrayLike, what: str = "hand path"
                 ) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """A hand path (N, 3) with missing (NaN) frames: the finite span, gaps interpolated.

    Returns the path (M, 3) from the first to the last finite frame, interior missing frames
    filled by linear interpolation, and the original frame index (M,) of each row.

    Raises
    ------
    BadInput
        Not (N, 3); fewer than `MIN_FRAMES` finite frames; a path of zero length.
    """
    p = np.asarray(path_m, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise BadInput(f"{what}: expected (N, 3) points, got shape {p.shape}")
    ok = np.all(np.isfinite(p), axis=1)
    if ok.sum() < MIN_FRAMES:
        raise BadInput(f"{what}: {int(ok.sum())} finite frames, at least {MIN_FRAMES} needed")
    good = np.flatnonzero(ok)
    frames = np.arange(good[0], good[-1] + 1)
    filled = np.stack([np.interp(frames, good, p[good, c]) for c in range(p.shape[1])], axis=1)
    if np.sum(np.linalg.norm(np.diff(filled, axis=0), axis=1)) < models.TAU_FLOOR_M:
        raise BadInput(f"{what}: the hand does not move (path length below "
                       f"{models.TAU_FLOOR_M * 100:.0f} cm)")
    return filled, frames


def where_drawn(points_m: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(N,) the points in the front half of the hand's forward range: where it draws. The
    hand at rest, hanging or held out to the side (the registration pose), is in the back
    half."""
    x = points_m[:, 0]
    return np.asarray(x >= 0.5 * x.max())


def drawing_depth(points_m: NDArray[np.float64], weights: NDArray[np.float64]) -> float:
    """How far ahead of the shoulder the drawing is: the path-length-weighted median forward
    distance of the frames where the hand draws (`where_drawn`), metres."""
    x = points_m[:, 0]
    front = where_drawn(points_m)
    xs, ws = x[front], weights[front] + _TINY_WEIGHT
    order = np.argsort(xs)
    c = np.cumsum(ws[order])
    return float(xs[order][np.searchsorted(c, 0.5 * c[-1])])


def swing_radius(points_m: NDArray[np.float64]) -> float:
    """The radius of the hand's swing about the shoulder: the median distance of the hand from
    the shoulder where it draws (`where_drawn`), metres."""
    return float(np.median(np.linalg.norm(points_m[where_drawn(points_m)], axis=1)))


def _extent(q: NDArray[np.float64]) -> float:
    """Robust size of a set of points: the diagonal of their `EXTENT_PERCENTILES` box, metres."""
    lo, hi = EXTENT_PERCENTILES
    return float(np.linalg.norm(np.percentile(q, hi, axis=0) - np.percentile(q, lo, axis=0)))


def _search(points: NDArray[np.float64], arc: NDArray[np.float64], plane: DrawingPlane,
            size_m: float, jitter: float, index: NDArray[np.intp],
            allowed: NDArray[np.bool_] | None = None, kinds: tuple[str, ...] | None = None,
            swing_m: float | None = None) -> Hypothesis | None:
    """The best hypothesis over the points ``index`` of the path (indices in ``index``);
    ``swing_m`` the hand's swing radius where it drew in the air (`pieces.PathMeasure`)."""
    n_all = len(points)
    q = plane.project(points[index])
    tau, tau_d = models.tolerances(size_m, jitter)
    drawn = where_drawn(points)
    m = PathMeasure(q, plane.depth(points[index]), np.diff(arc[index]), tau, tau_d, swing_m,
                    drawn[index])
    tables = piece_tables(m, models.MAX_STROKE_TURN_RAD, models.param_price(tau))
    sphere = sphere_arc_length(points)
    approach = reach_cost(points, arc, np.zeros_like(index), index, sphere_length_m=sphere)
    retreat = reach_cost(points, arc, index, np.full_like(index, n_all - 1),
                         sphere_length_m=sphere)
    if drawn[0]:  # the path starts in the drawing: it has no approach
        approach = np.where(index > 0, np.inf, approach)
    if drawn[-1]:  # it ends in the drawing: no retreat
        retreat = np.where(index < n_all - 1, np.inf, retreat)
    outside = approach[:, None] + retreat[None, :]
    if allowed is not None:
        outside = np.where(allowed, outside, np.inf)
    ctx = models.make_context(m, tables, outside, (approach, retreat))
    if kinds is None:
        found = models.all_hypotheses(ctx)
        return found[0] if found else None
    hyps = [h for h in (models.FITTERS[k](ctx) for k in kinds) if h is not None]
    return min(hyps, key=lambda h: h.cost_m) if hyps else None


def stroke_frames(strokes: tuple[tuple[int, int], ...], first: int, last: int
                  ) -> NDArray[np.intp]:
    """The frames of a figure's strokes (each (first, last)), in order: a cross's two, every
    other figure's one; without strokes, ``first`` to ``last``."""
    return np.concatenate([np.arange(s, e + 1) for s, e in strokes]) if strokes else \
        np.arange(first, last + 1)


def _to_frames(h: Hypothesis, index: NDArray[np.intp]) -> Hypothesis:
    strokes = tuple((int(index[s]), int(index[e])) for s, e in h.strokes)
    span = None if h.span is None else (
        float(np.interp(h.span[0], np.arange(len(index)), index)),
        float(np.interp(h.span[1], np.arange(len(index)), index)))
    return Hypothesis(h.kind, h.direction, h.corners, int(index[h.first]), int(index[h.last]),
                      h.cost_m, h.figure_cost_m, h.explained, h.geometry, strokes, span)


def _best(points: NDArray[np.float64], arc: NDArray[np.float64], plane: DrawingPlane,
          size_m: float, jitter: float, swing_m: float | None = None) -> Hypothesis:
    n = len(points)
    step = max(1, int(np.ceil(n / MAX_SEARCH_POINTS)))
    coarse = np.unique(np.concatenate([np.arange(0, n, step), [n - 1]]))
    h = _search(points, arc, plane, size_m, jitter, coarse, swing_m=swing_m)
    if h is None:
        raise BadInput("hand path: no figure or free-form part could be fitted")
    h = _to_frames(h, coarse)
    if step == 1:
        return h
    reach = 2 * step  # the coarse optimum is within a step of the fine one, either side
    lo, hi = max(0, h.first - reach), min(n - 1, h.last + reach)
    window = np.arange(lo, hi + 1)
    near_first = np.abs(window - h.first) <= reach
    near_last = np.abs(window - h.last) <= reach
    allowed = near_first[:, None] & near_last[None, :]
    fine = _search(points, arc, plane, size_m, jitter, window, allowed, (h.kind,), swing_m)
    return _to_frames(fine, window) if fine is not None else h


def _trim(step: NDArray[np.float64], drop: NDArray[np.bool_]) -> tuple[int, int]:
    """(a, b): the steps a..b-1 left when steps with ``drop`` are removed from both ends; at
    least `models.MIN_STEPS` are kept (a figure is at least three points)."""
    a, b = 0, len(step)
    keep = min(models.MIN_STEPS, len(step))
    while b - a > keep and drop[a]:
        a += 1
    while b - a > keep and drop[b - 1]:
        b -= 1
    return a, b


def drawing_speed(step: NDArray[np.float64]) -> float:
    """The speed (metres per frame) at which most of a path is drawn: the median step length
    weighted by length, so that a long pause does not pass for the drawing's pace."""
    order = np.sort(step)
    c = np.cumsum(order)
    return float(order[np.searchsorted(c, 0.5 * c[-1])]) if c[-1] > 0 else 0.0


def _trim_pauses(points: NDArray[np.float64], first: int, last: int) -> tuple[int, int]:
    """Drop pauses from both ends of first..last, then the tail of a reach: steps slower than
    `PAUSE_SPEED_FRACTION`, then faster than `REACH_SPEED_FACTOR` times the drawing's speed."""
    step = np.linalg.norm(np.diff(points[first:last + 1], axis=0), axis=1)
    if step.size == 0:
        return first, last
    a, b = _trim(step, step < PAUSE_SPEED_FRACTION * drawing_speed(step))
    a2, b2 = _trim(step[a:b], step[a:b] > REACH_SPEED_FACTOR * drawing_speed(step[a:b]))
    return first + a + a2, first + a + b2


def find_drawing(path_m: ArrayLike, in_air: bool = False) -> DrawingPart:
    """Find the drawing part of a demonstration's hand path.

    Every split (first, last) and every model is tried, and the split and model of least
    description length win. In the UTD-MHAD clips the rise and the return are long strokes that
    overlap the figure (a circle's rise runs through its middle; a swipe is the top of a loop
    whose sides are the rise and the return, DESIGN.md §14). They are told apart by what
    explains them, not by height or forwardness:

    - a reach is cheap only where the hand swings along a great circle about the shoulder, so
      it cannot take a figure's corner or loop;
    - the figure lies in the drawing plane, and the path is measured there: in-plane residuals
      and distance from the plane (the hanging arm is far behind the plane);
    - a closed figure must close, so the loop rise-swipe-return is no triangle: its corner at
      rest lies far behind the plane;
    - a stroke's approach may end in a wind-up and its retreat begin with a return along it,
      lower than the stroke or level with it, never above (`models.retraced_outside`): of a
      swipe and a return as long as it, the one held higher is the swipe.

    A reach is a move between rest and the drawing, so a path that begins where the hand draws
    (in the front half of its forward range, `where_drawn`) has no approach, and one that ends
    there no retreat: the figure runs to that end. A scripted figure without its rise from rest
    is such a path (its hand is read from the figure's first frame, after the registration and
    the turn to it): every straight stroke is a great circle about the shoulder, and as a reach
    its first and last sides would be nearly free (a triangle was read as its base, a cross as
    its pen-up move). The hand at rest, hanging or held out to the side as at registration, is
    in the back half.

    The search is measured in the demonstrator's frontal plane at the drawing's depth (the
    robot's view from behind); `fit_plane` then fits the actual drawing plane to the part found.
    The tolerance follows the figure's size, so the search is repeated with the tolerance of
    the part it found (`SEARCH_PASSES`), and for a figure that spans a plane (`PLANE_KINDS`) in
    the plane fitted to that part, until the part stops changing. Long paths are searched at a
    reduced rate (`MAX_SEARCH_POINTS`) and the two boundaries are then refined at the full rate.

    Parameters
    ----------
    path_m : (N, 3) the hand (wrist) relative to the shoulder, body frame (x forward, y left,
        z up), metres; NaN rows are missing frames.
    in_air : the hand drew in the air (a recording), not on a board (a scripted demonstrator):
        a straight stroke may then bow back out of the plane as the arm swings about the
        shoulder (`robotlib.gesture.pieces`). On a board a stroke is flat.

    Returns
    -------
    DrawingPart
        First and last frame of the drawing part, its strokes, and the search's explanation.

    Raises
    ------
    BadInput
        Too few finite frames, a hand that does not move, a path that is not (N, 3).
    """
    return search_drawing(path_m, in_air)[0]


def search_drawing(path_m: ArrayLike, in_air: bool = False) -> tuple[DrawingPart, Hypothesis]:
    """`find_drawing`, and the search's own figure: the hypothesis that won, fitted on the
    frontal plane (``part.plane``) to its own span, in frames of the valid rows (subtract
    ``prepare_path``'s first frame to index ``part.plane.project`` of those rows)."""
    points, frames = prepare_path(path_m)
    arc = cumulative_arc_length(points)
    step = np.diff(arc)
    weights = 0.5 * (np.concatenate([step, [0.0]]) + np.concatenate([[0.0], step]))
    depth = drawing_depth(points, weights)
    plane = frontal_plane([depth, 0.0, 0.0])
    moving = weights > PAUSE_SPEED_FRACTION * drawing_speed(step)
    size = _extent(plane.project(points[moving]))
    jitter = models.jitter_m(points)
    seen: set[tuple[int, int]] = set()
    swing = swing_radius(points) if in_air else None
    h = _best(points, arc, plane, size, jitter, swing)
    if not in_air:  # a board: also where the hand dwells, and the depth that explains more
        dwell = frontal_plane([drawing_depth(points, np.ones(len(points))), 0.0, 0.0])
        h_dwell = _best(points, arc, dwell, size, jitter, swing)
        if h_dwell.cost_m < h.cost_m:
            h, plane = h_dwell, dwell
    for _ in range(SEARCH_PASSES - 1):
        seen.add((h.first, h.last))
        if h.kind in PLANE_KINDS:  # the figure spans its own plane: search in it
            drawn = stroke_frames(h.strokes, h.first, h.last)  # a cross's pen-up move is
            # not drawn: it may leave the plane
            plane = fit_plane(points[drawn], weights[drawn])
        else:  # a stroke or a wave: the frontal plane at the depth of the part found
            found = slice(h.first, h.last + 1)
            plane = frontal_plane([drawing_depth(points[found], weights[found]), 0.0, 0.0])
        size = _extent(plane.project(points[h.first:h.last + 1]))
        h2 = _best(points, arc, plane, size, jitter, swing)
        if (h2.first, h2.last) in seen:
            h = h2
            break
        h = h2
    span = h.span
    if span is None:
        first, last = _trim_pauses(points, h.first, h.last)
    elif h.kind == "line":  # a stroke's span may reach into a pause or a reach collinear
        # with it (a scripted vertical line's rise and fall): those ends are trimmed as ever
        first, last = _trim_pauses(points, int(np.floor(span[0])), int(np.ceil(span[1])))
        span = (float(np.clip(span[0], first, last)), float(np.clip(span[1], first, last)))
    else:  # a closed figure: its frames enclose its span, which weighed the pauses already
        first, last = int(np.floor(span[0])), int(np.ceil(span[1]))
    strokes = [(max(s, first), min(e, last)) for s, e in h.strokes if e > first and s < last]
    if span is not None and strokes:  # the figure's strokes run to its ends
        strokes[0] = (first, strokes[0][1])
        strokes[-1] = (strokes[-1][0], last)
    off = int(frames[0])
    part = DrawingPart(first + off, last + off, tuple((s + off, e + off) for s, e in strokes),
                       h.kind, plane, float(h.cost_m), float(arc[first]),
                       float(arc[-1] - arc[last]),
                       None if span is None else (span[0] + off, span[1] + off))
    return part, h

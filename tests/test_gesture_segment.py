"""Finding the drawing part: scripted demonstrations from rest and without (true frames known),
real UTD-MHAD clips, missing frames, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.gesture import models
from robotlib.gesture.pieces import PathMeasure, piece_tables
from robotlib.gesture.plane import frontal_plane
from robotlib.gesture.read import hand_path, pen_down_strokes, read_gesture
from robotlib.gesture.segment import find_drawing, swing_radius
from robotlib.motion import FigureSpec, load_motion, make_figure, with_registration
from robotlib.motion.figures import FIGURES, figure_frames, figure_truth

ROOT = Path(__file__).resolve().parents[1]
# ../shared/data beside the checkout (a worktree sits one level deeper)
UTD = next((d / "mocap" / "utd_mhad" for d in (ROOT.parent / "shared" / "data",
                                               ROOT.parent.parent / "shared" / "data")
            if d.is_dir()), None)
needs_utd = pytest.mark.skipif(UTD is None, reason="UTD-MHAD clips not found in ../shared/data")
BOUNDARY_FRAMES = 3  # the drawing part's ends within this many frames of the truth


def _demo(kind, **kw):
    m = make_figure(FigureSpec(kind, from_rest=True, **kw))
    return m, hand_path(m.upper, m.lower, (0.30, 0.27))


FAST_KINDS = ("vline", "line-up", "circle-cw", "triangle", "square", "cross", "wave")


@pytest.mark.parametrize("kind", [k if k in FAST_KINDS else pytest.param(k, marks=pytest.mark.slow)
                                  for k in FIGURES])
def test_scripted_figures_from_rest_are_found_and_recognised(kind):
    m, path = _demo(kind)
    first, last = figure_frames(m)
    r = read_gesture(path)
    assert abs(r.part.first - first) <= BOUNDARY_FRAMES
    assert abs(r.part.last - last) <= BOUNDARY_FRAMES
    f = r.figure
    assert (f.kind, f.direction, f.corners) == figure_truth(FigureSpec(kind))
    assert f.segment == (r.part.first, r.part.last)
    assert r.plane.tilt_deg < 5 and r.path_uv_m.shape == (r.part.last - r.part.first + 1, 2)
    assert r.part.approach_m > 0.3 and r.part.retreat_m > 0.3  # the rise and the fall


def test_a_fast_figure_at_the_cameras_rate_and_twice_it():
    # at 30 fps the ends within 0.13 s (4 frames), and the start of the fall, square off the
    # board, is read as a short fourth side (frames 104-107 of 51-103): a known weakness
    for fps, frames, sides in ((15.0, BOUNDARY_FRAMES, (3,)), (30.0, 4, (3, 4))):
        m = make_figure(FigureSpec("triangle", from_rest=True, speed_m_s=0.3), fps)
        first, last = figure_frames(m)
        part = find_drawing(hand_path(m.upper, m.lower, (0.30, 0.27)))
        assert abs(part.first - first) <= frames and abs(part.last - last) <= frames
        assert part.kind == "triangle" and len(part.strokes) in sides


def test_a_figure_without_rest_is_the_whole_path():
    m = make_figure(FigureSpec("circle-cw"))
    part = find_drawing(hand_path(m.upper, m.lower, (0.30, 0.27)))
    assert (part.first, part.last) == (0, m.n_frames - 1) and part.kind == "circle"


@pytest.mark.parametrize("kind", [k if k in FAST_KINDS else pytest.param(k, marks=pytest.mark.slow)
                                  for k in FIGURES])
def test_scripted_figures_without_rest_are_read_whole(kind):
    """The hand starts and ends on the board: no approach, no retreat. Straight strokes are
    great circles about the shoulder, nearly free as reaches: without that rule a triangle's
    first and last sides were its approach and retreat (read as its base, a line right) and a
    cross's strokes were (read as its pen-up move, a line up)."""
    m = make_figure(FigureSpec(kind))
    r = read_gesture(hand_path(m.upper, m.lower, (0.30, 0.27)))
    assert (r.figure.kind, r.figure.direction, r.figure.corners) == figure_truth(FigureSpec(kind))
    assert r.part.first <= BOUNDARY_FRAMES and r.part.last >= m.n_frames - 1 - BOUNDARY_FRAMES
    assert r.part.approach_m < 0.01 and r.part.retreat_m < 0.01


@pytest.mark.parametrize("kind", ["triangle", "cross", "hline"])
def test_the_turn_from_the_registration_pose_is_an_approach(kind):
    """Read with the turn from the stretched arm before it, the figure starts where the turn
    ends: a reach from a pose off the drawing is an approach like the rise from rest, and the
    path still ends in the drawing, with no retreat."""
    m = with_registration(make_figure(FigureSpec(kind)))
    first, last = figure_frames(m)
    path = hand_path(m.upper, m.lower, (0.30, 0.27))
    path[:m.registration_frames] = np.nan  # the registration itself is not read
    r = read_gesture(path)
    assert (r.figure.kind, r.figure.direction, r.figure.corners) == figure_truth(FigureSpec(kind))
    assert abs(r.part.first - first) <= BOUNDARY_FRAMES and r.part.last == last
    assert r.part.approach_m > 0.3 and r.part.retreat_m == 0.0


def test_missing_frames_are_bridged_and_frames_keep_their_numbers():
    m, path = _demo("square")
    first, last = figure_frames(m)
    holed = path.copy()
    holed[[40, 41, 60, 90]] = np.nan  # inside the drawing
    holed[:3] = np.nan  # the recording starts late
    part = find_drawing(holed)
    assert abs(part.first - first) <= BOUNDARY_FRAMES and abs(part.last - last) <= 3
    assert part.kind == "square"


@pytest.mark.parametrize("bad, message", [
    (np.zeros((4, 3)), "at least 5"),
    (np.full((30, 3), np.nan), "0 finite frames"),
    (np.tile([0.0, 0.0, -0.57], (30, 1)), "does not move"),
    (np.zeros((30, 2)), r"\(N, 3\)"),
])
def test_bad_paths_are_one_line_errors(bad, message):
    with pytest.raises(BadInput, match=message) as err:
        find_drawing(bad)
    assert "\n" not in str(err.value)


# One clip per action, with what it must read as.
CLIPS = [("a1_s2_t1", "line", "left"), ("a2_s2_t2", "line", "right"), ("a3_s2_t1", "wave", None),
         ("a8_s2_t1", "cross", None), ("a9_s1_t1", "circle", "cw"),
         ("a10_s1_t1", "circle", "ccw"), ("a11_s2_t1", "triangle", None)]


@needs_utd
@pytest.mark.parametrize("clip, kind, direction", CLIPS)
def test_real_demonstrations(clip, kind, direction):
    m = load_motion(UTD / f"{clip}.trc", fps=15.0)
    r = read_gesture(hand_path(m.upper, m.lower, (0.30, 0.27)))
    assert r.figure.kind == kind
    if direction is not None:
        assert r.figure.direction == direction
    # the rise and the return are not part of the drawing
    assert 3 <= r.part.first and r.part.last <= m.n_frames - 4
    assert r.part.approach_m > 0.4 and r.part.retreat_m > 0.4


def test_trimming_keeps_a_figure_of_three_points():
    from robotlib.gesture.segment import _trim, drawing_speed

    a, b = _trim(np.array([0.001, 0.2, 0.001, 0.001]), np.ones(4, dtype=bool))
    assert b - a == 2  # every step "droppable", still two steps (three frames) are kept
    assert drawing_speed(np.array([0.01] * 8 + [0.2, 0.2])) == 0.2  # pace of most of the path


def _candidate(first, last, cost):
    from robotlib.gesture.models import Hypothesis
    from robotlib.gesture.records import FreeFit

    return Hypothesis("circle", "cw", None, first, last, cost, cost, 1.0,
                      FreeFit(np.zeros((3, 2))), ((first, last),))


def _context(n, tau=0.05):
    from robotlib.gesture.models import Context
    from robotlib.gesture.pieces import PathMeasure

    measure = PathMeasure(np.zeros((n, 2)), np.zeros(n), np.full(n - 1, 0.01), tau, 2 * tau)
    return Context(measure, None, np.zeros((n, n)), np.zeros(n), np.zeros(n))  # type: ignore[arg-type]


def test_a_closed_figures_span_is_the_mean_over_splits_of_like_cost():
    from robotlib.gesture.models import boundary_span, span_temperature

    ctx = _context(40)
    t = span_temperature(ctx)
    tied = boundary_span(ctx, [_candidate(10, 30, 1.0), _candidate(11, 30, 1.0)])
    assert tied is not None and tied.span == pytest.approx((10.5, 30.0))
    assert (tied.first, tied.last) == (10, 30)  # the cheapest split itself is kept
    dearer = boundary_span(ctx, [_candidate(10, 30, 1.0), _candidate(12, 33, 1.0 + t)])
    w = np.exp(-1.0)
    assert dearer is not None and dearer.span == pytest.approx(
        ((10 + 12 * w) / (1 + w), (30 + 33 * w) / (1 + w)))
    # at the path's ends no split lies beyond: the span is not pulled inward
    at_ends = boundary_span(ctx, [_candidate(0, 39, 1.0), _candidate(2, 37, 1.0)])
    assert at_ends is not None and at_ends.span == (0.0, 39.0)
    # a split as cheap but further off is another explanation (a second loop): not averaged
    far = boundary_span(ctx, [_candidate(10, 30, 1.0), _candidate(10, 35, 1.0)])
    assert far is not None and far.span == (10.0, 30.0)
    assert boundary_span(ctx, []) is None


def test_a_circles_span_moves_little_with_the_noise():
    """Where a circle from rest starts and ends is nearly free (the rise runs into it, the fall
    out of it); under five draws of 4 mm noise its span stays within two frames (the cheapest
    split's ends spread over three; the hand comes onto the board square to it, so its last
    centimetres lie within the depth tolerance: within five frames, measured 4.4), and the
    drawing part's path starts and ends where the span does."""
    m, path = _demo("circle-cw")
    rng = np.random.default_rng(4)
    spans = []
    for _ in range(5):
        noisy = path + rng.normal(0.0, 0.004, path.shape)
        r = read_gesture(noisy)
        assert r.part.span is not None and r.figure.kind == "circle"
        assert r.part.first <= r.part.span[0] < r.part.first + 1
        assert r.part.last - 1 < r.part.span[1] <= r.part.last
        for row, at in ((0, r.part.span[0]), (-1, r.part.span[1])):
            end = [np.interp(at, np.arange(len(path)), noisy[:, c]) for c in range(3)]
            np.testing.assert_allclose(r.plane.project(np.array([end]))[0], r.path_uv_m[row],
                                       atol=1e-9)
        (stroke,) = pen_down_strokes(r)  # the pen is down from the span's start to its end
        np.testing.assert_array_equal(stroke, r.path_uv_m)
        spans.append(r.part.span)
    s = np.array(spans)
    assert np.ptp(s, axis=0).max() <= 5.0
    first, last = figure_frames(m)
    assert np.abs(s - [first, last]).max() <= BOUNDARY_FRAMES + 1


@needs_utd
@pytest.mark.parametrize("clip", ["a9_s1_t4", "a10_s1_t2", "a11_s2_t1"])
def test_a_closed_figure_is_drawn_from_its_spans_start_to_its_end(clip):
    """The span may start before the cheapest split does (on a9_s1_t4 it did, and the
    stroke began after the span): the pen-down stroke runs over the whole drawing part."""
    m = load_motion(UTD / f"{clip}.trc", fps=15.0)
    r = read_gesture(hand_path(m.upper, m.lower, (0.30, 0.27)))
    assert r.part.span is not None
    assert r.part.strokes[0][0] == r.part.first and r.part.strokes[-1][1] == r.part.last
    assert sum(len(s) for s in pen_down_strokes(r)) == len(r.path_uv_m)


def _swipe_about_the_shoulder(radius_m: float, half_angle_deg: float, n: int = 9):
    """A straight-armed swipe: the hand swung about the vertical through the shoulder, at the
    shoulder's height. Seen from the front it is a straight line; its ends come back towards
    the body by the swing's sagitta."""
    az = np.radians(np.linspace(-half_angle_deg, half_angle_deg, n))
    return radius_m * np.stack([np.cos(az), np.sin(az), np.zeros_like(az)], axis=1)


@pytest.mark.parametrize("radius_m", [0.45, 0.55])
def test_a_straight_stroke_may_bow_back_as_the_arm_swings(radius_m):
    swipe = _swipe_about_the_shoulder(radius_m, 60.0)
    plane = frontal_plane([float(np.median(swipe[:, 0])), 0.0, 0.0])
    q, depth = plane.project(swipe), plane.depth(swipe)
    step = np.linalg.norm(np.diff(swipe, axis=0), axis=1)
    size = float(np.ptp(q[:, 0]))
    tau, tau_d = models.tolerances(size, 0.0)
    assert np.ptp(q[:, 1]) < 1e-9 and np.ptp(depth) > tau_d  # straight, and out of the plane
    whole = (0, len(swipe) - 1)
    flat = piece_tables(PathMeasure(q, depth, step, tau, tau_d))
    swung = piece_tables(PathMeasure(q, depth, step, tau, tau_d, swing_radius(swipe)))
    assert swung.cost[whole] < 0.02 * step.sum()  # the swing explains its own swipe
    assert flat.cost[whole] > 0.2 * step.sum()  # in the plane, its ends are unexplained
    # the swing is an alternative, never a charge: no piece costs more with it
    rng = np.random.default_rng(0)
    for _ in range(5):
        pts = swipe + rng.normal(0.0, 0.03, swipe.shape)
        pq, pd = plane.project(pts), plane.depth(pts)
        ps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        with_swing = piece_tables(PathMeasure(pq, pd, ps, tau, tau_d, swing_radius(pts))).cost
        without = piece_tables(PathMeasure(pq, pd, ps, tau, tau_d)).cost
        upper = np.triu(np.ones_like(without, dtype=bool), 1)
        assert np.all(with_swing[upper] <= without[upper] + 1e-12)


def test_swing_radius_is_the_hands_distance_where_it_draws():
    path = np.concatenate([np.tile([[0.0, 0.0, -0.55]], (5, 1)),
                           _swipe_about_the_shoulder(0.5, 45.0)])
    assert swing_radius(path) == pytest.approx(0.5)


@needs_utd
def test_a_swipe_s_ends_that_swing_back_stay_in_the_cross():
    # a8_s1_t1 in the world frame: the second stroke swings back at its ends; judged flat,
    # they went to the retreat and the X was read as `other` (since the search moved to the
    # plane fitted to the cross it finds, the flat reading is a cross too)
    motion = load_motion(UTD / "a8_s1_t1.trc", fps=15.0, frame="world", segments_m=(0.30, 0.27))
    path = hand_path(motion.upper, motion.lower, (0.30, 0.27))
    reading = read_gesture(path, in_air=True)
    assert reading.figure.kind == "cross" and len(reading.part.strokes) == 2


@needs_utd
def test_a_swipe_starts_and_ends_where_its_near_splits_put_it():
    # a1_s1_t3 half a frame late, in the world frame: the swipe runs over frames 29-33 of five
    # points, and its cheapest split alone jumped by two frames between the true hand path and
    # a perceived one 1-2 cm off; its ends are now the weighted mean of the splits near it
    motion = load_motion(UTD / "a1_s1_t3.trc", fps=15.0, phase_s=0.5 / 15.0, frame="world",
                         segments_m=(0.30, 0.27))
    path = hand_path(motion.upper, motion.lower, (0.30, 0.27))
    r = read_gesture(path, in_air=True)
    assert (r.figure.kind, r.figure.direction) == ("line", "left")
    first, last = r.part.span
    assert r.part.first <= first < last <= r.part.last
    assert first != int(first) and last - first > 2  # between frames, and the whole swipe
    at = [np.interp(t, np.arange(len(path)), path[:, c]) for t in (first, last) for c in range(3)]
    ends = r.plane.project(np.reshape(at, (2, 3)))
    np.testing.assert_allclose(r.path_uv_m[[0, -1]], ends, atol=1e-9)


@needs_utd
@pytest.mark.parametrize("clip", ["a11_s4_t2", "a11_s3_t3", "a11_s4_t3", "a11_s4_t1"])
def test_triangles_of_a_turned_plane_and_a_bent_side_are_triangles(clip):
    # a11_s4_t2's left corner lies 10-17 cm nearer the body than its right side (searched in
    # the frontal plane it was a cross); a11_s3_t3's base is bent (it was a square);
    # a11_s4_t3's hand overshoots its bottom-left corner and comes back along the base (the
    # hook's turn was counted clockwise in the tilted plane: the triangle turned by 0.14 turns,
    # too little to be closed, and it was a cross); a11_s4_t1's last side crosses its first a
    # third of the way down, and its bottom-left corner lies 12 cm behind the plane, where the
    # sphere of the arm's swing brings it (judged flat it was a cross, whose strokes were
    # allowed their swing)
    motion = load_motion(UTD / f"{clip}.trc", fps=15.0, frame="world",
                         segments_m=(0.30, 0.27))
    figure = read_gesture(hand_path(motion.upper, motion.lower, (0.30, 0.27)), in_air=True).figure
    assert (figure.kind, figure.corners) == ("triangle", 3)


def _swipe_and_return(first_el_deg, second_el_deg, radius_m=0.55):
    """A right hand's path on the sphere of its swing about the shoulder: raised on its own
    side, swept 65 deg to the left at ``first_el_deg`` of elevation, brought back as far at
    ``second_el_deg``, let fall; 15 fps-like steps of 4-14 cm."""
    def at(az, el):
        az, el = np.radians(az), np.radians(el)
        return radius_m * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az),
                                    np.sin(el)])
    keys = [(-5, -85, 3), (-30, -40, 1), (-5, first_el_deg, 1), (60, first_el_deg, 5),
            (60, second_el_deg, 1), (-5, second_el_deg, 5), (-30, -40, 3), (-5, -85, 3),
            (-5, -85, 2)]
    points = [at(*keys[0][:2])]
    for (az0, el0, _), (az1, el1, n) in zip(keys[:-1], keys[1:], strict=True):
        points += [at(az0 + t * (az1 - az0), el0 + t * (el1 - el0))
                   for t in np.linspace(0, 1, n + 1)[1:]]
    return np.array(points)


@pytest.mark.parametrize("first_el_deg, second_el_deg, direction",
                         [(18, 10, "left"), (10, 18, "right")])
def test_of_a_swipe_and_its_return_the_stroke_held_higher_is_the_figure(
        first_el_deg, second_el_deg, direction):
    # Two opposite strokes as long as each other: geometry alone cannot say which is the
    # figure (both were read as one cross). The arm is raised to draw and no higher before or
    # after: the lower stroke, 7-8 cm under the other, is the return (let down after the
    # swipe) or the wind-up (raised to the swipe's start).
    r = read_gesture(_swipe_and_return(first_el_deg, second_el_deg), in_air=True)
    assert (r.figure.kind, r.figure.direction) == ("line", direction)
    first_stroke = direction == "left"
    assert (r.part.last <= 9) if first_stroke else (r.part.first >= 7)


@needs_utd
@pytest.mark.parametrize("clip", ["a1_s4_t3", "a1_s4_t4"])
def test_swipes_whose_return_is_as_long_as_them(clip):
    # s4 brings the hand back right at nearly the swipe's height, 4-8 cm lower, before letting
    # it fall: a line right and `other` before a stroke could be retraced
    motion = load_motion(UTD / f"{clip}.trc", fps=15.0, frame="world",
                         segments_m=(0.30, 0.27))
    figure = read_gesture(hand_path(motion.upper, motion.lower, (0.30, 0.27)), in_air=True).figure
    assert (figure.kind, figure.direction) == ("line", "left")


@needs_utd
def test_a_crosss_pen_up_move_is_no_stroke_retraced_by_the_strokes():
    # At 7/8 of a frame's phase a8_s1_t2's move up between its strokes read as a line up whose
    # wind-up and return were the strokes, while a retrace could hang anywhere beside a steep
    # line; raised by its sag onto the line, a point beside it lands past its end
    from robotlib.gesture.evaluate import evaluate_clips

    row = evaluate_clips([UTD / "a8_s1_t2.trc"], phase=7 / 8)[0]
    assert row.kind == "cross"

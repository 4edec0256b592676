"""Recognition on the board: clean figures, strokes, directions, clean geometry, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.gesture.clean import clean_strokes, densify, ellipse_points
from robotlib.gesture.layout import LEGIBLE_SIZE_M
from robotlib.gesture.recognise import recognise_path, recognise_strokes
from robotlib.gesture.records import EllipseFit
from robotlib.motion.figures import FIGURES, FigureSpec, figure_path, figure_truth, figure_waypoints


@pytest.mark.parametrize("kind", FIGURES)
@pytest.mark.parametrize("clockwise", [False, True])
def test_every_clean_scripted_figure_is_recognised(kind, clockwise):
    spec = FigureSpec(kind, clockwise=clockwise)
    f = recognise_path(figure_path(spec))
    assert (f.kind, f.direction, f.corners) == figure_truth(spec)
    assert f.explained > 0.9


@pytest.mark.parametrize("size", [0.1, 0.6])
@pytest.mark.parametrize("kind", ["circle-cw", "triangle", "square", "cross", "wave", "line-up"])
def test_recognition_does_not_depend_on_scale_or_place(kind, size):
    spec = FigureSpec(kind, size_m=size, centre_m=(0.7, -1.3))
    f = recognise_path(figure_path(spec))
    assert (f.kind, f.direction, f.corners) == figure_truth(spec)


@pytest.mark.parametrize("angle, name", [(0, "right"), (45, "up-right"), (90, "up"),
                                         (135, "up-left"), (180, "left"), (225, "down-left"),
                                         (270, "down"), (315, "down-right"), (200, "left")])
def test_line_directions_are_the_demonstrators(angle, name):
    a = np.radians(angle)
    path = np.linspace(0, 0.3, 12)[:, None] * [np.cos(a), np.sin(a)]
    f = recognise_path(path)
    assert (f.kind, f.direction) == ("line", name)
    np.testing.assert_allclose(f.strokes[0], path[[0, -1]], atol=1e-9)


def _jitter(path, sd, seed):
    return path + np.random.default_rng(seed).normal(0, sd, path.shape)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("kind", ["circle", "triangle", "square", "line-left", "wave"])
def test_hand_tremor_of_a_few_percent_does_not_change_the_figure(kind, seed):
    spec = FigureSpec(kind, size_m=0.3)
    f = recognise_path(_jitter(figure_path(spec), 0.006, seed))
    assert (f.kind, f.direction, f.corners) == figure_truth(spec)


@pytest.mark.parametrize("seed", range(6))
def test_scribbles_are_other_not_a_false_figure(seed):
    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.normal(0, 0.05, (40, 2)), axis=0)
    assert recognise_path(walk).kind == "other"


def test_a_zigzag_is_neither_a_wave_nor_a_polygon():
    zig = np.array([[0, 0], [0.1, 0.3], [0.2, 0], [0.3, 0.3], [0.4, 0], [0.5, 0.3]])
    f = recognise_path(densify((zig,), 0.02)[0])
    assert f.kind == "other"


def test_robot_ink_in_strokes():
    first, second = figure_waypoints(FigureSpec("cross", size_m=0.2))
    ink = densify((first, second), 0.01)
    f = recognise_strokes(ink)
    assert f.kind == "cross" and len(f.strokes) == 2
    np.testing.assert_allclose(f.strokes[0], first, atol=0.01)
    np.testing.assert_allclose(f.strokes[1], second, atol=0.01)
    (square,) = figure_waypoints(FigureSpec("square", size_m=0.2))
    sides = [densify((square[k:k + 2],), 0.01)[0] for k in range(4)]  # pen lifted at corners
    g = recognise_strokes(sides)
    assert (g.kind, g.corners, g.direction) == ("square", 4, "ccw")
    assert recognise_strokes([[[0, 0], [0.05, 0.0], [0.1, 0.0]]]).direction == "right"


@pytest.mark.parametrize("offset_m", [0.0, 0.02])
def test_two_strokes_that_only_touch_are_a_cross(offset_m):
    # an X drawn like a caret: the second stroke starts on (or just across) the first's start
    apex = np.array([0.0, 0.3])
    first = np.array([apex, [-0.15, -0.1]])
    second = np.array([apex - [offset_m, 0.0], [0.15, -0.1]])
    f = recognise_strokes(densify((first, second), 0.01))
    assert f.kind == "cross" and len(f.strokes) == 2
    # the clean X: each stroke keeps its direction and length, and they cross at their middles
    for clean, drawn in zip(f.strokes, (first, second), strict=True):
        d_clean, d_drawn = clean[-1] - clean[0], drawn[1] - drawn[0]
        assert np.dot(d_clean, d_drawn) / np.linalg.norm(d_clean) / np.linalg.norm(d_drawn) \
            > np.cos(np.radians(3))
        assert abs(np.linalg.norm(d_clean) - np.linalg.norm(d_drawn)) < 0.02
    middles = [(s[0] + s[-1]) / 2 for s in f.strokes]
    np.testing.assert_allclose(middles[0], middles[1], atol=1e-9)
    # a T: the second stroke drawn down from the middle of the first
    t = recognise_strokes(densify((np.array([[-0.15, 0.2], [0.15, 0.2]]),
                                   np.array([[0.0, 0.2], [0.0, -0.15]])), 0.01))
    assert t.kind == "cross"


def test_strokes_that_do_not_meet_or_join_in_a_corner_are_no_cross():
    first = np.array([[0.0, 0.3], [-0.15, -0.1]])
    apart = np.array([[0.25, 0.3], [0.4, -0.1]])  # at an angle, but far from the first
    assert recognise_strokes(densify((first, apart), 0.01)).kind != "cross"
    for corner in ([[-0.15, 0.3], [0.0, -0.1], [0.15, 0.3]],  # a V drawn in one go
                   [[0.0, 0.3], [0.0, -0.1], [0.25, -0.1]]):  # an L
        assert recognise_path(densify((np.array(corner),), 0.01)[0]).kind != "cross"


def test_the_clean_circle_starts_where_the_demonstrator_started_and_keeps_w_to_h():
    t = np.radians(200) - np.linspace(0, 2 * np.pi, 40)  # clockwise from lower left
    path = np.c_[0.2 * np.cos(t), 0.1 * np.sin(t)]
    f = recognise_path(path)
    assert (f.kind, f.direction) == ("circle", "cw")
    stroke = f.strokes[0]
    np.testing.assert_allclose(stroke[0], path[0], atol=0.01)
    np.testing.assert_allclose(stroke[0], stroke[-1], atol=1e-9)  # once round, closed
    assert f.size_m[0] / f.size_m[1] == pytest.approx(2.0, rel=0.02)
    signed = 0.5 * np.sum(stroke[:-1, 0] * stroke[1:, 1] - stroke[1:, 0] * stroke[:-1, 1])
    assert signed < 0  # drawn clockwise, like the demonstration


def test_clean_polygon_keeps_the_corners_in_the_order_drawn():
    spec = FigureSpec("triangle", size_m=0.3, clockwise=True)
    f = recognise_path(figure_path(spec))
    (truth,) = figure_waypoints(spec)
    np.testing.assert_allclose(f.strokes[0], truth, atol=2e-3)
    assert f.segment == (0, len(figure_path(spec)) - 1)
    assert f.as_dict()["corners"] == 3


def test_ellipse_points_go_the_way_of_the_turn():
    e = EllipseFit(np.zeros(2), np.array([2.0, 1.0]), 0.0, 0.0, -1.0)
    p = ellipse_points(e, 5)
    np.testing.assert_allclose(p[:2], [[2, 0], [0, -1]], atol=1e-12)
    assert clean_strokes(e)[0].shape == (73, 2)


def test_missing_points_are_skipped():
    path = figure_path(FigureSpec("circle"))
    path[[5, 6, 40]] = np.nan
    f = recognise_path(path, first_frame=100)
    assert f.kind == "circle" and f.segment == (100, 100 + len(path) - 1)


@pytest.mark.parametrize("bad, message", [
    (np.zeros((2, 2)), "at least 3"),
    (np.full((10, 2), np.nan), "at least 3"),
    (np.zeros((10, 2)), "smaller than"),
    (np.zeros((10, 3)), r"\(N, 2\)"),
])
def test_bad_drawings_are_one_line_errors(bad, message):
    with pytest.raises(BadInput, match=message) as err:
        recognise_path(bad)
    assert "\n" not in str(err.value)


def test_bad_strokes_and_kinds():
    with pytest.raises(BadInput, match="no strokes"):
        recognise_strokes([])
    with pytest.raises(BadInput, match=r"stroke 1 must be \(K, 2\)"):
        recognise_strokes([[[0, 0], [1, 1]], [1, 2, 3]])
    with pytest.raises(BadInput, match="unknown kinds"):
        recognise_path(figure_path(FigureSpec("circle")), kinds=("spiral",))


def _polygon_context(points, tau=0.02, depth=None, swing_radius_m=None, drawn=None):
    from robotlib.gesture import models
    from robotlib.gesture.pieces import PathMeasure, piece_tables

    q = np.asarray(points, dtype=float)
    d = np.zeros(len(q)) if depth is None else np.asarray(depth, dtype=float)
    step = np.linalg.norm(np.diff(np.column_stack([q, d]), axis=0), axis=1)
    m = PathMeasure(q, d, step, tau, 2 * tau, swing_radius_m, drawn)
    return models.make_context(m, piece_tables(m), np.zeros((len(q), len(q))))


def _sides(*corners, per_side=8):
    """A path along the corners in order, ``per_side`` steps a side (no repeated points)."""
    c = np.asarray(corners, dtype=float)
    return np.concatenate([np.linspace(c[i], c[i + 1], per_side, endpoint=False)
                           for i in range(len(c) - 1)] + [c[-1:]])


def test_a_corner_that_hardly_turns_is_a_bent_side_not_a_corner():
    from robotlib.gesture.models import MIN_CORNER_TURN_FRACTION, polygon_cost

    a, b, c = (0.0, 0.5), (-0.43, -0.25), (0.43, -0.25)
    bend = (0.0, -0.25 - 0.08)  # the base sags by 8 cm at its middle: a turn of about 20 deg
    turn = 2 * np.degrees(np.arctan2(0.08, 0.43))
    assert turn < MIN_CORNER_TURN_FRACTION * 90.0  # under half a square's corner
    path = _sides(a, b, bend, c, a)
    ctx = _polygon_context(path)
    assert polygon_cost(ctx, [0, 8, 16, 24, 32], False) is None  # four sides: no square
    assert polygon_cost(ctx, [0, 8, 24, 32], False) is not None  # three: a triangle
    # a real square's corners turn by 90 degrees and stand
    square = _sides((0, 0), (0.4, 0), (0.4, 0.4), (0, 0.4), (0, 0))
    assert polygon_cost(_polygon_context(square), [0, 8, 16, 24, 32], False) is not None


def test_a_polygon_drawn_in_the_air_may_lie_on_the_sphere_of_the_arms_swing():
    # drawn with the arm outstretched, the hand moves on a sphere about the shoulder: the
    # corners further from the sphere's nearest point come back towards the body
    # (`pieces.sphere_depth`); a11_s4_t1's bottom-left corner lies 12 cm behind the plane
    from robotlib.gesture.models import polygon_cost

    radius, per_side, tau = 0.55, 8, 0.02
    a, b, c = (0.0, 0.5), (-0.43, -0.25), (0.43, -0.25)
    path = _sides(a, b, c, a, per_side=per_side)
    foot = np.array([0.15, 0.1])  # the shoulder's foot on the plane, off the centre
    depth = 0.05 - np.sum((path - foot) ** 2, axis=1) / (2 * radius)
    assert depth.min() < -4 * tau  # a corner lies two depth tolerances behind the plane
    breaks = [0, per_side, 2 * per_side, 3 * per_side]
    flat = polygon_cost(_polygon_context(path, tau, depth), breaks, False)
    swung = polygon_cost(_polygon_context(path, tau, depth, radius), breaks, False)
    assert flat is not None and swung is not None
    perimeter = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    assert swung[0] < 1e-6 * perimeter  # the sphere explains its own corners
    assert flat[0] > 0.1 * perimeter  # judged flat, they are unexplained
    # the sphere holds where the hand draws, in front: not for a hand at rest or held out
    front = np.ones(len(path), dtype=bool)
    front[2 * per_side:] = False  # the last side and corner, as if the arm hung there
    partly = polygon_cost(_polygon_context(path, tau, depth, radius, front), breaks, False)
    assert partly is not None and swung[0] < partly[0] < flat[0]
    at_rest = np.zeros(len(path), dtype=bool)
    rest = polygon_cost(_polygon_context(path, tau, depth, radius, at_rest), breaks, False)
    assert rest is not None and rest[0] == pytest.approx(flat[0], rel=1e-12)
    # the sphere is an alternative, never a charge: the figure lies on the plane or on the
    # sphere, whichever explains it better, and no polygon costs more with it
    rng = np.random.default_rng(0)
    for _ in range(5):
        pts = path + rng.normal(0.0, 0.01, path.shape)
        d = depth + rng.normal(0.0, 0.03, depth.shape)
        flat = polygon_cost(_polygon_context(pts, tau, d), breaks, False)
        swung = polygon_cost(_polygon_context(pts, tau, d, radius), breaks, False)
        assert flat is not None and swung is not None
        assert swung[0] <= flat[0] + 1e-12


def test_the_closing_corner_may_be_drawn_through_as_far_as_the_closure_allows():
    from robotlib.gesture.models import CLOSURE_FRACTION, polygon_cost

    a, b, c = np.array([0.0, 0.5]), np.array([-0.43, -0.25]), np.array([0.43, -0.25])
    longest = float(np.linalg.norm(c - b))
    # the first side starts, and the last ends, 0.1 of the longest side beyond the corner a
    over = 0.1 * longest
    start = a + over * (a - b) / np.linalg.norm(a - b)
    end = a + over * (a - c) / np.linalg.norm(a - c)
    assert np.linalg.norm(end - start) < CLOSURE_FRACTION * longest  # closed, by the rule
    exact = polygon_cost(_polygon_context(_sides(a, b, c, a)), [0, 8, 16, 24], False)
    drawn = polygon_cost(_polygon_context(_sides(start, b, c, end)), [0, 8, 16, 24], False)
    assert exact is not None and drawn is not None
    # the tails are no residual: only their travel beyond the perimeter's own slack (one
    # tolerance at each end of each side, 6 x 0.02 m) is charged
    assert exact[0] == pytest.approx(0.0, abs=1e-9)
    assert drawn[0] == pytest.approx(2 * over - 6 * 0.02, abs=1e-6)
    np.testing.assert_allclose(drawn[1], exact[1], atol=1e-6)  # the same corners
    # drawn through further than the closure allows, the path is open: no polygon
    far = 0.5 * longest
    start = a + far * (a - b) / np.linalg.norm(a - b)
    end = a + far * (a - c) / np.linalg.norm(a - c)
    assert polygon_cost(_polygon_context(_sides(start, b, c, end)), [0, 8, 16, 24],
                        False) is None


PEN_WOBBLE_M = 0.001  # the Nao's ink lies a median 0.9 mm from its planned path


@pytest.mark.parametrize("name", ["circle-cw", "circle-ccw", "square", "triangle", "cross",
                                  "line-left", "wave"])
def test_small_robot_ink_is_read_at_the_pens_precision(name):
    """A robot's ink at the smallest size the layout draws its kind (`LEGIBLE_SIZE_M`), with the
    pen's wobble about its path, is read as the figure."""
    for clockwise in (False, True):
        spec = FigureSpec(name, clockwise=clockwise)
        strokes = figure_waypoints(spec)
        scale = LEGIBLE_SIZE_M[figure_truth(spec)[0]] / np.ptp(np.concatenate(strokes),
                                                                axis=0).max()
        for seed in range(2):
            rng = np.random.default_rng(seed)
            knots = densify(tuple(scale * s for s in strokes), 0.005)
            ink = densify(tuple(k + rng.normal(0.0, PEN_WOBBLE_M, k.shape) for k in knots),
                          0.001)
            f = recognise_strokes(ink)
            assert (f.kind, f.direction, f.corners) == figure_truth(spec), seed


@pytest.mark.parametrize("tail_fraction, kind", [(0.3, "triangle"), (0.36, "triangle"),
                                                 (0.45, "cross"), (0.55, "cross")])
def test_a_triangle_drawn_through_a_right_angled_closing_corner(tail_fraction, kind):
    # Its first side starts, and its last ends, the same way beyond the corner a: at a right
    # angle the two tails end further apart than either from a (sqrt(2) times). Closed while
    # each tail is within the closure's fraction of the longest side of the corner, though the
    # ends are further apart than that; beyond it, a cross whose strokes cross near their
    # ends.
    from robotlib.gesture.models import CLOSURE_FRACTION, polygon_cost

    a, b, c = np.array([0.0, 0.1]), np.array([-0.4, -0.3]), np.array([0.4, -0.3])
    longest = float(np.linalg.norm(c - b))
    tail = tail_fraction * longest
    start = a + tail * (a - b) / np.linalg.norm(a - b)
    end = a + tail * (a - c) / np.linalg.norm(a - c)
    assert np.linalg.norm(end - start) >= CLOSURE_FRACTION * longest  # the ends alone: open
    path = _sides(start, b, c, end)
    cost = polygon_cost(_polygon_context(path), [0, 8, 16, 24], False)
    assert (cost is not None) == (tail_fraction < CLOSURE_FRACTION)
    assert recognise_path(path).kind == kind


def test_a_closing_corner_is_drawn_through_as_far_as_its_strokes_run_on():
    # A cross drawn in one go (its pen-up move slid over the board) is a Z: its two strokes
    # cross at their middles, and the first half of the first, the move and the second half of
    # the second make a right-angled triangle closing on the crossing. Cut 2 steps of 8 before
    # and after the crossing, the part's ends each lie within the closure's fraction of it, but
    # the strokes run on straight to their ends, half a stroke past it: open. Drawn from the
    # cut, the same triangle is closed by its tails.
    from robotlib.gesture.models import CLOSURE_FRACTION, polygon_cost

    tl, br, tr, bl = (np.array(c) for c in ([-0.07, 0.07], [0.07, -0.07], [0.07, 0.07],
                                            [-0.07, -0.07]))
    z = _sides(tl, br, tr, bl)  # the crossing at points 4 and 20
    closing = CLOSURE_FRACTION * float(np.linalg.norm(tr - br))
    cut = [2, 8, 16, 22]
    assert np.linalg.norm(z[cut[-1]] - z[cut[0]]) >= closing  # the ends alone: open
    assert max(np.linalg.norm(z[cut[0]]), np.linalg.norm(z[cut[-1]])) < closing
    assert np.linalg.norm(tl) >= closing  # the strokes' ends: open
    assert polygon_cost(_polygon_context(z), cut, False) is None
    drawn = z[cut[0]:cut[-1] + 1]
    assert polygon_cost(_polygon_context(drawn), [c - cut[0] for c in cut], False) is not None


def test_a_hook_at_a_corner_turns_the_way_the_path_came_into_it():
    # The hand overshoots the triangle's corner b by 6 cm, curling up, and comes back along the
    # base: a reversal within the tolerance (5 cm) of the line it came back on, whose sign the
    # tolerance cannot tell. Read against the heading into the corner, as a polygon's corners
    # are, the triangle turns counter-clockwise at its two corners between its ends (2/3 of a
    # turn); read by its own sign, clockwise (-1/3).
    from robotlib.gesture.pieces import turning

    a, b, c = np.array([0.0, 0.5]), np.array([-0.43, -0.25]), np.array([0.43, -0.25])
    hook = b + np.array([-0.06, 0.012])
    path = _sides(a, b, hook, c, a, per_side=6)
    assert np.degrees(turning(path, 0.05, hooks=True)[-2]) == pytest.approx(240.0, abs=1.0)
    assert np.degrees(turning(path, 0.05)[-2]) == pytest.approx(-120.0, abs=1.0)
    plain = _sides(a, b, c, a, per_side=6)
    for hooks in (False, True):
        assert np.degrees(turning(plain, 0.05, hooks)[-2]) == pytest.approx(240.0, abs=1.0)


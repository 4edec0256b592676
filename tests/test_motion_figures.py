"""Scripted figures: the wrist is on the board, the arm is visible from behind, bad specs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotlib.common.errors import BadInput
from robotlib.motion import FIGURES, ArmGeometry, Board, FigureSpec, make_figure, two_segment_ik
from robotlib.motion.figures import (
    FIGURE_TRUTH,
    HANGING,
    PEN_UP_M,
    REST_HOLD_S,
    REST_MOVE_S,
    figure_frames,
    figure_path,
    figure_truth,
    figure_waypoints,
)
from vision.stick_figure import angle_between_deg


def _wrist_error_m(m, board, geo):
    """Largest wrist-to-board-target distance over the frames on the board (a cross's pen-up
    move and the from-rest rise and fall are off it: NaN)."""
    _, wrist = m.joint_points(geo.upper_arm_m, geo.forearm_m)
    on = np.all(np.isfinite(m.wrist_board_m), axis=1)
    return np.max(np.abs(wrist[on] - board.to_body(m.wrist_board_m[on])))


@pytest.mark.parametrize("kind", FIGURES)
@pytest.mark.parametrize(
    "board, geo",
    [
        (Board(), ArmGeometry()),
        (Board(distance_m=0.35, origin_y_m=-0.2, origin_z_m=-0.1), ArmGeometry(0.32, 0.25, 60.0)),
        (Board(distance_m=0.1, origin_y_m=-0.4, origin_z_m=0.1), ArmGeometry(swivel_deg=-20.0)),
    ],
)
def test_wrist_is_on_the_board(kind, board, geo):
    m = make_figure(FigureSpec(kind, size_m=0.15, centre_m=(0.02, -0.03)), 15.0, board, geo)
    assert _wrist_error_m(m, board, geo) < 1e-9
    for d in (m.upper, m.lower):
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.diff(m.times_s), 1 / 15.0)


def test_figure_shapes_on_the_board():
    h = figure_path(FigureSpec("hline", size_m=0.2, centre_m=(0.05, 0.01)))
    np.testing.assert_allclose(h[:, 1], 0.01)
    np.testing.assert_allclose([h[0, 0], h[-1, 0]], [-0.05, 0.15])  # left to right
    v = figure_path(FigureSpec("vline", size_m=0.2))
    np.testing.assert_allclose(v[:, 0], 0.0)
    np.testing.assert_allclose([v[0, 1], v[-1, 1]], [0.1, -0.1])  # top to bottom
    c = figure_path(FigureSpec("circle", size_m=0.2, centre_m=(0.0, 0.05)))
    np.testing.assert_allclose(np.hypot(c[:, 0], c[:, 1] - 0.05), 0.1, atol=1e-12)
    np.testing.assert_allclose(c[0], c[-1], atol=1e-12)  # closed
    area = 0.5 * np.sum(c[:-1, 0] * c[1:, 1] - c[1:, 0] * c[:-1, 1])
    assert area == pytest.approx(np.pi * 0.01, rel=0.01)  # counter-clockwise by default
    cw = figure_path(FigureSpec("circle", size_m=0.2, clockwise=True))
    assert 0.5 * np.sum(cw[:-1, 0] * cw[1:, 1] - cw[1:, 0] * cw[:-1, 1]) < 0


def test_speed_and_duration_set_the_frame_count():
    # 0.2 m at 0.1 m/s: 2 s, 31 frames at 15 fps; a circle of 0.2 m: pi * 0.2 m
    assert len(figure_path(FigureSpec("hline", size_m=0.2, speed_m_s=0.1))) == 31
    assert len(figure_path(FigureSpec("hline", duration_s=1.0), fps=30.0)) == 31
    assert len(figure_path(FigureSpec("circle", size_m=0.2, speed_m_s=0.2))) == 48
    path = figure_path(FigureSpec("hline", size_m=0.3, speed_m_s=0.15))
    np.testing.assert_allclose(np.linalg.norm(np.diff(path, axis=0), axis=1) * 15.0, 0.15, 0.02)


def test_tremor_is_seeded_in_plane_and_of_the_given_size():
    board, geo = Board(), ArmGeometry()
    spec = FigureSpec("circle", tremor_m=0.004, seed=5)
    a, b = make_figure(spec), make_figure(spec)
    np.testing.assert_array_equal(a.upper, b.upper)
    other = make_figure(FigureSpec("circle", tremor_m=0.004, seed=6))
    assert not np.allclose(other.wrist_board_m, a.wrist_board_m)
    clean = figure_path(FigureSpec("circle"))
    jitter = a.wrist_board_m - clean
    assert 0.003 < np.std(jitter) < 0.005
    assert _wrist_error_m(a, board, geo) < 1e-9  # the pen stays on the board
    rng_spec = FigureSpec("hline", tremor_m=0.002, seed=np.random.default_rng(3))
    assert np.std(make_figure(rng_spec).wrist_board_m[:, 1]) > 0.001


@pytest.mark.parametrize("kind", FIGURES)
def test_default_figures_keep_the_arm_visible_from_behind(kind):
    """Seen from behind (the y-z plane), no segment is foreshortened below half its length,
    elbow and wrist stay right of the shoulder, and the segments never fold onto each other."""
    geo = ArmGeometry()
    m = make_figure(FigureSpec(kind))
    elbow, wrist = m.joint_points(geo.upper_arm_m, geo.forearm_m)
    assert np.min(np.linalg.norm(m.upper[:, 1:], axis=1)) > 0.5
    assert np.min(np.linalg.norm(m.lower[:, 1:], axis=1)) > 0.5
    assert np.max(elbow[:, 1]) < -0.05 and np.max(wrist[:, 1]) < -0.05
    fold = angle_between_deg(
        np.c_[np.zeros(m.n_frames), m.upper[:, 1:]], np.c_[np.zeros(m.n_frames), m.lower[:, 1:]]
    )
    assert 10.0 < fold.min() and fold.max() < 155.0
    assert np.all(m.upper[:, 0] >= 0) and np.all(m.lower[:, 0] >= 0)  # q >= 0 (thesis)


def test_swivel_zero_puts_the_elbow_lowest_and_positive_swivel_moves_it_out():
    wrist = np.array([[0.25, -0.2, -0.05]])
    heights = {}
    for sw in range(-180, 180, 5):
        upper, lower = two_segment_ik(wrist, ArmGeometry(swivel_deg=sw))
        elbow = 0.30 * upper[0]
        np.testing.assert_allclose(elbow + 0.27 * lower[0], wrist[0], atol=1e-12)
        heights[sw] = elbow
    assert min(heights, key=lambda s: heights[s][2]) == 0
    assert heights[30][1] < heights[0][1] < heights[-30][1]  # + is to the right (-y)


def test_elbow_is_straight_at_full_reach():
    upper, lower = two_segment_ik([[0.57, 0.0, 0.0]])
    # sin(alpha) = sqrt(1 - cos^2) amplifies rounding to ~1e-8 at full stretch
    np.testing.assert_allclose(upper, [[1.0, 0.0, 0.0]], atol=1e-7)
    np.testing.assert_allclose(lower, [[1.0, 0.0, 0.0]], atol=1e-7)


def test_unreachable_figure_is_bad_input():
    with pytest.raises(BadInput, match=r"outside the arm's reach \[0.030, 0.570\]"):
        make_figure(FigureSpec("hline", size_m=0.8))
    with pytest.raises(BadInput, match="outside the arm's reach"):
        make_figure(FigureSpec("circle"), board=Board(distance_m=0.7))
    with pytest.raises(BadInput, match="outside the arm's reach"):
        two_segment_ik([[0.01, 0.0, 0.0]])


@pytest.mark.parametrize(
    "spec, message",
    [
        (FigureSpec("spiral"), "unknown figure 'spiral'; figures are hline, vline, circle, "
                               "line-left"),
        (FigureSpec("hline", size_m=-0.1), "size must be a positive"),
        (FigureSpec("hline", size_m=float("nan")), "size must be a positive"),
        (FigureSpec("hline", speed_m_s=0.0), "speed must be a positive"),
        (FigureSpec("hline", speed_m_s=0.1, duration_s=2.0), "not both"),
        (FigureSpec("hline", tremor_m=-1.0), "tremor"),
        (FigureSpec("hline", centre_m=(float("inf"), 0.0)), "centre must be finite"),
    ],
)
def test_bad_figure_specs(spec, message):
    with pytest.raises(BadInput, match=message):
        make_figure(spec)


def test_bad_ik_inputs():
    with pytest.raises(BadInput, match="finite"):
        two_segment_ik([[np.nan, 0.0, 0.0]])
    with pytest.raises(BadInput, match=r"\(N, 3\)"):
        two_segment_ik([[0.3, 0.0]])
    with pytest.raises(BadInput, match="upper-arm length"):
        two_segment_ik([[0.3, 0.0, 0.0]], ArmGeometry(upper_arm_m=0.0))
    with pytest.raises(BadInput, match="frame rate"):
        make_figure(FigureSpec("hline"), fps=0.0)


@settings(max_examples=60, deadline=None)
@given(
    direction=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1),
    reach=st.floats(0.05, 0.569),
    swivel=st.floats(-180, 180),
)
def test_ik_reaches_any_reachable_target(direction, reach, swivel):
    target = reach * np.asarray(direction) / np.linalg.norm(direction)
    upper, lower = two_segment_ik(target[None], ArmGeometry(swivel_deg=swivel))
    np.testing.assert_allclose(0.30 * upper[0] + 0.27 * lower[0], target, atol=1e-9)
    np.testing.assert_allclose([np.linalg.norm(upper), np.linalg.norm(lower)], 1.0, atol=1e-12)


def test_plot_writes_a_png(tmp_path):
    from robotlib.motion.motion_plots import plot_arm_motion

    out = plot_arm_motion(make_figure(FigureSpec("vline")), tmp_path / "sub" / "vline.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


def test_parse_figure_spec():
    from robotlib.motion import parse_figure_spec

    s = parse_figure_spec("vline:size=0.12, duration=3, tremor=0.001, seed=9, v=-0.02")
    assert (s.kind, s.size_m, s.duration_s, s.tremor_m, s.seed) == ("vline", 0.12, 3.0, 0.001, 9)
    assert s.centre_m == (0.0, -0.02) and s.speed_m_s is None
    assert parse_figure_spec("circle:clockwise=no,start=0").clockwise is False
    m = make_figure(parse_figure_spec("hline:duration=1"))
    assert m.n_frames == 16
    for bad, message in [
        ("spiral", "unknown figure 'spiral'"),
        ("cross:rest=maybe", "rest must be yes or no"),
        ("hline:size", "not KEY=VALUE"),
        ("hline:colour=red", "not KEY=VALUE"),
        ("hline:size=big", "needs a number"),
        ("circle:clockwise=maybe", "yes or no"),
        ("hline:seed=1.5", "needs a number"),
    ]:
        with pytest.raises(BadInput, match=message):
            parse_figure_spec(bad)


@pytest.mark.parametrize("robot", ["nao", "nao-v5"])
@pytest.mark.parametrize("kind", FIGURES)
def test_the_nao_can_make_every_default_figure(kind, robot):
    """The board defaults leave every joint of both Naos at least 5° inside its limits while
    the pen is on the board, and 2° while a cross's pen is lifted between its strokes (the
    lift bends the elbow further, `PEN_UP_M`)."""
    from robotlib.inverse.closed_form import ClosedFormInverse
    from robotlib.robots import load_robot
    from vision.stick_figure import direction_to_rq, stick_error_deg

    arm = load_robot(robot).arm("right")
    m = make_figure(FigureSpec(kind))
    stick = np.concatenate([direction_to_rq(m.upper), direction_to_rq(m.lower)], axis=1)
    q = ClosedFormInverse(arm).solve(stick).q
    assert stick_error_deg(arm.stick(q), stick).max() < 1e-6
    lim = arm.limits
    margin = np.degrees(np.minimum(q - lim[:, 0], lim[:, 1] - q))
    on = np.all(np.isfinite(m.wrist_board_m), axis=1)
    assert margin[on].min() > 5.0
    assert margin.min() > 2.0


def _signed_area(uv):
    return 0.5 * np.sum(uv[:-1, 0] * uv[1:, 1] - uv[1:, 0] * uv[:-1, 1])


@pytest.mark.parametrize("kind, start, end", [
    ("line-left", (0.1, 0.0), (-0.1, 0.0)), ("line-right", (-0.1, 0.0), (0.1, 0.0)),
    ("line-up", (0.0, -0.1), (0.0, 0.1)), ("line-down", (0.0, 0.1), (0.0, -0.1)),
])
def test_lines_run_in_their_named_direction(kind, start, end):
    p = figure_path(FigureSpec(kind, size_m=0.2))
    np.testing.assert_allclose([p[0], p[-1]], [start, end], atol=1e-12)
    assert FIGURE_TRUTH[kind][:2] == ("line", kind.split("-")[1])


def test_closed_figures_close_and_turn_the_named_way():
    for kind, sign in (("circle-ccw", 1), ("circle-cw", -1)):
        c = figure_path(FigureSpec(kind, size_m=0.2))
        np.testing.assert_allclose(c[0], c[-1], atol=1e-12)
        assert np.sign(_signed_area(c)) == sign
        np.testing.assert_allclose(np.hypot(*c.T), 0.1, atol=1e-12)
    for kind, corners in (("triangle", 3), ("square", 4)):
        for clockwise in (False, True):
            spec = FigureSpec(kind, size_m=0.2, clockwise=clockwise)
            (v,) = figure_waypoints(spec)
            assert len(v) == corners + 1 and np.allclose(v[0], v[-1])
            np.testing.assert_allclose(np.hypot(*v.T), 0.1, atol=1e-12)  # inscribed
            p = figure_path(spec)
            np.testing.assert_allclose([p[0], p[-1]], [v[0], v[0]], atol=1e-12)
            assert np.sign(_signed_area(p)) == (-1 if clockwise else 1)
            assert figure_truth(spec) == (kind, "cw" if clockwise else "ccw", corners)


def test_cross_is_two_crossing_strokes_with_the_pen_up_between():
    spec = FigureSpec("cross", size_m=0.2)
    first, second = figure_waypoints(spec)
    p = figure_path(spec)
    off = ~np.all(np.isfinite(p), axis=1)
    runs = np.flatnonzero(np.diff(off.astype(int)))
    assert off.any() and len(runs) == 2  # on, off, on
    np.testing.assert_allclose([p[0], p[runs[0]]], first, atol=0.01)
    np.testing.assert_allclose([p[runs[1] + 1], p[-1]], second, atol=0.01)
    np.testing.assert_allclose(np.linalg.norm(first[1] - first[0]), 0.2)  # diagonals: size
    assert figure_truth(spec) == ("cross", None, None)


def test_wave_goes_back_and_forth():
    p = figure_path(FigureSpec("wave", size_m=0.2))
    np.testing.assert_allclose(p[:, 1], 0.0)
    assert np.ptp(p[:, 0]) == pytest.approx(0.2)
    turns = np.flatnonzero(np.diff(np.sign(np.diff(p[:, 0]))) != 0)
    assert len(turns) == 3  # four sweeps


@pytest.mark.parametrize("kind", FIGURES)
def test_from_rest_hangs_rises_draws_and_falls_back(kind):
    from robotlib.motion.puppet import puppet_joints
    from robotlib.robots import load_robot

    fps = 15.0
    plain = make_figure(FigureSpec(kind), fps)
    m = make_figure(FigureSpec(kind, from_rest=True), fps)
    hold, move = round(REST_HOLD_S * fps), round(REST_MOVE_S * fps)
    lead = hold + move
    assert m.n_frames == plain.n_frames + 2 * lead
    for d in (m.upper, m.lower):  # hanging at both ends
        np.testing.assert_allclose(d[:hold], np.tile(HANGING, (hold, 1)), atol=1e-12)
        np.testing.assert_allclose(d[-hold:], np.tile(HANGING, (hold, 1)), atol=1e-12)
    np.testing.assert_array_equal(m.upper[lead:lead + plain.n_frames], plain.upper)
    np.testing.assert_array_equal(m.wrist_board_m[lead:lead + plain.n_frames],
                                  plain.wrist_board_m)
    assert figure_frames(m) == (lead, lead + plain.n_frames - 1)
    assert figure_frames(plain) == (0, plain.n_frames - 1)
    assert np.all(np.isnan(m.wrist_board_m[:lead])) and np.all(np.isnan(m.wrist_board_m[-lead:]))
    # the rise and the fall are smooth and a valid puppet pose all along
    arm = load_robot("demonstrator").arm("right")
    q = puppet_joints(arm, m.upper, m.lower)
    lim = arm.limits
    assert np.all(q >= lim[:, 0] - 1e-9) and np.all(q <= lim[:, 1] + 1e-9)
    assert np.max(angle_between_deg(m.upper[1:], m.upper[:-1])) < 15.0


@pytest.mark.parametrize("text", [*FIGURES, "vline*2", "circle*3", "triangle,cross,wave"])
def test_the_hand_never_passes_through_its_board(text):
    """From rest to rest the wrist stays on the board's side of the body: it reaches the board
    only where it draws, and a cross's pen is lifted off it between the strokes."""
    from robotlib.motion.program import make_program, parse_program

    m = make_program(parse_program(text, from_rest=True), 15.0)
    geo, board = ArmGeometry(), Board()
    _, wrist = m.joint_points(geo.upper_arm_m, geo.forearm_m)
    on = np.all(np.isfinite(m.wrist_board_m), axis=1)
    ahead = wrist[:, 0] - board.distance_m  # > 0: through the board
    assert ahead.max() < 1e-9
    assert ahead[~on].max() < -1e-4  # off the board, the hand is off it
    drawn = np.flatnonzero(on)
    lifted = ~on & (np.arange(len(on)) > drawn[0]) & (np.arange(len(on)) < drawn[-1])
    if "," not in text and "*" not in text:  # between two figures the arm falls and rises
        clearance = -ahead[lifted]
        assert lifted.any() == (text == "cross")  # a cross's pen is lifted between strokes
        if lifted.any():
            assert 0.9 * PEN_UP_M < clearance.max() <= PEN_UP_M + 1e-9


def test_figure_frames_of_a_recording_is_bad_input():
    from robotlib.motion.records import ArmMotion

    d = np.tile([0.0, 0.0, -1.0], (3, 1))
    with pytest.raises(BadInput, match="not a scripted figure"):
        figure_frames(ArmMotion(np.arange(3) / 15.0, d, d, "rec", 15.0))

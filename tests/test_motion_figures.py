"""Scripted figures: the wrist is on the board, the arm is visible from behind, bad specs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotlib.motion import FIGURES, ArmGeometry, Board, FigureSpec, make_figure, two_segment_ik
from robotlib.motion.figures import figure_path
from vision.errors import BadInput
from vision.stick_figure import angle_between_deg


def _wrist_error_m(m, board, geo):
    _, wrist = m.joint_points(geo.upper_arm_m, geo.forearm_m)
    return np.max(np.abs(wrist - board.to_body(m.wrist_board_m)))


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
        (FigureSpec("spiral"), "unknown figure 'spiral'; figures are hline, vline, circle"),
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
    from robotlib.motion.plot import plot_arm_motion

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
        ("square", "unknown figure 'square'"),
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
    """The board defaults leave every joint of both Naos at least 5° inside its limits."""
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
    assert margin.min() > 5.0

"""The pen's inverse kinematics, the comfortable region of a board and the pen plan
(robotlib.pipeline.pen_reach, robotlib.pipeline.pen_plan): checked by forward kinematics and by
drawing in the physics world."""

from __future__ import annotations

import numpy as np
import pytest

from robotlib.backends.scene import default_scene
from robotlib.common.errors import BadInput
from robotlib.pipeline.board import pen_contact_points
from robotlib.pipeline.drawing import ink_strokes, shape_error
from robotlib.pipeline.execute import run_targets
from robotlib.pipeline.pen_plan import DESCENT_STEPS, TRACE_STEP_M, lift_height, pen_path, plan_pen
from robotlib.pipeline.pen_reach import (
    LIMIT_MARGIN_DEG,
    REACH_TOLERANCE_M,
    _largest_rectangle,
    comfortable_region,
    pen_ik,
)
from robotlib.robots import load_robot

BOARD = default_scene().robot_board


@pytest.fixture(scope="module")
def arm():  # type: ignore[no-untyped-def]
    return load_robot("nao").arm("right")


@pytest.fixture(scope="module")
def region(arm):  # type: ignore[no-untyped-def]
    return comfortable_region("nao", BOARD, lift_height(arm))


def test_largest_rectangle_of_a_known_grid() -> None:
    ok = np.array([[1, 1, 0, 0],
                   [1, 1, 1, 1],
                   [0, 1, 1, 1],
                   [0, 1, 1, 1]], dtype=bool)
    assert _largest_rectangle(ok) == (1, 1, 3, 3)
    assert _largest_rectangle(np.ones((2, 3), dtype=bool)) == (0, 0, 1, 2)


def test_pen_ik_puts_the_contact_point_on_the_board(arm) -> None:  # type: ignore[no-untyped-def]
    uv = np.array([[-0.04, -0.02], [0.0, 0.0], [0.04, 0.02]])
    sol = pen_ik(arm, BOARD, uv)
    assert sol.reached.all()
    depth_u_v = BOARD.to_board(pen_contact_points(arm, sol.q))
    np.testing.assert_allclose(depth_u_v[:, 0], 0.0, atol=REACH_TOLERANCE_M)
    np.testing.assert_allclose(depth_u_v[:, 1:], uv, atol=REACH_TOLERANCE_M)
    margin = np.radians(LIMIT_MARGIN_DEG) - 1e-9
    assert np.all(sol.q >= arm.limits[:, 0] + margin)
    assert np.all(sol.q <= arm.limits[:, 1] - margin)


def test_pen_ik_lifts_off_the_board(arm) -> None:  # type: ignore[no-untyped-def]
    sol = pen_ik(arm, BOARD, np.zeros((3, 2)), lift_m=[0.0, 0.015, 0.015],
                 along_axis=[False, False, True])
    assert sol.reached.all()
    depth_u_v = BOARD.to_board(pen_contact_points(arm, sol.q))
    np.testing.assert_allclose(depth_u_v[:, 0], [0.0, -0.015, -0.015], atol=REACH_TOLERANCE_M)
    np.testing.assert_allclose(depth_u_v[1, 1:], 0.0, atol=REACH_TOLERANCE_M)  # over the point
    _, axis = arm.pen(sol.q[0])  # on the line of the pen pressing there
    off_line = np.cross(BOARD.to_world(depth_u_v[2, 1:], -0.015) - BOARD.to_world([0.0, 0.0]),
                        axis)
    assert np.linalg.norm(off_line) < REACH_TOLERANCE_M


def test_pen_ik_reports_a_point_out_of_reach(arm) -> None:  # type: ignore[no-untyped-def]
    sol = pen_ik(arm, BOARD, np.array([[0.0, 0.04], [0.5, 0.5]]))
    assert sol.reached.tolist() == [True, False]
    assert sol.error_m[1] > 0.1


@pytest.mark.parametrize("uv", [np.array([[np.nan, 0.0]]), np.zeros((2, 3))])
def test_pen_ik_rejects_bad_points(arm, uv) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(BadInput, match="board points"):
        pen_ik(arm, BOARD, uv)


def test_a_robot_without_a_pen_cannot_plan() -> None:
    aibo = load_robot("aibo-ers210").arm("front-right")
    with pytest.raises(BadInput, match="holds no pen"):
        plan_pen(aibo, BOARD, [np.zeros((2, 2))])


def test_every_point_of_the_region_is_reached(arm, region) -> None:  # type: ignore[no-untyped-def]
    w, h = region.size_m
    assert w >= 0.08 and h >= 0.06  # room for a figure
    u = np.linspace(region.u0_m, region.u1_m, 4)
    v = np.linspace(region.v0_m, region.v1_m, 4)
    grid = np.stack(np.meshgrid(u, v), -1).reshape(-1, 2)
    pressed = pen_ik(arm, BOARD, grid)
    lifted = pen_ik(arm, BOARD, grid, lift_m=lift_height(arm))
    assert pressed.error_m.max() < 2 * REACH_TOLERANCE_M
    assert lifted.error_m.max() < 2 * REACH_TOLERANCE_M


def test_pen_path_goes_down_along_and_up() -> None:
    strokes = [np.array([[0.0, 0.0], [0.02, 0.0]]), np.array([[0.0, 0.02], [0.0, 0.05]])]
    uv, lift, which, down_or_up = pen_path(strokes, 0.02)
    for i, stroke in enumerate(strokes):
        on = which == i
        assert np.all(lift[on] == 0.0)
        np.testing.assert_allclose(uv[on][[0, -1]], stroke[[0, -1]])
        steps = np.linalg.norm(np.diff(uv[on], axis=0), axis=1)
        assert steps.max() <= TRACE_STEP_M + 1e-12
        first = np.flatnonzero(on)[0]  # pressed only after descending onto the start
        assert np.all(np.diff(lift[first - DESCENT_STEPS:first + 1]) < 0)
        np.testing.assert_allclose(uv[first - DESCENT_STEPS:first], stroke[[0] * DESCENT_STEPS])
        assert down_or_up[first - DESCENT_STEPS:first].all() and not down_or_up[on].any()
    assert lift[0] == 0.02 and lift[-1] == 0.02  # starts and ends lifted
    between = (which == -1) & (np.arange(len(which)) > np.flatnonzero(which == 0)[-1]) & (
        np.arange(len(which)) < np.flatnonzero(which == 1)[0])
    assert np.all(lift[between] > 0)  # never drags the pen from one stroke to the next


@pytest.mark.parametrize("strokes", [[], [np.zeros((0, 2))], [np.array([[0.0, np.inf]])]])
def test_pen_path_rejects_bad_strokes(strokes) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(BadInput, match="stroke"):
        pen_path(strokes, 0.02)


def test_a_planned_figure_leaves_its_ink(arm, region) -> None:  # type: ignore[no-untyped-def]
    """Two strokes (a cross) planned in the region and drawn under gravity and contact: two ink
    strokes, each the planned one."""
    c = np.array([(region.u0_m + region.u1_m) / 2, (region.v0_m + region.v1_m) / 2])
    r = 0.4 * min(region.size_m)
    strokes = [c + r * np.array([[-1.0, -1.0], [1.0, 1.0]]),
               c + r * np.array([[1.0, -1.0], [-1.0, 1.0]])]
    plan = plan_pen(arm, BOARD, strokes)
    assert plan.reached[plan.pressed].all()
    ex = run_targets("pybullet", arm, plan.targets(arm.joint_names), np.radians(120), None,
                     BOARD)
    ink = ink_strokes(ex.pen)
    assert len(ink) == 2
    for drawn, planned in zip(ink, strokes, strict=True):
        assert shape_error(drawn, planned) < 0.05
        assert np.linalg.norm(drawn[0] - planned[0]) < 0.005
    assert np.nanmax(ex.pen.force_n) < 2.5  # within the pen's rated force

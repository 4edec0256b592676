"""Start from anywhere: the arm starts in a posture of the scene file (or given joints) and the
pen comes to the board from there, off it along its normal and then down, touching nothing on
the way (PyBullet, gravity and joint limits on)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from robotlib.backends.scene import arm_posture, posture_names, robot_board
from robotlib.common.errors import BadInput, RuntimeFailure
from robotlib.pipeline.execute import run_targets
from robotlib.pipeline.pen_plan import (
    APPROACH_FAR_M,
    APPROACH_OFF_M,
    PEN_AIR_M,
    _clear_of_board,
    approach_from,
    plan_pen,
)
from robotlib.pipeline.records import Targets
from robotlib.robots import load_robot

ARM = load_robot("nao").arm("right")
LIMITS = [(float(a), float(b)) for a, b in ARM.limits]
T = np.linspace(0.0, 2.0 * np.pi, 60)
CIRCLE = [np.stack([0.03 * np.cos(T), 0.03 * np.sin(T)], 1)]


@pytest.fixture(scope="module")
def circle_plan():
    return plan_pen(ARM, robot_board(), CIRCLE)


@pytest.mark.parametrize("name", ["rest", "raised", "side"])
def test_the_pen_comes_to_the_board_without_touching_it(name, circle_plan):
    board = robot_board()
    start = np.array(arm_posture(name, LIMITS))
    plan = approach_from(ARM, board, start, circle_plan)
    np.testing.assert_allclose(plan.q[0], start, atol=1e-12)
    first_press = int(np.flatnonzero(plan.lift_m == 0.0)[0])
    ahead = len(plan.q) - len(circle_plan.q)
    # off the board along its normal before the first stroke's start, then down to the plan
    lift = plan.lift_m[:ahead + 1]
    off = ahead  # the start of the last descent: the pen coming down to the plan's first
    while off > 0 and lift[off - 1] >= lift[off] - 1e-6:
        off -= 1
    assert APPROACH_OFF_M - 1e-3 <= lift[off] <= APPROACH_FAR_M + 1e-3
    assert lift[:off].min() > PEN_AIR_M  # never nearer than that before it
    gone = np.linalg.norm(plan.uv_m[off:ahead + 1] - circle_plan.uv_m[0], axis=1)
    assert gone.max() < 0.025  # over the first stroke's start (the far posture within 2.5 cm)
    assert np.all(plan.lift_m[:first_press] > 0)
    targets = Targets(ARM.joint_names, plan.q, np.arange(len(plan.q)))
    ex = run_targets("pybullet", ARM, targets, np.radians(90.0), board=board)
    assert ex.pen is not None and ex.collisions is not None
    assert ex.collisions.summary()["count"] == 0  # no link met the board or the body
    # no contact of the pen's tip with the board before the pen goes down onto the first
    # stroke's start (the plan's own first target, held over it)
    started = ex.times_s[np.flatnonzero(ex.step_target >= ahead)[0]]
    touched = ex.pen.times_s[ex.pen.force_n > 0]
    assert len(touched) and touched[0] >= started - 1e-9
    assert ex.pen.down.any()


def test_a_start_through_the_board_is_refused(circle_plan):
    board = robot_board()
    # a posture with the hand behind the board's face: the way out would cross it
    behind = ARM.check(circle_plan.q[len(circle_plan.q) // 2])
    assert not _clear_of_board(ARM, board, behind[None])
    with pytest.raises(RuntimeFailure, match="without touching the board"):
        approach_from(ARM, board, behind, circle_plan)


def test_named_and_given_postures_within_the_limits():
    assert {"rest", "raised", "side", "folded"} <= set(posture_names())
    np.testing.assert_allclose(arm_posture("10,-20,30,40", LIMITS),
                               np.radians([10, -20, 30, 40]), atol=1e-12)
    for bad, says in [("wave", "is a posture"), ("1,2,3", "4 finite joint angles"),
                      ("1,2,3,nan", "4 finite joint angles"),
                      ("0,30,0,10", "joint 2 at 30 deg is outside its limits")]:
        with pytest.raises(BadInput, match=says):
            arm_posture(bad, LIMITS)


def test_a_start_posture_outside_the_limits_is_one_line_exit_2(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "robotlib.cli", "imitate", "--figure", "circle",
                           "--level", "figure", "--arm-start", "0,-10,0,100", "--out",
                           str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert "joint 4 at 100 deg is outside its limits" in lines[0]

"""The closed-form inverse: exact on the reachable set, documented and sane outside it."""

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.inverse.closed_form import ClosedFormInverse
from robotlib.robots import load_robot
from vision.stick_figure import stick_error_deg


def sample(arm, n, seed):
    lim = arm.limits.copy()
    # the branch the inverse returns: shoulder roll within ±90° of the elbow-offset axis
    lim[1] = np.clip(lim[1], -np.pi / 2 + 0.02, np.pi / 2 - 0.02)
    lim[3, 0] = max(lim[3, 0], np.radians(2.0))  if lim[3].mean() > 0 else lim[3, 0]
    lim[3, 1] = min(lim[3, 1], np.radians(-2.0)) if lim[3].mean() < 0 else lim[3, 1]
    q = np.random.default_rng(seed).uniform(lim[:, 0], lim[:, 1], size=(n, 4))
    cos_upper = np.cos(q[:, 1] + ClosedFormInverse(arm).delta)
    return q[np.abs(cos_upper) > 0.03]  # away from the shoulder singularity


@pytest.mark.parametrize("robot", ["nao", "nao-v5"])
@pytest.mark.parametrize("side", ["right", "left"])
def test_recovers_joints_on_reachable_set(robot, side):
    arm = load_robot(robot).arm(side)
    q = sample(arm, 3000, seed=11)
    result = ClosedFormInverse(arm).solve(arm.stick(q))
    assert not result.clamped.any()
    assert np.abs(result.q - q).max() < 1e-6


@pytest.mark.parametrize("robot", ["nao", "nao-v5"])
def test_reproduces_every_figure_within_limits(robot):
    """Over the whole limit range (both shoulder branches of V3.2) the figure is exact."""
    arm = load_robot(robot).arm("right")
    lim = arm.limits
    q = np.random.default_rng(12).uniform(lim[:, 0], lim[:, 1], size=(3000, 4))
    stick = arm.stick(q)
    result = ClosedFormInverse(arm).solve(stick)
    ok = ~(result.shoulder_singular | result.elbow_singular)
    assert ok.mean() > 0.95
    assert stick_error_deg(arm.stick(result.q[ok]), stick[ok]).max() < 1e-6


def test_unreachable_direction_is_clamped_and_flagged():
    arm = load_robot("nao").arm("right")
    inv = ClosedFormInverse(arm)
    # upper arm pointing to the robot's LEFT: the right shoulder roll stops at -0.5°
    left = np.array([np.pi, 0.0, np.pi, 0.0])  # r = 180°: stretched out to the left
    result = inv.solve(left)
    assert result.clamped[0, 1] and not result.reachable[0]
    q = result.q[0]
    assert arm.limits[1, 0] <= q[1] <= arm.limits[1, 1]
    # the nearest reachable upper arm: as close as the roll limit allows (90.5° away)
    err = stick_error_deg(arm.stick(q), left)[0]
    assert err == pytest.approx(90.5, abs=0.1)


def test_singular_configurations_keep_previous_joints():
    arm = load_robot("nao").arm("right")
    inv = ClosedFormInverse(arm)
    previous = np.array([0.3, -0.4, 0.7, 0.6])
    # forearm parallel to the upper arm: the elbow yaw is undefined
    straight = arm.stick(np.array([0.5, -0.6, 0.0, np.radians(0.5)]))
    r = inv.solve(straight, previous=previous)
    assert r.elbow_singular[0] and r.q[0, 2] == pytest.approx(previous[2])
    # upper arm along the pitch axis (stretched out to the right): the pitch is undefined
    sideways = np.array([0.0, 0.0, -np.pi / 2, 0.3])
    r = inv.solve(sideways, previous=previous)
    assert r.shoulder_singular[0] and r.q[0, 0] == pytest.approx(previous[0])


def test_bad_input():
    inv = ClosedFormInverse(load_robot("nao").arm("right"))
    with pytest.raises(BadInput, match="NaN"):
        inv.solve([0.0, np.nan, 0.0, 0.0])
    with pytest.raises(BadInput, match="4 angles"):
        inv.solve([0.0, 0.0, 0.0])
    with pytest.raises(BadInput, match="Nao-like"):
        ClosedFormInverse(load_robot("aibo-ers7").arm("front-left"))

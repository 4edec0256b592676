"""The controller drives a backend through targets within limits and speed, then stops."""

import numpy as np
import pytest

from robotlib.backends import KinematicBackend
from robotlib.common.errors import BadInput
from robotlib.pipeline.execute import execute
from robotlib.robots import load_robot


def make(speed_deg_s=60.0):
    return KinematicBackend(load_robot("nao").arm("right"), max_speed_rad_s=np.radians(speed_deg_s))


def test_reaches_every_target_in_order_then_stops():
    backend = make()
    targets = np.radians([[60, -40, 100, 60], [70, -30, 100, 70], [65, -50, 90, 50]])
    backend.reset(targets[0])
    ex = execute(backend, targets, dt_s=1 / 30)
    assert ex.reached_in_time.all()
    np.testing.assert_allclose(ex.reached, targets, atol=np.radians(0.5))
    np.testing.assert_allclose(ex.measured[-1], targets[-1], atol=np.radians(0.5))
    # it stopped: the last step is where the last target was met
    assert np.allclose(ex.measured[-1], ex.reached[-1])
    speed = np.abs(np.diff(ex.measured, axis=0)) * 30
    assert speed.max() <= np.radians(60) + 1e-9


def test_clamped_targets_are_reported_and_limits_held():
    backend = make()
    targets = np.radians([[60, -40, 100, 60], [60, 10, 100, 60]])  # roll +10° is beyond -0.5°
    backend.reset(targets[0])
    ex = execute(backend, targets)
    assert ex.clamped_targets == (1,)
    lim = backend.limits
    assert np.all(ex.measured >= lim[:, 0] - 1e-12) and np.all(ex.measured <= lim[:, 1] + 1e-12)


def test_timeout_is_reported():
    backend = make(speed_deg_s=1.0)
    backend.reset(np.radians([60, -40, 100, 60]))
    ex = execute(backend, np.radians([[80, -40, 100, 60]]), timeout_s=0.5)
    assert not ex.reached_in_time[0]


def test_bad_targets():
    with pytest.raises(BadInput, match="targets must be"):
        execute(make(), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="RShoulderRoll"):
        execute(make(), [[0.0, np.nan, 0.0, 0.0]])

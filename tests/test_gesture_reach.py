"""The approach and the retreat as reaches: the detour is measured in the geodesic's metric."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotlib.gesture.reach import REACH_PRICE, reach_cost, sphere_arc_length


def _on_sphere(angles_rad, radius_m=0.55, azimuth_rad=0.0):
    """Points of the meridian through the hanging arm (angle 0 straight down)."""
    a = np.asarray(angles_rad, dtype=float)
    return radius_m * np.c_[np.sin(a) * np.cos(azimuth_rad), np.sin(a) * np.sin(azimuth_rad),
                            -np.cos(a)]


def _arc(points):
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
                min_size=2, max_size=12), st.floats(0.3, 0.6))
def test_a_path_is_never_shorter_on_the_sphere_than_the_geodesic(directions, radius):
    d = np.array(directions)
    d = d[np.linalg.norm(d, axis=1) > 0.1]
    if len(d) < 2:
        return
    p = radius * d / np.linalg.norm(d, axis=1, keepdims=True)
    cost = reach_cost(p, _arc(p), 0, len(p) - 1, price=0.0)
    geodesic = radius * np.arccos(np.clip(p[0] @ p[-1] / radius**2, -1, 1))
    assert sphere_arc_length(p)[-1] >= geodesic - 1e-6
    assert cost >= -1e-12


def test_a_coarsely_sampled_rise_leaves_no_slack_for_a_swipe():
    # a fast rise from hanging to straight ahead, a quarter turn in two frames: its chords cut
    # inside the sphere (4% shorter); then the hand swipes across, a quarter turn about the
    # vertical
    rise = _on_sphere(np.linspace(0, np.pi / 2, 3))
    t = np.linspace(0, np.pi / 2, 3)
    swipe = 0.55 * np.c_[np.cos(t), np.sin(t), np.zeros(3)][1:]
    path = np.concatenate([rise, swipe])
    arc = _arc(path)
    along = reach_cost(path, arc, 0, 2)  # the rise alone follows its great circle
    assert float(along) == pytest.approx(REACH_PRICE * arc[2], abs=1e-9)
    # rest -> the swipe's end is a quarter turn too, so the swipe is all detour: at least its
    # length on the sphere (0.55 * pi / 2), whatever the chords say
    taken = reach_cost(path, arc, 0, len(path) - 1) - REACH_PRICE * arc[-1]
    assert taken > 0.55 * np.pi / 2 * 0.99

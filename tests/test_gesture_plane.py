"""The drawing plane: fitted from the data, frontal-most where the data leave it open."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotlib.common.errors import BadInput
from robotlib.gesture.plane import fit_plane, frontal_plane, plane_with_normal


def _rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _circle(n=40, r=0.15):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.c_[np.zeros(n), -r * np.cos(t), r * np.sin(t)]  # in the frontal plane


def test_frontal_axes_are_the_board_coordinates():
    p = frontal_plane([0.4, -0.2, 0.1])
    np.testing.assert_allclose([p.normal, p.u, p.v], [[1, 0, 0], [0, -1, 0], [0, 0, 1]])
    uv = p.project([[0.4, -0.3, 0.2], [0.5, -0.2, 0.1]])
    np.testing.assert_allclose(uv, [[0.1, 0.1], [0.0, 0.0]])  # u to the right, v up
    assert p.depth([0.5, 0.0, 0.0]) == pytest.approx(0.1)
    assert p.tilt_deg == 0.0


def test_circle_in_front_gives_the_frontal_plane():
    plane = fit_plane(_circle() + [0.4, -0.25, 0.0])
    np.testing.assert_allclose(plane.normal, [1, 0, 0], atol=1e-9)
    np.testing.assert_allclose(plane.u, [0, -1, 0], atol=1e-9)
    np.testing.assert_allclose(plane.origin_m, [0.4, -0.25, 0.0], atol=1e-9)
    assert not plane.line_like


@settings(max_examples=40, deadline=None)
@given(yaw=st.floats(-60, 60), pitch=st.floats(-60, 60))
def test_a_tilted_figure_gives_its_plane(yaw, pitch):
    rot = _rotation([0, 0, 1], np.radians(yaw)) @ _rotation([0, 1, 0], np.radians(pitch))
    pts = _circle() @ rot.T + [0.4, -0.2, 0.0]
    plane = fit_plane(pts, depth_tolerance_m=0.0)  # plain least squares
    np.testing.assert_allclose(abs(plane.normal @ (rot @ [1, 0, 0])), 1.0, atol=1e-9)
    assert plane.normal[0] >= 0  # faces away from the demonstrator
    assert plane.v[2] >= abs(plane.v[0]) - 1e-9 or plane.v[2] > 0  # v is up-most
    # projection and lifting are inverse on the plane
    np.testing.assert_allclose(plane.lift(plane.project(pts)), pts, atol=1e-9)


def test_the_frontal_prior_keeps_a_small_tilt_and_ignores_depth_wobble():
    rot = _rotation([0, 0, 1], np.radians(20))
    tilted = fit_plane(_circle(r=0.3) @ rot.T)
    assert 10 < tilted.tilt_deg < 21  # shrunk a little towards frontal, not removed
    # a swipe: straight in the frontal view, bowing towards the body like an arm's swing
    t = np.linspace(-0.6, 0.6, 25)
    swipe = np.c_[0.5 * np.cos(t), -0.5 * np.sin(t), 0.02 * np.sin(3 * t)]
    plane = fit_plane(swipe)
    assert plane.tilt_deg < 15  # not the swing's own (horizontal) plane
    assert abs(plane.project(swipe[-1])[0] - plane.project(swipe[0])[0]) > 0.5


@pytest.mark.parametrize("direction", [[0, -1, 0], [0, -1, 1], [0.3, -1, 0.2], [0, 0, 1]])
def test_a_line_leaves_the_tilt_open_and_the_plane_is_the_frontal_most(direction):
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    pts = np.linspace(-0.1, 0.1, 15)[:, None] * d + [0.4, -0.2, 0.0]
    plane = fit_plane(pts)
    assert plane.line_like
    assert abs(plane.normal @ d) < 1e-9  # contains the line
    expected = np.array([1.0, 0, 0]) - d[0] * d
    np.testing.assert_allclose(plane.normal, expected / np.linalg.norm(expected), atol=1e-9)


def test_missing_points_are_ignored_and_bad_input_is_one_line():
    pts = _circle()
    pts[3] = np.nan
    assert fit_plane(pts).normal[0] == pytest.approx(1.0)
    for bad, msg in [(np.zeros((5, 2)), r"\(N, 3\)"), (np.full((4, 3), np.nan), "two finite"),
                     (np.ones((6, 3)), "coincide")]:
        with pytest.raises(BadInput, match=msg) as err:
            fit_plane(bad)
        assert "\n" not in str(err.value)
    with pytest.raises(BadInput, match="weights"):
        fit_plane(pts, weights=np.ones(3))
    with pytest.raises(BadInput, match="non-zero"):
        plane_with_normal([0, 0, 0], [0, 0, 0])


def test_a_horizontal_plane_still_has_axes():
    p = plane_with_normal([0, 0, 1], [0, 0, 0])
    np.testing.assert_allclose(p.v, [1, 0, 0])  # "up" on a table is forward
    np.testing.assert_allclose(np.cross(p.u, p.v), -p.normal)  # u x v points at the drawer

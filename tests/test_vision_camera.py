"""The pinhole camera: FOV intrinsics, V-frame conventions, projection and rays."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotlib.common.errors import BadInput
from vision import Camera


def nao() -> Camera:
    return Camera.looking_forward(320, 240, 47.8, 36.8)


def test_fov_edges_land_on_the_image_edges() -> None:
    cam = nao()
    h = np.tan(np.radians(47.8 / 2))
    v = np.tan(np.radians(36.8 / 2))
    uv, depth = cam.project([[1.0, 0.0, 0.0], [1.0, -h, 0.0], [1.0, h, 0.0], [1.0, 0.0, -v]])
    assert np.allclose(uv[0], [159.5, 119.5])  # principal point at the image centre
    assert np.allclose(uv[1], [319.5, 119.5])  # right edge (robot's right is -y)
    assert np.allclose(uv[2], [-0.5, 119.5])
    assert np.allclose(uv[3], [159.5, 239.5])  # bottom edge (down is -z)
    assert np.allclose(depth, 1.0)


def test_pitch_down_moves_the_horizon_up_in_the_image() -> None:
    cam = Camera.looking_forward(320, 240, 47.8, 36.8, position_m=(0, 0, 0.5), pitch_down_deg=10)
    uv, _ = cam.project([[5.0, 0.0, 0.5]])  # straight ahead, at camera height
    expected_v = 119.5 - cam.fy_px * np.tan(np.radians(10))
    assert uv[0, 1] == pytest.approx(expected_v)
    assert uv[0, 0] == pytest.approx(159.5)
    ray = cam.ray([[159.5, 119.5]])[0]
    assert np.allclose(ray, [np.cos(np.radians(10)), 0, -np.sin(np.radians(10))])


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-30, 30), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5),
    st.floats(0.5, 5.0), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0),
)
def test_ray_of_a_projection_passes_through_the_point(pitch, px, py, pz, x, y, z) -> None:
    cam = Camera.looking_forward(208, 160, 56.9, 45.2, (px, py, pz), pitch)
    p = np.array([px + x * np.cos(np.radians(pitch)), py + y, pz + z])
    uv, depth = cam.project(p)
    if depth <= 0.05:
        return
    ray = cam.ray(uv)
    to_p = (p - cam.position_m) / np.linalg.norm(p - cam.position_m)
    assert np.allclose(ray, to_p, atol=1e-9)


def test_points_behind_the_camera_do_not_project() -> None:
    uv, depth = nao().project([[-1.0, 0.0, 0.0]])
    assert depth[0] < 0 and np.all(np.isnan(uv))


def test_bad_cameras_and_points_are_bad_input() -> None:
    with pytest.raises(BadInput, match="fov"):
        Camera.looking_forward(320, 240, 180.0, 36.8)
    with pytest.raises(BadInput, match="rotation"):
        Camera(320, 240, 47.8, 36.8, rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(BadInput, match="finite"):
        nao().project([[np.nan, 0, 0]])
    with pytest.raises(BadInput, match=r"\(\.\.\., 2\)"):
        nao().ray([1.0, 2.0, 3.0])

"""Blobs: 8-connected components, minimum area, ellipse moments; centres on synthetic frames."""

from __future__ import annotations

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from vision import find_blobs
from vision.table_training import train_colour_table

try:
    from test_vision_scene import GREEN, RED, YELLOW, arm_points, render, training_set
except ImportError:  # tests/ imported as a package
    from tests.test_vision_scene import GREEN, RED, YELLOW, arm_points, render, training_set


def draw_ellipse(h: int, w: int, centre, a: float, b: float, angle_rad: float):
    """Filled ellipse, semi-axes a >= b, major axis at angle_rad counter-clockwise on screen."""
    v, u = np.mgrid[0:h, 0:w].astype(float)
    du, dv = u - centre[0], -(v - centre[1])  # dv up
    x = du * np.cos(angle_rad) + dv * np.sin(angle_rad)
    y = -du * np.sin(angle_rad) + dv * np.cos(angle_rad)
    return ((x / a) ** 2 + (y / b) ** 2 <= 1.0).astype(np.uint8)


@pytest.mark.parametrize("angle_deg", [0.0, 30.0, 90.0, -60.0, 135.0])
def test_ellipse_axes_and_orientation_from_moments(angle_deg: float) -> None:
    a, b = 30.0, 12.0
    cls = draw_ellipse(200, 240, (118.3, 97.6), a, b, np.radians(angle_deg)) * 2
    (blob,) = find_blobs(cls, min_area=10)
    assert blob.colour == 2
    assert blob.centre_px == pytest.approx((118.3, 97.6), abs=0.05)
    assert blob.area_px == pytest.approx(np.pi * a * b, rel=0.01)
    assert blob.major_axis_px == pytest.approx(2 * a, rel=0.01)
    assert blob.minor_axis_px == pytest.approx(2 * b, rel=0.02)
    expected = (angle_deg + 90.0) % 180.0 - 90.0  # (-90, 90]
    diff = (np.degrees(blob.orientation_rad) - expected + 90.0) % 180.0 - 90.0
    assert abs(diff) < 0.5
    u0, v0, bw, bh = blob.bbox_px
    vs, us = np.nonzero(cls)
    assert (u0, v0, bw, bh) == (us.min(), vs.min(), np.ptp(us) + 1, np.ptp(vs) + 1)


def test_components_are_8_connected_and_filtered_by_area() -> None:
    cls = np.zeros((20, 20), np.uint8)
    cls[2, 2] = cls[3, 3] = cls[4, 4] = 1  # a diagonal line: one blob when 8-connected
    cls[10:14, 10:14] = 1  # 16 px
    cls[0, 19] = 1  # single pixel
    cls[15:18, 0:3] = 5  # another class
    blobs = find_blobs(cls, min_area=2)
    ones = [b for b in blobs if b.colour == 1]
    assert [b.area_px for b in ones] == [16, 3]  # largest first; the single pixel dropped
    assert ones[1].centre_px == pytest.approx((3.0, 3.0))
    assert [b.colour for b in find_blobs(cls, min_area=2, colours=[5])] == [5]
    assert find_blobs(np.zeros((8, 8), np.uint8)) == []


def test_blob_centres_match_the_projected_marker_centres() -> None:
    train = training_set(seed=21, n=4)
    table = train_colour_table([s.frame for s in train], [s.mask for s in train], seed=0, bits=6,
                              sigmas=(2.0, 4.0, 8.0), cap_per_class=600)
    rng = np.random.default_rng(5)
    errs = []
    for stick in ([0, 0, 0.5, 0], [-0.6, 0.3, 0.2, -0.4], [0.4, -0.5, 1.2, 0.4]):
        sc = render(arm_points(np.array(stick)), rng, sigma_y=2.0, sigma_uv=2.0)
        blobs = find_blobs(table.classify(sc.frame), min_area=10, colours=[GREEN, RED, YELLOW])
        for j, c in enumerate((GREEN, RED, YELLOW)):
            best = max((b for b in blobs if b.colour == c), key=lambda b: b.area_px)
            errs.append(np.hypot(*(np.array(best.centre_px) - sc.centres_px[j])))
    assert max(errs) < 0.5, errs  # pixels


@pytest.mark.parametrize(
    "bad", [np.zeros((4, 4), np.float32), np.zeros((4, 4, 3), np.uint8), np.zeros((0, 4), np.uint8)]
)
def test_bad_class_images_are_bad_input(bad) -> None:
    with pytest.raises(BadInput, match="class image"):
        find_blobs(bad)


def test_bad_parameters_are_bad_input() -> None:
    with pytest.raises(BadInput, match="min_area"):
        find_blobs(np.zeros((4, 4), np.uint8), min_area=0)
    with pytest.raises(BadInput, match="0..255"):
        find_blobs(np.zeros((4, 4), np.uint8), colours=[300])

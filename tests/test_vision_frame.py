"""YUV422 frames: byte order, BT.601 conversions, sizes, sensor noise, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from vision import RESOLUTIONS, YUV422Frame, add_sensor_noise, rgb_to_frame
from vision.frame import yuv444_to_frame, yuv_to_rgb


def test_bytes_are_yuyv_per_pixel_pair() -> None:
    buf = bytes([10, 100, 20, 200, 30, 110, 40, 210])  # Y0 U Y1 V, Y2 U Y3 V
    f = YUV422Frame.from_bytes(buf, 4, 1)
    yuv = f.to_yuv444()
    assert yuv[0, :, 0].tolist() == [10, 20, 30, 40]
    assert yuv[0, :, 1].tolist() == [100, 100, 110, 110]
    assert yuv[0, :, 2].tolist() == [200, 200, 210, 210]
    assert f.to_bytes() == buf


@pytest.mark.parametrize("name", sorted(RESOLUTIONS))
def test_every_camera_resolution_round_trips(name: str) -> None:
    w, h = RESOLUTIONS[name]
    rng = np.random.default_rng(1)
    # pairs of equal pixels: 4:2:2 subsampling loses nothing, so RGB comes back to +-2 levels
    half = rng.integers(30, 220, size=(h, w // 2, 3), dtype=np.uint8)
    rgb = np.repeat(half, 2, axis=1)
    f = rgb_to_frame(rgb)
    assert f.shape == (h, w) and len(f.to_bytes()) == w * h * 2
    assert np.abs(f.to_rgb().astype(int) - rgb).max() <= 2


def test_bt601_full_range_reference_colours() -> None:
    # full-range BT.601 (JFIF): white -> (255, 128, 128); pure red -> (76, 85, 255)
    rgb = np.array([[[255, 255, 255], [255, 0, 0], [0, 0, 0], [0, 0, 255]]], np.uint8)
    yuv = rgb_to_frame(np.repeat(rgb, 2, axis=1)).to_yuv444()[:, ::2]  # equal pixel pairs
    assert yuv[0, 0].tolist() == [255, 128, 128]
    assert yuv[0, 1].tolist() == [76, 85, 255]
    assert yuv[0, 2].tolist() == [0, 128, 128]
    assert yuv[0, 3].tolist() == [29, 255, 107]
    assert np.abs(yuv_to_rgb(yuv).astype(int) - rgb).max() <= 1


def test_chroma_is_the_mean_of_each_pair() -> None:
    yuv = np.array([[[50, 100, 140], [60, 110, 150]]], np.uint8)
    f = yuv444_to_frame(yuv)
    assert f.data[0, :, 0].tolist() == [50, 60]
    assert f.data[0, :, 1].tolist() == [105, 145]


def test_sensor_noise_has_the_requested_sigma_and_is_reproducible() -> None:
    f = YUV422Frame(np.full((240, 320, 2), 128, np.uint8))
    a = add_sensor_noise(f, np.random.default_rng(7), sigma_y=3.0, sigma_uv=6.0)
    b = add_sensor_noise(f, np.random.default_rng(7), sigma_y=3.0, sigma_uv=6.0)
    assert np.array_equal(a.data, b.data)
    d = a.data.astype(float) - 128
    assert d[:, :, 0].std() == pytest.approx(3.0, rel=0.05)
    assert d[:, :, 1].std() == pytest.approx(6.0, rel=0.05)
    assert abs(d.mean()) < 0.1
    assert np.array_equal(add_sensor_noise(f, np.random.default_rng(7), 0.0, 0.0).data, f.data)


@pytest.mark.parametrize(
    "data",
    [
        np.zeros((240, 320, 2), np.float32),  # wrong dtype
        np.zeros((240, 320), np.uint8),  # no byte-pair axis
        np.zeros((240, 321, 2), np.uint8),  # odd width
        np.zeros((240, 320, 3), np.uint8),  # RGB, not YUYV
        [[1, 2]],  # not an array
    ],
)
def test_malformed_frames_are_bad_input(data) -> None:
    with pytest.raises(BadInput):
        YUV422Frame(data)


def test_wrong_sizes_are_bad_input() -> None:
    with pytest.raises(BadInput, match="153600 bytes"):
        YUV422Frame.from_bytes(bytes(1000), 320, 240)
    with pytest.raises(BadInput, match="even width"):
        YUV422Frame.from_bytes(bytes(321 * 2), 321, 1)
    with pytest.raises(BadInput):
        rgb_to_frame(np.zeros((10, 10, 3), np.float64))
    f = YUV422Frame(np.zeros((2, 2, 2), np.uint8))
    with pytest.raises(BadInput, match="Generator"):
        add_sensor_noise(f, 0)  # type: ignore[arg-type]
    with pytest.raises(BadInput, match="sigma_y"):
        add_sensor_noise(f, np.random.default_rng(0), sigma_y=float("nan"))

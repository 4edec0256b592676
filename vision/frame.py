"""Camera frames in YUV422 (YUYV byte order), conversions from and to RGB, and sensor noise.

A frame is what the robot's camera delivers (DESIGN.md §6): per pair of pixels four bytes
``Y0 U Y1 V``, the two pixels sharing one chroma sample (4:2:2). `YUV422Frame` holds it as a
uint8 array of shape (H, W, 2) that, flattened in C order, *is* the YUYV byte stream.
`rgb_to_frame` and `yuv_to_rgb` convert with BT.601 full-range weights (its docstring says
why), `add_sensor_noise` adds the camera's noise. Known camera resolutions (width x height):
Nao top camera 320x240, Aibo ERS-210 176x144, Aibo ERS-7 208x160 (DESIGN.md §5); any even
width works.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput

#: (width_px, height_px) of the cameras the project knows.
RESOLUTIONS: dict[str, tuple[int, int]] = {
    "nao": (320, 240),
    "ers210": (176, 144),
    "ers7": (208, 160),
}

# BT.601 full-range RGB -> YUV (rows: Y, U=Cb, V=Cr); offsets 0, 128, 128.
_RGB_TO_YUV = np.array(
    [
        [0.299, 0.587, 0.114],
        [-0.168736, -0.331264, 0.5],
        [0.5, -0.418688, -0.081312],
    ]
)
_YUV_TO_RGB = np.linalg.inv(_RGB_TO_YUV)
_YUV_OFFSET = np.array([0.0, 128.0, 128.0])


@dataclass(frozen=True, eq=False)
class YUV422Frame:
    """One YUYV frame. ``data``: uint8, shape (height_px, width_px, 2): channel 0 is Y of every
    pixel, channel 1 is U at even columns and V at odd columns (flattened in C order, the YUYV
    byte stream)."""

    data: NDArray[np.uint8]

    def __post_init__(self) -> None:
        d = self.data
        if not isinstance(d, np.ndarray):
            raise BadInput(f"a YUV422 frame needs a numpy array, got {type(d).__name__}")
        if d.dtype != np.uint8:
            raise BadInput(f"a YUV422 frame must be uint8, got dtype {d.dtype}")
        if d.ndim != 3 or d.shape[2] != 2:
            raise BadInput(f"a YUV422 frame has shape (H, W, 2), got {d.shape}")
        if d.shape[0] < 1 or d.shape[1] < 2 or d.shape[1] % 2:
            raise BadInput(f"a YUV422 frame needs an even width >= 2, got width {d.shape[1]}")
        if not d.flags.c_contiguous:
            object.__setattr__(self, "data", np.ascontiguousarray(d))

    @property
    def width_px(self) -> int:
        return int(self.data.shape[1])

    @property
    def height_px(self) -> int:
        return int(self.data.shape[0])

    @property
    def shape(self) -> tuple[int, int]:
        """(height_px, width_px), like an image."""
        return (self.height_px, self.width_px)

    @classmethod
    def from_bytes(cls, buf: bytes, width_px: int, height_px: int) -> YUV422Frame:
        """A frame from a raw YUYV byte buffer of exactly ``width_px * height_px * 2`` bytes."""
        _check_size(width_px, height_px)
        expected = width_px * height_px * 2
        if len(buf) != expected:
            raise BadInput(
                f"a {width_px}x{height_px} YUV422 frame has {expected} bytes, got {len(buf)}"
            )
        arr = np.frombuffer(buf, dtype=np.uint8).reshape(height_px, width_px, 2).copy()
        return cls(arr)

    def to_bytes(self) -> bytes:
        """The YUYV byte stream (Y0 U Y1 V per pixel pair, rows top to bottom)."""
        return self.data.tobytes()

    def y(self) -> NDArray[np.uint8]:
        """Luma, shape (H, W)."""
        return self.data[:, :, 0]

    def to_yuv444(self) -> NDArray[np.uint8]:
        """(H, W, 3) uint8 Y, U, V per pixel (each pair's chroma repeated on both pixels)."""
        h, w = self.shape
        out = np.empty((h, w, 3), dtype=np.uint8)
        out[:, :, 0] = self.data[:, :, 0]
        u = self.data[:, 0::2, 1]
        v = self.data[:, 1::2, 1]
        out[:, 0::2, 1] = u
        out[:, 1::2, 1] = u
        out[:, 0::2, 2] = v
        out[:, 1::2, 2] = v
        return out

    def to_rgb(self) -> NDArray[np.uint8]:
        """(H, W, 3) uint8 RGB (BT.601 full range)."""
        return yuv_to_rgb(self.to_yuv444())


def _check_size(width_px: int, height_px: int) -> None:
    if int(width_px) != width_px or int(height_px) != height_px:
        raise BadInput(f"frame size must be integers, got {width_px}x{height_px}")
    if width_px < 2 or height_px < 1 or width_px % 2:
        raise BadInput(f"a YUV422 frame needs an even width >= 2, got {width_px}x{height_px}")


def _check_image3(img: NDArray, what: str) -> NDArray[np.float64]:
    img = np.asarray(img)
    if img.ndim != 3 or img.shape[2] != 3:
        raise BadInput(f"{what} image must have shape (H, W, 3), got {img.shape}")
    if img.dtype != np.uint8:
        raise BadInput(f"{what} image must be uint8, got dtype {img.dtype}")
    return img.astype(np.float64)


def yuv_to_rgb(yuv: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """(H, W, 3) uint8 YUV (BT.601 full range) -> (H, W, 3) uint8 RGB."""
    f = _check_image3(yuv, "a YUV")
    rgb = (f - _YUV_OFFSET) @ _YUV_TO_RGB.T
    return np.clip(np.rint(rgb), 0, 255).astype(np.uint8)


def _frame_from_float_yuv(yuv: NDArray[np.float64]) -> YUV422Frame:
    h, w, _ = yuv.shape
    _check_size(w, h)
    data = np.empty((h, w, 2), dtype=np.uint8)
    data[:, :, 0] = np.clip(np.rint(yuv[:, :, 0]), 0, 255)
    uv = 0.5 * (yuv[:, 0::2, 1:] + yuv[:, 1::2, 1:])  # (H, W/2, 2): the pair's mean U and V
    uv8 = np.clip(np.rint(uv), 0, 255).astype(np.uint8)
    data[:, 0::2, 1] = uv8[:, :, 0]
    data[:, 1::2, 1] = uv8[:, :, 1]
    return YUV422Frame(data)


def yuv444_to_frame(yuv: NDArray[np.uint8]) -> YUV422Frame:
    """(H, W, 3) uint8 YUV -> YUV422 frame; each pair's U and V are the mean of its two pixels."""
    return _frame_from_float_yuv(_check_image3(yuv, "a YUV"))


def rgb_to_frame(rgb: NDArray[np.uint8]) -> YUV422Frame:
    """(H, W, 3) uint8 RGB -> YUV422 frame (BT.601 full range, chroma averaged per pair).

    Colour conversion: ITU-R BT.601 luma/chroma weights in **full range** (the JPEG/JFIF variant:
    Y, U, V all in 0..255, U and V centred on 128), the weights of OpenCV's ``COLOR_RGB2YCrCb``.
    (Whether a real camera delivers full or studio range 16..235 is a property of its driver; a
    colour table trained on that camera's own frames absorbs either.) Chroma is subsampled by
    averaging each pixel pair.
    """
    f = _check_image3(rgb, "an RGB")
    return _frame_from_float_yuv(f @ _RGB_TO_YUV.T + _YUV_OFFSET)


def add_sensor_noise(
    frame: YUV422Frame,
    rng: np.random.Generator,
    sigma_y: float = 2.0,
    sigma_uv: float = 2.0,
) -> YUV422Frame:
    """A new frame with independent Gaussian noise on every Y and every U/V sample.

    Parameters
    ----------
    frame : YUV422Frame
    rng : numpy.random.Generator
        The only source of randomness (no global state).
    sigma_y, sigma_uv : float
        Standard deviations in 8-bit code values (0..255) of the luma and chroma noise.
        Results are rounded and clipped to 0..255.
    """
    if not isinstance(rng, np.random.Generator):
        raise BadInput(f"add_sensor_noise needs a numpy.random.Generator, got {type(rng).__name__}")
    for name, s in (("sigma_y", sigma_y), ("sigma_uv", sigma_uv)):
        if not np.isfinite(s) or s < 0:
            raise BadInput(f"{name} must be a finite number >= 0, got {s}")
    d = frame.data.astype(np.float64)
    sig = np.array([sigma_y, sigma_uv])
    d += rng.standard_normal(d.shape) * sig
    return YUV422Frame(np.clip(np.rint(d), 0, 255).astype(np.uint8))

"""Small drawing helpers for plugin views (OpenCV on RGB uint8 arrays): text, panels, line plots.

OpenCV rather than matplotlib because a live view is redrawn many times a second; the plots
have axes, ticks, titles and legends so that a PNG reads on its own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

RGB = tuple[int, int, int]
BG: RGB = (255, 255, 255)
FG: RGB = (20, 20, 20)
GRID: RGB = (225, 225, 225)
FONT = cv2.FONT_HERSHEY_SIMPLEX


def canvas(height_px: int, width_px: int, colour: RGB = BG) -> NDArray[np.uint8]:
    img = np.empty((height_px, width_px, 3), np.uint8)
    img[:] = colour
    return img


def text(img: NDArray[np.uint8], s: str, xy: tuple[int, int], scale: float = 0.45,
         colour: RGB = FG, thickness: int = 1, anchor: str = "left") -> None:
    """Draw ``s`` with its baseline at ``xy`` (``anchor`` left, centre or right)."""
    (w, _), _ = cv2.getTextSize(s, FONT, scale, thickness)
    x, y = xy
    if anchor == "centre":
        x -= w // 2
    elif anchor == "right":
        x -= w
    cv2.putText(img, s, (int(x), int(y)), FONT, scale, colour, thickness, cv2.LINE_AA)


def nice_ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    """About ``n`` round tick values covering [lo, hi]."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return [lo]
    raw = (hi - lo) / max(1, n)
    mag = 10 ** math.floor(math.log10(raw))
    step = min((m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw), default=10 * mag)
    start = math.ceil(lo / step) * step
    return [start + k * step for k in range(int((hi - start) / step + 1e-9) + 1)]


def _fmt(v: float) -> str:
    return f"{v:.0f}" if abs(v) >= 10 or v == int(v) else f"{v:.2g}"


@dataclass(frozen=True)
class Series:
    """One line of a plot: x and y values, colour, legend label; ``marker`` draws dots."""

    x: ArrayLike
    y: ArrayLike
    colour: RGB
    label: str = ""
    marker: bool = False
    thickness: int = 1
    marker_px: int = 2


def plot(img: NDArray[np.uint8], rect: tuple[int, int, int, int], series: Sequence[Series],
         title: str = "", xlabel: str = "", ylabel: str = "",
         ylim: tuple[float, float] | None = None, xlim: tuple[float, float] | None = None,
         equal_aspect: bool = False, legend: bool = True) -> None:
    """A line plot inside ``rect`` = (x, y, width, height) of ``img``."""
    x0, y0, w, h = rect
    left, right, top, bottom = 46, 8, 20 if title else 8, 30 if xlabel else 18
    px, py, pw, ph = x0 + left, y0 + top, w - left - right, h - top - bottom
    if title:
        text(img, title, (x0 + w // 2, y0 + 14), 0.45, anchor="centre")
    xs = [np.asarray(s.x, float).ravel() for s in series]
    ys = [np.asarray(s.y, float).ravel() for s in series]
    allx = np.concatenate(xs) if xs else np.zeros(0)
    ally = np.concatenate(ys) if ys else np.zeros(0)
    allx, ally = allx[np.isfinite(allx)], ally[np.isfinite(ally)]
    xl = xlim or ((float(allx.min()), float(allx.max())) if allx.size else (0.0, 1.0))
    yl = ylim or ((float(ally.min()), float(ally.max())) if ally.size else (0.0, 1.0))
    if xl[1] - xl[0] < 1e-9:
        xl = (xl[0] - 0.5, xl[1] + 0.5)
    if yl[1] - yl[0] < 1e-9:
        yl = (yl[0] - 0.5, yl[1] + 0.5)
    if ylim is None:
        pad = 0.06 * (yl[1] - yl[0])
        yl = (yl[0] - pad, yl[1] + pad)
    if equal_aspect:  # same units per pixel on both axes, centred
        scale = max((xl[1] - xl[0]) / pw, (yl[1] - yl[0]) / ph)
        cx, cy = sum(xl) / 2, sum(yl) / 2
        xl = (cx - scale * pw / 2, cx + scale * pw / 2)
        yl = (cy - scale * ph / 2, cy + scale * ph / 2)

    def to_px(x: NDArray, y: NDArray) -> NDArray[np.int32]:
        u = px + (x - xl[0]) / (xl[1] - xl[0]) * pw
        v = py + ph - (y - yl[0]) / (yl[1] - yl[0]) * ph
        return np.stack([u, v], -1).round().astype(np.int32)

    for t in nice_ticks(*yl):
        (_, v), = to_px(np.array([xl[0]]), np.array([t]))
        cv2.line(img, (px, int(v)), (px + pw, int(v)), GRID, 1)
        text(img, _fmt(t), (px - 4, int(v) + 4), 0.35, anchor="right")
    for t in nice_ticks(*xl):
        (u, _), = to_px(np.array([t]), np.array([yl[0]]))
        cv2.line(img, (int(u), py), (int(u), py + ph), GRID, 1)
        text(img, _fmt(t), (int(u), py + ph + 13), 0.35, anchor="centre")
    cv2.rectangle(img, (px, py), (px + pw, py + ph), FG, 1)
    if xlabel:
        text(img, xlabel, (px + pw // 2, y0 + h - 4), 0.38, anchor="centre")
    if ylabel:
        text(img, ylabel, (x0 + 2, py - 6), 0.35)
    sub = img[py:py + ph + 1, px:px + pw + 1]
    for s, x, y in zip(series, xs, ys, strict=True):
        ok = np.isfinite(x) & np.isfinite(y)
        pts = to_px(x, y) - np.array([px, py], np.int32)
        # split the polyline at gaps (NaN)
        runs = np.split(np.arange(len(x)), np.flatnonzero(~ok))
        for run in runs:
            run = run[ok[run]]
            if len(run) >= 2 and not s.marker:
                cv2.polylines(sub, [pts[run]], False, s.colour, s.thickness, cv2.LINE_AA)
            if s.marker or len(run) == 1:
                for p in pts[run]:
                    cv2.circle(sub, (int(p[0]), int(p[1])), s.marker_px, s.colour, -1,
                               cv2.LINE_AA)
    if legend:
        yy = py + 14
        for s in series:
            if s.label:
                cv2.line(img, (px + 6, yy - 4), (px + 22, yy - 4), s.colour, 2)
                text(img, s.label, (px + 26, yy), 0.35)
                yy += 13


def fit(img: NDArray[np.uint8], width_px: int) -> NDArray[np.uint8]:
    """Scale an image to a width (nearest-neighbour when enlarging by an integer factor)."""
    h, w = img.shape[:2]
    if w == width_px:
        return img
    interp = cv2.INTER_NEAREST if width_px % w == 0 else cv2.INTER_AREA
    # cv2's stubs return a generic Mat; resizing a uint8 image gives a uint8 image
    return cast(NDArray[np.uint8],
                cv2.resize(img, (width_px, round(h * width_px / w)), interpolation=interp))


def with_caption(img: NDArray[np.uint8], caption: str, height_px: int = 22) -> NDArray[np.uint8]:
    """The image with a caption strip above it."""
    strip = canvas(height_px, img.shape[1])
    text(strip, caption, (6, height_px - 7), 0.45)
    return np.vstack([strip, img])


def hstack(images: Sequence[NDArray[np.uint8]], gap_px: int = 6) -> NDArray[np.uint8]:
    """Side by side, top-aligned, padded with white."""
    h = max(i.shape[0] for i in images)
    parts = []
    for k, i in enumerate(images):
        if k:
            parts.append(canvas(h, gap_px))
        pad = canvas(h - i.shape[0], i.shape[1]) if i.shape[0] < h else None
        parts.append(i if pad is None else np.vstack([i, pad]))
    return np.hstack(parts)


def vstack(images: Sequence[NDArray[np.uint8]], gap_px: int = 6) -> NDArray[np.uint8]:
    """One above the other, left-aligned, padded with white: `hstack` of the transposed."""
    out = hstack([i.swapaxes(0, 1) for i in images], gap_px)
    return np.ascontiguousarray(out.swapaxes(0, 1))


def placeholder(width_px: int, height_px: int, message: str) -> NDArray[np.uint8]:
    img = canvas(height_px, width_px, (240, 240, 240))
    text(img, message, (width_px // 2, height_px // 2), 0.5, (90, 90, 90), anchor="centre")
    return img

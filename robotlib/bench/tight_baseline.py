"""The tight OpenCV baseline of the vision benchmark: markers from ``cv2.inRange`` and
``cv2.connectedComponentsWithStats`` with no colour conversion and no per-blob Python.

What a careful OpenCV programmer would write for the same job, given the pipeline's windows:
`TightBaselineFinder` (its docstring says how), with its colour boxes fitted in the camera's
own YUV (`fit_yuv_thresholds`). The markers are those `vision.markers.find_markers` chooses
among `vision.blobs.component_blobs` of the same masks (to float rounding:
``tests/test_bench_vision.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from robotlib.pipeline.marker_step import MarkerRules
from vision.frame import YUV422Frame
from vision.markers import (
    AMBIGUOUS,
    JOINTS,
    MARKER_COLOURS,
    MISSING,
    OK,
    Marker,
    Markers,
    touching_joints,
)

#: (lo, hi) per joint: uint8 (Y, U, V) boxes of its marker colour.
YUVThresholds = dict[str, tuple[NDArray[np.uint8], NDArray[np.uint8]]]

#: Where each (Y, U, V) box is cut, percent of the training pixels below (and above) it. Chosen
#: on the bench's first 40 frames of the hline and the circle (seed 0), in the baseline's
#: favour: at 1 (the old baseline's boxes) its marker centres were 0.150 px from the truth
#: (median) against the pipeline's 0.137, at 0.5 0.131 with every marker found, at 0.2 skin
#: passes for yellow (precision 0.41) and 20 of 240 markers are lost.
BOX_PERCENTILE = 0.5

DOES = ("no colour conversion: cv2.inRange twice per colour on the YUYV macropixels (even and "
        "odd pixels, boxes fitted in the camera's YUV) and cv2.merge, in the pipeline's window "
        "of each colour (where it classified the frame whole: cv2.split, cv2.LUT of every "
        "colour's ranges per plane, bitwise_and, cv2.merge, each colour cropped to its bounding "
        "rectangle); cv2.connectedComponentsWithStats per colour; the largest component's "
        "cv2.moments when it alone can be the marker, else every component's moments by "
        "np.bincount and the marker rules on arrays (no per-blob Python loop); the pipeline's "
        "perspective stick-figure step")


def yuv_pixels(data: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """(H, W, 3) Y, U, V of every pixel of a YUYV frame (each pair's chroma on both pixels)."""
    out = np.empty(data.shape[:2] + (3,), np.uint8)
    out[..., 0] = data[..., 0]
    for k, parity in ((1, 0), (2, 1)):  # U at even columns, V at odd
        c = data[:, parity::2, 1]
        out[:, 0::2, k] = c
        out[:, 1::2, k] = c
    return out


def percentile_boxes(frames: Sequence[YUV422Frame], labels: Sequence[np.ndarray],
                     class_names: Sequence[str], pixels: Callable[[NDArray[np.uint8]],
                                                                  NDArray[np.uint8]],
                     percentile: float) -> YUVThresholds:
    """Per joint, the box of its marker colour's labelled pixels (``pixels`` of each frame's
    data, (H, W, 3)) from the ``percentile`` to the ``100 - percentile`` percentile, widened to
    whole values: the thresholds a person fits from calibration images."""
    out: YUVThresholds = {}
    for joint in JOINTS:
        c = list(class_names).index(MARKER_COLOURS[joint])
        px = np.concatenate([pixels(f.data)[lab == c] for f, lab in
                             zip(frames, labels, strict=True)])
        if px.size == 0:
            raise ValueError(f"no {MARKER_COLOURS[joint]} pixel in the training frames")
        lo = np.percentile(px, percentile, axis=0)
        hi = np.percentile(px, 100 - percentile, axis=0)
        out[joint] = (np.floor(lo).astype(np.uint8), np.ceil(hi).astype(np.uint8))
    return out


def fit_yuv_thresholds(frames: Sequence[YUV422Frame], labels: Sequence[np.ndarray],
                       class_names: Sequence[str]) -> YUVThresholds:
    """Per joint, the (Y, U, V) box of its marker colour's labelled pixels from the
    ``BOX_PERCENTILE`` to the ``100 - BOX_PERCENTILE`` percentile."""
    return percentile_boxes(frames, labels, class_names, yuv_pixels, BOX_PERCENTILE)


def _aspect(m00: NDArray[Any], m10: NDArray[Any], m01: NDArray[Any], m20: NDArray[Any],
            m11: NDArray[Any], m02: NDArray[Any]) -> NDArray[np.float64]:
    """minor/major axis of the equal-moment ellipses of regions with these raw moments, as
    `vision.blobs.ellipse_from_moments` computes them."""
    cx, cy = m10 / m00, m01 / m00
    cuu = (m20 - m10 * cx) / m00 + 1.0 / 12.0
    cvv = (m02 - m01 * cy) / m00 + 1.0 / 12.0
    cuv = (m11 - m10 * cy) / m00
    root = np.hypot(0.5 * (cuu - cvv), cuv)
    mean = 0.5 * (cuu + cvv)
    return np.asarray(np.sqrt(np.maximum(mean - root, 0.0)) / np.sqrt(mean + root))


def _scalar_aspect(m00: float, mu20: float, mu11: float, mu02: float) -> float:
    """`_aspect` of one region from its central moments (math, not numpy: one call's cost)."""
    cuu, cvv, cuv = mu20 / m00 + 1.0 / 12.0, mu02 / m00 + 1.0 / 12.0, mu11 / m00
    root, mean = math.hypot(0.5 * (cuu - cvv), cuv), 0.5 * (cuu + cvv)
    return math.sqrt(max(mean - root, 0.0)) / math.sqrt(mean + root)


def joint_marker(mask: NDArray[np.uint8], x_off: int, y_off: int, rules: MarkerRules
                 ) -> tuple[Marker | None, str]:
    """One colour's marker in its mask (nonzero inside the box), whose top-left pixel is
    (``x_off``, ``y_off``) of the frame, by the rules of `vision.markers`, and its status.

    The largest component is the marker when it is round enough and the second largest is
    below the ambiguity ratio (then no other component can matter): one ``cv2.moments`` of its
    label mask. Otherwise every component's moments, by ``np.bincount``, decide."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8,
                                                           ltype=cv2.CV_32S)
    if n <= 1:
        return None, MISSING
    area = stats[1:, cv2.CC_STAT_AREA]
    order = np.argsort(-area, kind="stable") if n > 2 else np.zeros(1, np.int64)
    first = int(order[0])  # the largest; label order among equals, as component_blobs
    largest = int(area[first])
    if largest < rules.min_area_px:
        return None, MISSING
    second = int(area[order[1]]) if n > 2 else 0
    if second < rules.min_area_px or second < rules.ambiguity_ratio * largest:
        x0, y0, w, h = (int(v) for v in stats[first + 1, :4])
        m = cv2.moments((labels[y0:y0 + h, x0:x0 + w] == first + 1).view(np.uint8),
                        binaryImage=True)
        if _scalar_aspect(m["m00"], m["mu20"], m["mu11"], m["mu02"]) >= rules.min_aspect:
            return Marker((m["m10"] / m["m00"] + x0 + x_off, m["m01"] / m["m00"] + y0 + y_off),
                          float(m["m00"])), OK
    # every component's raw moments about the mask's corner
    flat = labels.reshape(-1)
    at = np.flatnonzero(flat)
    lab = flat[at]
    ys, xs = np.divmod(at, labels.shape[1])
    xs_f, ys_f = xs.astype(np.float64), ys.astype(np.float64)
    m10 = np.bincount(lab, xs_f, n)[1:]
    m01 = np.bincount(lab, ys_f, n)[1:]
    m00 = area.astype(np.float64)
    aspect = _aspect(m00, m10, m01, np.bincount(lab, xs_f * xs_f, n)[1:],
                     np.bincount(lab, xs_f * ys_f, n)[1:], np.bincount(lab, ys_f * ys_f, n)[1:])
    plausible = order[(area[order] >= rules.min_area_px) & (aspect[order] >= rules.min_aspect)]
    if plausible.size == 0:
        return None, MISSING
    if plausible.size > 1 and area[plausible[1]] >= rules.ambiguity_ratio * area[plausible[0]]:
        return None, AMBIGUOUS
    k = int(plausible[0])
    return Marker((float(m10[k] / m00[k]) + x_off, float(m01[k] / m00[k]) + y_off),
                  float(area[k])), OK


class TightBaselineFinder:
    """The tight baseline (below), in the windows it is given.

    - **No conversion.** The camera's frame is YUYV (`vision.frame`): seen as a half-width
      four-channel image, each macropixel is ``(Y0, U, Y1, V)``, so one ``inRange`` with the box
      ``(Y, U, *, V)`` tests the even pixels and one with ``(*, U, Y, V)`` the odd ones, and
      ``cv2.merge`` interleaves the two masks into the window's. The boxes are fitted in the
      camera's own YUV (`fit_yuv_thresholds`), where the colour table classifies too.
    - **Per colour, its window** (the pipeline's, frame by frame). Where the pipeline classified
      the frame whole, all three colours at once: the four planes of the macropixels
      (``cv2.split``), each through a 256-entry table of which colours' ranges a value is in
      (``cv2.LUT``), ANDed and interleaved, then each colour's bit, cropped to its bounding
      rectangle (four-channel ``inRange`` over a whole frame is several times slower).
    - **Moments without per-blob Python**: one ``connectedComponentsWithStats`` per colour; the
      largest component is the marker when it is round and the second is below the ambiguity ratio
      (one ``cv2.moments`` of its label mask, the usual case); otherwise every component's raw
      moments by ``np.bincount`` over its labelled pixels, the equal-moment ellipses' aspects (as
      `vision.blobs.ellipse_from_moments`) and the marker rules of `vision.markers` (area,
      roundness, ambiguity) on arrays. No Blob is made, no loop runs per component.
    """

    def __init__(self, thresholds: YUVThresholds, colour_index: dict[str, int],
                 rules: MarkerRules | None = None) -> None:
        self.colours = [colour_index[j] for j in JOINTS]
        self.rules = MarkerRules() if rules is None else rules
        self.boxes: list[tuple[tuple[int, int, int, int], tuple[int, int, int, int],
                               tuple[int, int, int, int], tuple[int, int, int, int]]] = []
        self.thresholds = [thresholds[j] for j in JOINTS]
        # whole frames: per channel, a table of which colours' ranges each value is in (bit k:
        # colour k), so that one pass over each plane tests all three colours
        values = np.arange(256)
        self.luts = [np.zeros(256, np.uint8) for _ in range(3)]  # Y, U, V
        for k, (lo, hi) in enumerate(self.thresholds):
            for ch in range(3):
                inside = (values >= lo[ch]) & (values <= hi[ch])
                self.luts[ch][inside] |= np.uint8(1 << k)
        for lo, hi in self.thresholds:
            (yl, ul, vl), (yh, uh, vh) = (int(x) for x in lo), (int(x) for x in hi)
            self.boxes.append(((yl, ul, 0, vl), (yh, uh, 255, vh),  # even pixels: Y0
                               (0, ul, yl, vl), (255, uh, yh, vh)))  # odd pixels: Y1

    def _mask(self, data: NDArray[np.uint8], k: int, x0: int, x1: int) -> NDArray[np.uint8]:
        """Colour ``k``'s mask of the rows of ``data`` and its columns x0..x1-1 (x0 even)."""
        macro = data[:, x0:x1 + (x1 - x0) % 2].reshape(data.shape[0], -1, 4)
        even_lo, even_hi, odd_lo, odd_hi = self.boxes[k]
        both = cv2.merge([cv2.inRange(macro, even_lo, even_hi),
                          cv2.inRange(macro, odd_lo, odd_hi)])
        return np.asarray(both, dtype=np.uint8).reshape(data.shape[0], -1)

    def colour_bits(self, data: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """The whole frame, bit k set where a pixel is inside colour k's box: the four planes
        of the macropixels (``cv2.split``), each through its table (``cv2.LUT``), ANDed, and
        the even and odd pixels interleaved (``cv2.merge``)."""
        y0, u, y1, v = cv2.split(data.reshape(data.shape[0], -1, 4))
        lut_y, lut_u, lut_v = self.luts
        chroma = cv2.bitwise_and(cv2.LUT(u, lut_u), cv2.LUT(v, lut_v))
        both = cv2.merge([cv2.bitwise_and(cv2.LUT(y0, lut_y), chroma),
                          cv2.bitwise_and(cv2.LUT(y1, lut_y), chroma)])
        return np.asarray(both, dtype=np.uint8).reshape(data.shape[0], -1)

    def masks(self, data: NDArray[np.uint8]) -> list[NDArray[np.uint8]]:
        """The whole frame's mask (nonzero inside the box) of each joint's colour."""
        bits = self.colour_bits(data)
        return [bits & np.uint8(1 << k) for k in range(len(JOINTS))]

    def window_mask(self, data: NDArray[np.uint8], k: int,
                    window: tuple[int, int, int, int]) -> NDArray[np.uint8]:
        """Colour ``k``'s mask (255 inside its box) of a window (x0, y0, x1, y1) of a frame."""
        x0, y0, x1, y1 = window
        ax0 = x0 - x0 % 2  # the macropixel of the window's first column
        return self._mask(data[y0:y1], k, ax0, x1)[:, x0 - ax0:x1 - ax0]

    def markers(self, data: NDArray[np.uint8],
                windows: Sequence[tuple[int, int, int, int]] = ()) -> Markers:
        found: dict[str, Marker | None] = {}
        status: list[str] = []
        whole_masks: list[NDArray[np.uint8]] | None = None
        for k, joint in enumerate(JOINTS):
            if windows:
                x0, y0, x1, y1 = windows[k]
                if x1 <= x0 or y1 <= y0:
                    found[joint] = None
                    status.append(MISSING)
                    continue
                mk, st = joint_marker(self.window_mask(data, k, windows[k]), x0, y0,
                                      self.rules)
            else:
                if whole_masks is None:
                    whole_masks = self.masks(data)
                whole = whole_masks[k]
                bx, by, bw, bh = cv2.boundingRect(whole)
                mk, st = ((None, MISSING) if bw == 0 or bh == 0 else
                          joint_marker(whole[by:by + bh, bx:bx + bw], bx, by, self.rules))
            found[joint] = mk
            status.append(st)
        return Markers(found["shoulder"], found["elbow"], found["wrist"],
                       (status[0], status[1], status[2]), touching_joints(found))

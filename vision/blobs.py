"""Blobs: 8-connected components of one colour class, each approximated by an ellipse.

Thesis §4.3, Fig. 4.6; DESIGN.md §6. The product's vision chain labels components by runs
(`vision.lookup`, through `robotlib.pipeline.marker_step.MarkerFinder`) and makes each a `Blob` by
`blob_of_component`. OpenCV's components (`find_blobs`, `component_blobs`) give the same blobs
from a class image: they are kept only as the chain's test oracle (tests/blob_oracle.py) and the
benchmark's baselines (`robotlib.bench.vision`). The ellipse has the component's second central
moments: with covariance eigenvalues l1 >= l2, ``major_axis_px = 4*sqrt(l1)`` and
``minor_axis_px = 4*sqrt(l2)`` are full axis lengths. Pixel (column i, row j) is centred at
(u, v) = (i, j) (`vision.camera`); ``orientation_rad`` is the major axis's angle from +u,
counter-clockwise on the screen (the thesis's ``atan2(-dv, du)``), in (-pi/2, pi/2].
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput


@dataclass(frozen=True)
class Blob:
    """One connected region of one colour class."""

    colour: int  # class index in the colour table
    centre_px: tuple[float, float]  # (u, v), sub-pixel centroid
    area_px: int  # pixel count
    orientation_rad: float  # major axis vs +u, counter-clockwise on screen, (-pi/2, pi/2]
    major_axis_px: float  # full length 2a of the equal-moment ellipse
    minor_axis_px: float  # full length 2b
    bbox_px: tuple[int, int, int, int]  # (u0, v0, width, height), inclusive of u0, v0

    @property
    def aspect(self) -> float:
        """minor / major axis in (0, 1]; 1 for a disc."""
        return self.minor_axis_px / self.major_axis_px if self.major_axis_px > 0 else 1.0


def _check_classes(classes: NDArray) -> NDArray[np.uint8]:
    if not isinstance(classes, np.ndarray):
        raise BadInput(f"a class image is a numpy array, got {type(classes).__name__}")
    if classes.dtype != np.uint8 or classes.ndim != 2 or 0 in classes.shape:
        raise BadInput(f"a class image is (H, W) uint8, got {classes.dtype} {classes.shape}")
    return classes


def ellipse_from_mask(mask: NDArray[np.uint8]) -> tuple[float, float, float, float, float, int]:
    """(u, v, orientation_rad, major_px, minor_px, area) of the nonzero pixels of a 2-D mask."""
    m = cv2.moments(mask, binaryImage=True)
    return ellipse_from_moments(m["m00"], m["m10"], m["m01"], m["mu20"], m["mu11"], m["mu02"])


def central_moments(m00: float, m10: float, m01: float, m20: float, m11: float, m02: float
                    ) -> tuple[float, float, float]:
    """(mu20, mu11, mu02) from raw moments, computed as ``cv2.moments`` does (the same
    operations in the same order, so the same numbers)."""
    inv_m00 = 1.0 / m00
    cx = m10 * inv_m00
    cy = m01 * inv_m00
    return m20 - m10 * cx, m11 - m10 * cy, m02 - m01 * cy


def ellipse_from_moments(m00: float, m10: float, m01: float, mu20: float, mu11: float,
                         mu02: float) -> tuple[float, float, float, float, float, int]:
    """(u, v, orientation_rad, major_px, minor_px, area) from a region's moments; u,
    v about the moments' origin.

    The ellipse comes from the component's second central moments (computed only inside its
    bounding box): with covariance eigenvalues l1 >= l2, the ellipse of the same second moments has
    semi-axes 2*sqrt(l1) and 2*sqrt(l2), so ``major_axis_px = 4*sqrt(l1)`` and ``minor_axis_px =
    4*sqrt(l2)`` are full axis lengths. A filled ellipse of axes (2a, 2b) gives back (2a, 2b).
    """
    area = m00
    if area <= 0:
        raise BadInput("an ellipse needs at least one pixel")
    u = m10 / area
    v = m01 / area
    cuu = mu20 / area + 1.0 / 12.0  # + the variance of a unit pixel: exact for areas
    cvv = mu02 / area + 1.0 / 12.0
    cuv = mu11 / area
    half_diff = 0.5 * (cuu - cvv)
    root = np.hypot(half_diff, cuv)
    mean = 0.5 * (cuu + cvv)
    l1, l2 = mean + root, max(mean - root, 0.0)
    # major-axis angle in image coordinates (v down), then flip to counter-clockwise on screen
    theta_img = 0.5 * np.arctan2(2.0 * cuv, cuu - cvv)
    orient = -theta_img
    if orient <= -np.pi / 2:
        orient += np.pi
    elif orient > np.pi / 2:
        orient -= np.pi
    # math.sqrt rounds exactly as np.sqrt does (IEEE), for a fraction of the call's cost
    return float(u), float(v), float(orient), 4.0 * math.sqrt(l1), 4.0 * math.sqrt(l2), int(area)


def blob_of_component(row: Sequence[int], colour: int) -> Blob:
    """A component of `vision.lookup` (a row of ``find_in_windows`` or ``label_frame``: window,
    area, bounding box, raw moments about its corner) as a blob, with the numbers
    `component_blobs` gives for the same component (the same moments, the same arithmetic)."""
    _, n, u0, v0, w, h, m10, m01, m20, m11, m02, _ = row
    mu20, mu11, mu02 = central_moments(float(n), float(m10), float(m01), float(m20),
                                       float(m11), float(m02))
    u, v, orient, major, minor, area = ellipse_from_moments(float(n), float(m10), float(m01),
                                                            mu20, mu11, mu02)
    return Blob(colour, (u + u0, v + v0), area, orient, major, minor, (u0, v0, w, h))


def component_blobs(labels: NDArray, stats: NDArray, n: int, colour: int,
                    min_area: int, x_off: int, y_off: int) -> list[Blob]:
    """The blobs of one labelled mask (``cv2.connectedComponentsWithStats``'s output for a crop
    whose top-left pixel is (``x_off``, ``y_off``) of the frame): components of at least
    ``min_area`` pixels, by decreasing area, label order among equals."""
    if n <= 1:
        return []
    areas = stats[1:n, cv2.CC_STAT_AREA]
    keep = np.flatnonzero(areas >= min_area)
    out = []
    for k in keep[np.argsort(-areas[keep], kind="stable")] + 1:
        x0, y0, w, h = (int(s) for s in stats[k, :4])
        roi = (labels[y0 : y0 + h, x0 : x0 + w] == k).view(np.uint8)
        u, v, orient, major, minor, area = ellipse_from_mask(roi)
        x0, y0 = x0 + x_off, y0 + y_off
        out.append(Blob(colour, (u + x0, v + y0), area, orient, major, minor, (x0, y0, w, h)))
    return out


def find_blobs(
    classes: NDArray[np.uint8],
    min_area: int = 4,
    colours: Iterable[int] | None = None,
    boxes: NDArray[np.int64] | None = None,
) -> list[Blob]:
    """Blobs of each colour class, 8-connected, with at least ``min_area`` pixels.

    Parameters
    ----------
    classes : ndarray (H, W) uint8
        A class image from `ColourTable.classify`.
    min_area : int
        Minimum pixel count of a blob.
    colours : iterable of int, optional
        The classes to look at (default: every class present except 0, "none"). Asking only
        for the marker classes is what keeps the pipeline fast.
    boxes : ndarray (n_classes, 4) int, optional
        Each class's bounding box ``u0, v0, w, h`` in ``classes`` if known
        (`vision.lookup.classify_full_boxes`), to save finding it.

    Returns
    -------
    list of Blob
        Sorted by colour, then by decreasing area.
    """
    classes = _check_classes(classes)
    if int(min_area) != min_area or min_area < 1:
        raise BadInput(f"min_area must be a positive integer, got {min_area}")
    if colours is None:
        present = np.flatnonzero(np.bincount(classes.reshape(-1), minlength=256))
        colours = [int(c) for c in present if c != 0]
    blobs: list[Blob] = []
    for c in colours:
        c = int(c)
        if not 0 <= c <= 255:
            raise BadInput(f"colour class index must be in 0..255, got {c}")
        # label only the bounding box of this colour's pixels: markers are compact, so this is
        # usually a small window of the frame
        if boxes is not None and c < len(boxes):
            bx, by, bw, bh = (int(v) for v in boxes[c])
            if bw == 0 or bh == 0:
                continue
            crop = (classes[by : by + bh, bx : bx + bw] == c).view(np.uint8)
        else:
            mask = (classes == c).view(np.uint8)
            bx, by, bw, bh = cv2.boundingRect(mask)
            if bw == 0 or bh == 0:
                continue
            crop = mask[by : by + bh, bx : bx + bw]
        n, labels, stats, _ = cv2.connectedComponentsWithStats(crop, connectivity=8,
                                                               ltype=cv2.CV_32S)
        blobs.extend(component_blobs(labels, stats, n, c, min_area, bx, by))
    return blobs

"""The labeler: label masks from a few seed clicks, and colour-table training sets from masks.

Thesis §4.3 (Cerberus's labeler trained the colour table). A user marks a few seed points on an
image, each with a colour class; `seed_mask` flood-fills each seed into a region of that class
(its docstring has the rule); pixels no seed reaches stay 0 ("none"). The mask is a PNG holding
one class index per pixel (`vision.labels.save_mask`). Images are read as YUV422 frames
(`read_image`: raw ``.yuv`` with its size, RGB PNG/JPEG, or YUV stored in a PNG's R, G, B as
the Aibo frames of the shared data); colour classes come from a JSON file (`load_classes`),
the default the thesis's six plus none.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from vision.colour_table import ColourClass
from vision.frame import YUV422Frame, yuv444_to_frame
from vision.labels import (  # noqa: F401 (re-exported: the labeler's public API)
    class_counts,
    classes_from_json,
    classes_to_json,
    load_classes,
    load_training_set,
    read_image,
)

DEFAULT_TOLERANCE = 12  # YUV code values


@dataclass(frozen=True)
class Seed:
    """A labelled seed point: pixel column ``x``, row ``y`` and the class name."""

    x: int
    y: int
    cls: str


def parse_seed(text: str) -> Seed:
    """``"x,y,class"`` -> Seed; BadInput for anything else."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 3 or not parts[2]:
        raise BadInput(f"a seed is x,y,class (e.g. 40,120,green), got {text!r}")
    try:
        x, y = int(parts[0]), int(parts[1])
    except ValueError:
        raise BadInput(f"a seed's x and y are integer pixels, got {text!r}") from None
    return Seed(x, y, parts[2])


def seed_mask(frame: YUV422Frame, seeds: Sequence[Seed], classes: Sequence[ColourClass],
              tolerance: int = DEFAULT_TOLERANCE) -> NDArray[np.uint8]:
    """The label mask (H, W) uint8 grown from ``seeds``.

    Each seed is flood-filled (``cv2.floodFill``, 8-connected, fixed
    range: a pixel joins when each of its Y, U, V differs from the seed's by at most ``tolerance``)
    into a region of that class. Pixels no seed reaches stay 0 ("none", unlabelled). Later seeds
    overwrite earlier ones where regions overlap. The mask is a PNG holding one class index per
    pixel (`vision.labels.save_mask`).
    """
    if not 0 <= tolerance <= 255:
        raise BadInput(f"tolerance must be in 0..255 YUV code values, got {tolerance}")
    names = [c.name for c in classes]
    yuv = np.ascontiguousarray(frame.to_yuv444())
    h, w = frame.shape
    mask = np.zeros((h, w), np.uint8)
    for s in seeds:
        if s.cls not in names:
            raise BadInput(f"seed {s.x},{s.y}: unknown class {s.cls!r}; the classes are "
                           f"{', '.join(names)}")
        if not (0 <= s.x < w and 0 <= s.y < h):
            raise BadInput(f"seed {s.x},{s.y} is outside the {w}x{h} image")
        fill = np.zeros((h + 2, w + 2), np.uint8)
        tol = (tolerance,) * 3
        cv2.floodFill(yuv.copy(), fill, (s.x, s.y), (0, 0, 0), tol, tol,
                      8 | cv2.FLOODFILL_FIXED_RANGE | cv2.FLOODFILL_MASK_ONLY | (1 << 8))
        mask[fill[1:-1, 1:-1] > 0] = names.index(s.cls)
    return mask


def colourise(mask: NDArray[np.uint8], classes: Sequence[ColourClass]) -> NDArray[np.uint8]:
    """Class-index image -> RGB of the classes' display colours."""
    palette = np.array([c.display_rgb for c in classes], np.uint8)
    if mask.max(initial=0) >= len(palette):
        raise BadInput(f"mask holds class {mask.max()} but there are {len(palette)} classes")
    return palette[mask]


__all__ = ["DEFAULT_TOLERANCE", "Seed", "class_counts", "classes_from_json", "classes_to_json",
           "colourise", "load_classes", "load_training_set", "parse_seed", "read_image",
           "seed_mask", "yuv444_to_frame"]

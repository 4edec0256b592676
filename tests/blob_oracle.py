"""The OpenCV route to blobs, kept as the test oracle of the vision chain
(`robotlib.pipeline.marker_step.MarkerFinder`), which the product no longer runs: the class image
(one colour-table lookup per pixel), then OpenCV's 8-connected components of each colour with
their equal-moment ellipses (`vision.blobs.find_blobs`). The benchmark's baselines
(`robotlib.bench.vision`) use the same components (`vision.blobs.component_blobs`).

    classes, boxes = classify_with_boxes(frame, table)
    found = blobs(classes, colours, boxes=boxes)
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from robotlib.pipeline.marker_step import MIN_AREA_PX
from vision.blobs import Blob, find_blobs
from vision.colour_table import ColourTable
from vision.frame import YUV422Frame
from vision.lookup import classify_full_boxes


def classify_with_boxes(frame: YUV422Frame, table: ColourTable
                        ) -> tuple[NDArray[np.uint8], NDArray[np.int64]]:
    """The class image and each class's bounding box ``u0, v0, w, h``."""
    return classify_full_boxes(frame.data, table.lut, table.bits, len(table.classes))


def blobs(classes: NDArray[np.uint8], colours: Iterable[int] | None = None,
          min_area_px: int = MIN_AREA_PX, boxes: NDArray[np.int64] | None = None
          ) -> tuple[Blob, ...]:
    """The blobs of ``colours`` (class indices; None: every class but "none"), by colour, then
    by decreasing area; ``boxes``: each class's bounding box, when known."""
    return tuple(find_blobs(classes, min_area=min_area_px, colours=colours, boxes=boxes))

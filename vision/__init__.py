"""Perception: camera frames (YUV422), the GRNN colour table, blobs, markers and the stick figure.

`vision` depends on nothing else of this project but the base layer (`robotlib.common`, whose
errors it raises: import them from there); `robotlib` and `station` build on it. It holds
the algorithms, one per module; the main job wires them into steps in `robotlib.pipeline`
(DESIGN.md §3, §6): YUV422Frame -> ColourTable.classify -> find_blobs -> find_markers ->
StickFigureEstimator.estimate (OrthographicEstimator or PerspectiveEstimator) -> StickFigure.
Between whole frames `vision.tracking` finds the markers in windows around the last ones, with
the compiled lookups and labelling of `vision.lookup`, and the same answer.
"""

from vision.blobs import Blob, find_blobs
from vision.camera import Camera
from vision.colour_table import DEFAULT_CLASSES, ColourClass, ColourTable
from vision.estimate import StickFigureEstimator
from vision.frame import RESOLUTIONS, YUV422Frame, add_sensor_noise, rgb_to_frame
from vision.markers import Marker, Markers, find_markers, marker_colour_index
from vision.orthographic import OrthographicEstimator
from vision.perspective import PerspectiveEstimator
from vision.stick_figure import StickFigure

__all__ = [
    "DEFAULT_CLASSES",
    "RESOLUTIONS",
    "Blob",
    "Camera",
    "ColourClass",
    "ColourTable",
    "Marker",
    "Markers",
    "OrthographicEstimator",
    "PerspectiveEstimator",
    "StickFigure",
    "StickFigureEstimator",
    "YUV422Frame",
    "add_sensor_noise",
    "find_blobs",
    "find_markers",
    "marker_colour_index",
    "rgb_to_frame",
]

"""Perception: camera frames (YUV422), the GRNN colour table, blobs, markers and the stick figure.

`vision` depends on nothing else of this project; `robotlib` and `station` build on it.
Pipeline (DESIGN.md §3, §6): YUV422Frame -> ColourTable.classify -> find_blobs -> find_markers
-> StickFigureEstimator.estimate -> StickFigure.
"""

from vision.blobs import Blob, find_blobs
from vision.camera import Camera
from vision.colour_table import DEFAULT_CLASSES, ColourClass, ColourTable
from vision.errors import BadInput
from vision.estimate import StickFigureEstimator
from vision.frame import RESOLUTIONS, YUV422Frame, add_sensor_noise, rgb_to_frame
from vision.markers import Marker, Markers, bridge_gaps, find_markers, marker_colour_index
from vision.stick_figure import StickFigure

__all__ = [
    "DEFAULT_CLASSES",
    "RESOLUTIONS",
    "BadInput",
    "Blob",
    "Camera",
    "ColourClass",
    "ColourTable",
    "Marker",
    "Markers",
    "StickFigure",
    "StickFigureEstimator",
    "YUV422Frame",
    "add_sensor_noise",
    "bridge_gaps",
    "find_blobs",
    "find_markers",
    "marker_colour_index",
    "rgb_to_frame",
]

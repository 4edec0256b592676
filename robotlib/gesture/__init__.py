"""Imitating the goal: the path and figure levels of DESIGN.md §14.

From a demonstrator's hand path (the wrist relative to the shoulder, body frame, metres):
`find_drawing` finds the drawing part (the rise from rest, pauses and the return removed);
`fit_plane` fits the drawing plane to it (`DrawingPlane.project` / `lift` map to (u, v) and
back); `recognise_path` / `recognise_strokes` recognise a drawing geometrically (line, circle,
triangle, square, cross, wave or other) and give the clean figure to draw; `place_in_region`
scales and centres strokes in a region of a robot's board; `read_gesture` does the first three
in order. `robotlib.gesture.evaluate` measures all this on UTD-MHAD clips and scripted figures.
"""

from robotlib.gesture.clean import clean_strokes, densify, ellipse_points
from robotlib.gesture.plane import DrawingPlane, fit_plane, frontal_plane, plane_with_normal
from robotlib.gesture.read import hand_path, pen_down_strokes, read_gesture
from robotlib.gesture.recognise import recognise_path, recognise_strokes
from robotlib.gesture.records import (
    DRAWING_CLASSES,
    KINDS,
    LINE_DIRECTIONS,
    TURN_DIRECTIONS,
    CrossFit,
    DrawingPart,
    EllipseFit,
    Figure,
    FigureName,
    FreeFit,
    Geometry,
    GestureReading,
    LineFit,
    PolygonFit,
    WaveFit,
)
from robotlib.gesture.retarget import Placement, Region, place_in_region
from robotlib.gesture.segment import find_drawing

__all__ = [
    "DRAWING_CLASSES",
    "KINDS",
    "LINE_DIRECTIONS",
    "TURN_DIRECTIONS",
    "CrossFit",
    "DrawingPart",
    "DrawingPlane",
    "EllipseFit",
    "Figure",
    "FigureName",
    "FreeFit",
    "Geometry",
    "GestureReading",
    "LineFit",
    "Placement",
    "PolygonFit",
    "Region",
    "WaveFit",
    "clean_strokes",
    "densify",
    "ellipse_points",
    "find_drawing",
    "fit_plane",
    "frontal_plane",
    "hand_path",
    "place_in_region",
    "plane_with_normal",
    "pen_down_strokes",
    "read_gesture",
    "recognise_path",
    "recognise_strokes",
]

"""The records of the goal-level imitation steps: fitted figures, the drawing part of a gesture,
and a figure's name (`FigureName`: kind and direction, and the older hline/vline/circle class).

All are frozen and plain. Board coordinates (u, v) are metres on the drawing plane, u to the
demonstrator's right and v up, as the demonstrator sees the figure (the robot, watching from
behind, sees the same); frames are indices into the hand path the step was given.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.gesture.plane import DrawingPlane

# the figure models (`robotlib.gesture.models`), and a free-form drawing that none explains
KINDS: tuple[str, ...] = ("line", "circle", "triangle", "square", "cross", "wave", "other")
LINE_DIRECTIONS: tuple[str, ...] = (
    "right", "up-right", "up", "up-left", "left", "down-left", "down", "down-right",
)  # 45° sectors counter-clockwise from "right", each centred on its direction
TURN_DIRECTIONS: tuple[str, ...] = ("cw", "ccw")  # as the demonstrator sees the figure
#: The classes of ``drawing.demo_class`` / ``robot_class`` in metrics.json, derived from a
#: recognised figure: a line within its 45° sector of horizontal or vertical, a circle, other.
DRAWING_CLASSES: tuple[str, ...] = ("hline", "vline", "circle", "other")
_LINE_CLASS = {"right": "hline", "left": "hline", "up": "vline", "down": "vline"}


def _frozen(a: ArrayLike, shape_tail: tuple[int, ...]) -> NDArray[np.float64]:
    out = np.array(a, dtype=float)
    if out.shape[out.ndim - len(shape_tail):] != shape_tail or not np.all(np.isfinite(out)):
        raise ValueError(f"expected finite (..., {shape_tail}) values, got shape {out.shape}")
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class LineFit:
    """A straight stroke from ``start_m`` to ``end_m`` (each (2,)), in the direction drawn."""

    start_m: NDArray[np.float64]
    end_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_m", _frozen(self.start_m, (2,)))
        object.__setattr__(self, "end_m", _frozen(self.end_m, (2,)))


@dataclass(frozen=True, eq=False)
class EllipseFit:
    """A closed round figure: an ellipse (a circle when both semi-axes are equal).

    Attributes
    ----------
    centre_m : (2,) centre.
    semi_axes_m : (2,) semi-axis lengths along the ellipse's own axes 0 and 1.
    angle_rad : direction of axis 0 from +u, counter-clockwise.
    start_rad : parameter angle (in the ellipse's own frame) where the demonstrator started.
    turn_rad : signed angle travelled about the centre (> 0 counter-clockwise); the clean
        figure goes once round, from the start, in this direction.
    """

    centre_m: NDArray[np.float64]
    semi_axes_m: NDArray[np.float64]
    angle_rad: float
    start_rad: float
    turn_rad: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre_m", _frozen(self.centre_m, (2,)))
        object.__setattr__(self, "semi_axes_m", _frozen(self.semi_axes_m, (2,)))


@dataclass(frozen=True, eq=False)
class PolygonFit:
    """A closed polygon: its corners (K, 2) in the order drawn, from the first corner drawn."""

    vertices_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices_m", _frozen(self.vertices_m, (2,)))


@dataclass(frozen=True, eq=False)
class CrossFit:
    """Two crossing straight strokes, each (2, 2) (start, end), in the order drawn."""

    first_m: NDArray[np.float64]
    second_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "first_m", _frozen(self.first_m, (2, 2)))
        object.__setattr__(self, "second_m", _frozen(self.second_m, (2, 2)))


@dataclass(frozen=True, eq=False)
class WaveFit:
    """A back-and-forth stroke: its turning points (M + 1, 2) along one axis, in order."""

    turns_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "turns_m", _frozen(self.turns_m, (2,)))

    @property
    def sweeps(self) -> int:
        return int(len(self.turns_m) - 1)


@dataclass(frozen=True, eq=False)
class FreeFit:
    """No figure explains the path: the path itself (N, 2), to be drawn as it was."""

    path_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "path_m", _frozen(self.path_m, (2,)))


Geometry = LineFit | EllipseFit | PolygonFit | CrossFit | WaveFit | FreeFit


@dataclass(frozen=True)
class FigureName:
    """What a figure is called: ``kind`` (one of `KINDS`) and, where it has one, ``direction``
    (left, up-left, cw, ...); what a label expects and what a run's metrics.json says it read.

    >>> FigureName.parse("circle cw").matches(FigureName("circle", "cw"))
    True
    >>> FigureName("line", "up").drawing_class, FigureName("line").label
    ('vline', 'line')
    """

    kind: str
    direction: str | None = None

    @classmethod
    def parse(cls, text: str) -> FigureName:
        """``"kind"`` or ``"kind direction"``."""
        parts = text.split()
        if not 1 <= len(parts) <= 2:
            raise BadInput(f"a figure is 'kind' or 'kind direction', got {text!r}")
        return cls(parts[0], parts[1] if len(parts) == 2 else None)

    @classmethod
    def of(cls, figure: Mapping[str, object] | None) -> FigureName | None:
        """The name of a figure in its metrics.json form (`Figure.as_dict`), or None."""
        if not isinstance(figure, Mapping) or not isinstance(figure.get("kind"), str):
            return None
        direction = figure.get("direction")
        return cls(str(figure["kind"]), direction if isinstance(direction, str) else None)

    @property
    def label(self) -> str:
        return self.kind if self.direction is None else f"{self.kind} {self.direction}"

    @property
    def drawing_class(self) -> str:
        """One of `DRAWING_CLASSES`: a line drawn right or left is ``hline``, up or down
        ``vline`` (a diagonal one, or one without a direction, ``other``); a circle ``circle``;
        every other figure ``other``."""
        if self.kind == "line":
            return _LINE_CLASS.get(self.direction or "", "other")
        return "circle" if self.kind == "circle" else "other"

    def matches(self, recognised: FigureName) -> bool:
        """The recognised figure is this one: the same kind, and the same direction if this one
        has a direction."""
        return recognised.kind == self.kind and (
            self.direction is None or recognised.direction == self.direction)


@dataclass(frozen=True, eq=False)
class Figure:
    """A recognised figure (DESIGN.md §8 ``drawing.demo_figure`` / ``robot_figure``).

    Attributes
    ----------
    kind : one of `KINDS`.
    direction : lines: one of `LINE_DIRECTIONS`; circles, triangles, squares: ``"cw"`` or
        ``"ccw"`` as the demonstrator sees it; None for crosses, waves and ``other``.
    corners : triangles 3, squares 4; None otherwise.
    segment : (first, last) index of the recognised part in the input (frames of a hand path,
        or points of the concatenated strokes).
    size_m : (w, h) width and height of the clean figure, metres.
    strokes : the clean figure to draw, as pen-down strokes, each (K_i, 2) board points in the
        order drawn (the pen is lifted between strokes).
    geometry : the fitted primitive the clean figure is made from.
    explained : fraction (0..1) of the recognised part's path length that the figure explains.
    cost_m : the figure's description length (unexplained path, uncovered figure and model
        complexity), metres of path; lower is better.
    """

    kind: str
    direction: str | None
    corners: int | None
    segment: tuple[int, int]
    size_m: tuple[float, float]
    strokes: tuple[NDArray[np.float64], ...]
    geometry: Geometry
    explained: float
    cost_m: float

    @property
    def name(self) -> FigureName:
        return FigureName(self.kind, self.direction)

    def as_dict(self) -> dict[str, object]:
        """The metrics.json form (DESIGN.md §8): kind, direction, corners, segment, size."""
        return {
            "kind": self.kind,
            "direction": self.direction,
            "corners": self.corners,
            "segment": [int(self.segment[0]), int(self.segment[1])],
            "size_m": [round(float(self.size_m[0]), 4), round(float(self.size_m[1]), 4)],
        }


@dataclass(frozen=True, eq=False)
class DrawingPart:
    """The drawing part of a gesture, found in a hand path (the rise, pauses, return removed).

    Attributes
    ----------
    first, last : first and last frame of the drawing part (inclusive).
    strokes : frame ranges (first, last) of the pen-down strokes inside it, in order (a
        cross's two strokes without the transition; a polygon's sides; a wave's sweeps).
    kind : the figure model that explained the part best during the search (``other`` if
        none did); `recognise` gives the final answer on the fitted plane.
    plane : the plane the search measured the path in.
    cost_m : the description length of the whole path under the chosen explanation, metres.
    approach_m, retreat_m : path length of the rise from rest and of the return, metres.
    span : where a closed figure or a single stroke starts and ends, in fractional frames,
        within first..last (``models.boundary_span``); None for the other open figures, whose
        ends are first and last.
    """

    first: int
    last: int
    strokes: tuple[tuple[int, int], ...]
    kind: str
    plane: DrawingPlane
    cost_m: float
    approach_m: float
    retreat_m: float
    span: tuple[float, float] | None = None


@dataclass(frozen=True, eq=False)
class GestureReading:
    """A hand path read at the path and figure levels (DESIGN.md §14).

    Attributes
    ----------
    part : the drawing part (frames).
    plane : the drawing plane fitted to the drawing part.
    path_uv_m : (last - first + 1, 2) the drawing part's hand path on that plane, frame by
        frame, its first and last point where the figure starts and ends (``part.span``).
    figure : the recognised figure, with its segment in frames of the whole path.
    """

    part: DrawingPart
    plane: DrawingPlane
    path_uv_m: NDArray[np.float64]
    figure: Figure

"""Read a demonstration at the path and figure levels: drawing part, plane, figure.

The steps of DESIGN.md §14 in order, each a pure function of the one before (`read_gesture`):

    hand path (N, 3) --find_drawing--> drawing part (first, last)
                     --fit_plane-----> drawing plane (fitted to the drawing part only)
                     --project-------> the part's path on the plane (u, v)
                     --recognise-----> the figure and its clean strokes

`hand_path` makes the hand path from arm directions; `pen_down_strokes` gives the strokes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.gesture.plane import fit_plane
from robotlib.gesture.recognise import figure_of, recognise_path
from robotlib.gesture.records import GestureReading
from robotlib.gesture.segment import prepare_path, search_drawing, stroke_frames

_AXES = 3  # a hand path's points are x, y, z (metres)
_TINY_M = 1e-9  # every point of the drawing weighs in its plane's fit, a repeated one too


def hand_path(upper: ArrayLike, lower: ArrayLike, lengths_m: tuple[float, float],
              arm_length_m: float | None = None) -> NDArray[np.float64]:
    """The wrist relative to the shoulder (N, 3), body frame: l1 upper + l2 lower, from the
    segments' unit directions (each (N, 3); NaN rows stay NaN) and lengths. With
    ``arm_length_m`` the lengths are a ratio only (a camera measures them in its own units):
    the path is scaled so that l1 + l2 is that long."""
    l1, l2 = lengths_m
    if not (np.isfinite(l1) and np.isfinite(l2) and l1 > 0 and l2 > 0):
        raise BadInput(f"the arm's segment lengths must be positive, got {lengths_m}")
    path = l1 * np.asarray(upper, dtype=float) + l2 * np.asarray(lower, dtype=float)
    return path if arm_length_m is None else np.asarray(arm_length_m / (l1 + l2) * path)


def read_gesture(path_m: ArrayLike, in_air: bool = False) -> GestureReading:
    """Find, place and recognise the figure in a demonstration's hand path.

    The search for the drawing part already weighed every figure model against the approach
    and the retreat; that choice is kept, and the figure of that kind is fitted again on the
    drawing plane. Where it explains too little there (the part's ends trimmed, the plane tilted
    a little), it is fitted on the plane the search saw it in, the frontal plane. Where that
    fails too, the search's own fit stands: it is the figure that explained the path best,
    fitted to the span it explained (trimming a pause or a reach's tail off the part's ends can
    open a closed figure's last corner, and the refit judges the trimmed part with its own
    tolerance); only if that explains too little (`models.MIN_EXPLAINED`) is the drawing
    ``other``.

    Parameters
    ----------
    path_m : (N, 3) the wrist relative to the shoulder, body frame (x forward, y left, z up),
        metres; NaN rows are missing frames.
    in_air : the hand drew in the air (a recording), not on a board (a scripted demonstrator):
        a straight stroke may then bow back out of the plane as the arm swings about the
        shoulder (`robotlib.gesture.pieces`). On a board a stroke is flat.

    Returns
    -------
    GestureReading
        The drawing part, the plane fitted to it, its path on the plane and the figure (whose
        ``segment`` is the drawing part's frames).

    Raises
    ------
    BadInput
        See `find_drawing`.
    """
    part, searched = search_drawing(path_m, in_air)
    points, frames = prepare_path(path_m)
    lo = int(np.searchsorted(frames, part.first))
    hi = int(np.searchsorted(frames, part.last))
    drawing = points[lo:hi + 1].copy()
    if part.span is not None:  # a closed figure or a stroke starts and ends between frames
        row = np.arange(len(points), dtype=float)
        for k, at in ((0, part.span[0]), (-1, part.span[1])):
            drawing[k] = [np.interp(at - frames[0], row, points[:, c]) for c in range(_AXES)]
    step = np.linalg.norm(np.diff(drawing, axis=0), axis=1)
    weights = 0.5 * (np.concatenate([step, [0.0]]) + np.concatenate([[0.0], step])) + _TINY_M
    if len(part.strokes) > 1:  # a cross's pen-up move is not drawn: the plane is its strokes'
        drawn = np.zeros(len(drawing), dtype=bool)
        rows = stroke_frames(part.strokes, part.first, part.last) - part.first
        drawn[rows[(rows >= 0) & (rows < len(drawing))]] = True
        weights = np.where(drawn, weights, _TINY_M)
    best: GestureReading | None = None
    for plane in (fit_plane(drawing, weights), part.plane):
        uv = plane.project(drawing)
        figure = recognise_path(uv, plane.depth(drawing), air_strokes=True,
                                first_frame=part.first, kinds=(part.kind,))
        reading = GestureReading(part, plane, uv, figure)
        if best is None or (best.figure.kind == "other" and figure.kind != "other"):
            best = reading
    assert best is not None
    if best.figure.kind == "other" and searched.kind != "other":
        span = part.plane.project(points[searched.first:searched.last + 1])
        figure = figure_of(searched, (part.first, part.last), span)
        if figure.kind != "other":
            best = GestureReading(part, part.plane, part.plane.project(drawing), figure)
    return best


def pen_down_strokes(reading: GestureReading) -> tuple[NDArray[np.float64], ...]:
    """The drawing part's path as pen-down strokes: the reading's strokes merged where one
    starts where the last ended (a polygon's sides, a wave's sweeps), split across a pen-up
    move (frames between two strokes)."""
    part, uv = reading.part, reading.path_uv_m
    runs: list[list[int]] = []
    for a, b in part.strokes or ((part.first, part.last),):
        if runs and a <= runs[-1][1] + 1:
            runs[-1][1] = max(runs[-1][1], b)
        else:
            runs.append([a, b])
    strokes = tuple(uv[a - part.first:b - part.first + 1] for a, b in runs)
    return tuple(s for s in strokes if len(s) >= 2) or (uv,)

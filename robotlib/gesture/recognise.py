"""Recognise a drawing geometrically: which figure explains it best (DESIGN.md §14, figure level).

The figure models of `models` (line, circle, triangle, square, cross, wave) are fitted to the
whole drawing and the one of least description length wins; a figure that explains less than
`models.MIN_EXPLAINED` of the drawing's path is no figure: ``other``. Nothing is learned from
labelled drawings. The input is either a continuous hand path on the drawing plane (a human's
air path, in which a cross's two strokes are joined by a transition move) or a list of pen-down
strokes (a robot's ink, with pen-up gaps): the strokes are joined in order, and a gap is then a
move like any transition.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.arc_length import resample_by_arc_length
from robotlib.common.errors import BadInput
from robotlib.gesture import models
from robotlib.gesture.clean import clean_strokes, strokes_size
from robotlib.gesture.models import Hypothesis
from robotlib.gesture.pieces import PathMeasure, piece_tables
from robotlib.gesture.plane import per_point
from robotlib.gesture.records import KINDS, Figure, FreeFit

MIN_POINTS = 3  # a drawing needs at least this many distinct points
# Longer drawings are resampled along their length to this many points: a search budget.
# A figure's part of a UTD clip holds at most 18 frames (python -m robotlib.gesture.evaluate),
# a robot's ink is resampled to 80 points of 2-5 mm on the Nao's 14 x 8 cm board region, finer
# than the reader's least tolerance (`models.TAU_FLOOR_M`, 1 cm).
MAX_POINTS = 80
_SAME_POINT_M = 1e-9  # consecutive stroke points nearer than this are one point (repeated)


def _extent(q: NDArray[np.float64]) -> float:
    return float(np.linalg.norm(np.ptp(q, axis=0)))


def figure_of(h: Hypothesis, segment: tuple[int, int], q: NDArray[np.float64]) -> Figure:
    """The `Figure` of a hypothesis over the points ``q`` (N, 2) of ``segment``: ``other``
    (the path itself) when it explains less than `models.MIN_EXPLAINED` of its path."""
    if h.kind != "other" and h.explained < models.MIN_EXPLAINED:
        h = Hypothesis("other", None, None, h.first, h.last, h.cost_m, h.figure_cost_m,
                       h.explained, FreeFit(q), h.strokes)
    strokes = clean_strokes(h.geometry)
    return Figure(h.kind, h.direction, h.corners, segment, strokes_size(strokes), strokes,
                  h.geometry, float(h.explained), float(h.figure_cost_m))


def recognise_path(path_uv_m: ArrayLike, depth_m: ArrayLike | None = None, *,
                   air_strokes: bool = False, first_frame: int = 0,
                   kinds: Sequence[str] | None = None,
                   floor_m: float = models.TAU_FLOOR_M) -> Figure:
    """Recognise one continuous drawing (a hand path on its drawing plane).

    Parameters
    ----------
    path_uv_m : (N, 2) board points (u right, v up), metres, in the order drawn; NaN rows
        (missing frames) are skipped.
    depth_m : (N,) optional distance of each point from the drawing plane, metres.
    air_strokes : strokes drawn in the air by an arm, which bow like its swing (up to
        `models.MAX_STROKE_TURN_RAD`); False for straight strokes only (ink).
    first_frame : frame number of the first point, for the figure's ``segment``.
    kinds : the figure models to try (default all of `records.KINDS`); ``other`` is always the
        answer when none explains enough.
    floor_m : the least tolerance a point is explained to (`models.tolerances`): a hand's
        (`models.TAU_FLOOR_M`, the default) or a pen's (`models.INK_TAU_FLOOR_M`); no
        drawing smaller than it is read.

    Returns
    -------
    Figure
        ``segment`` is (first_frame, first_frame + N - 1): the whole input is the drawing.

    Raises
    ------
    BadInput
        Not (N, 2); fewer than `MIN_POINTS` finite points; a drawing of zero size; an unknown
        kind.
    """
    if kinds is not None and not set(kinds) <= set(KINDS):
        raise BadInput(f"recognise: unknown kinds {sorted(set(kinds) - set(KINDS))}; kinds are "
                       f"{', '.join(KINDS)}")
    q = np.asarray(path_uv_m, dtype=float)
    if q.ndim != 2 or q.shape[1] != 2:
        raise BadInput(f"recognise: a drawing is (N, 2) board points, got shape {q.shape}")
    d = per_point(depth_m, len(q), 0.0, "recognise: depth")
    n_in = len(q)
    ok = np.all(np.isfinite(q), axis=1) & np.isfinite(d)
    q, d = q[ok], d[ok]
    if len(q) < MIN_POINTS:
        raise BadInput(f"recognise: {len(q)} finite points, at least {MIN_POINTS} needed")
    size = _extent(q)
    if size < floor_m:
        raise BadInput(f"recognise: the drawing is smaller than {floor_m * 1000:.0f} mm")
    jitter = models.jitter_m(np.concatenate([q, d[:, None]], axis=1))
    if len(q) > MAX_POINTS:
        # equal steps of path length on the plane, the depth carried along (a corner may be
        # cut by half a step)
        qd = resample_by_arc_length(np.column_stack([q, d]), MAX_POINTS, dims=2)
        q, d = qd[:, :2], qd[:, 2]
    step2 = np.linalg.norm(np.diff(q, axis=0), axis=1)
    step = np.sqrt(step2**2 + np.diff(d) ** 2)
    tau, tau_d = models.tolerances(size, jitter, floor_m)
    m = PathMeasure(q, d, step, tau, tau_d)
    tables = piece_tables(m, models.MAX_STROKE_TURN_RAD if air_strokes else 0.0,
                          models.param_price(tau))
    outside = np.full((len(q), len(q)), np.inf)
    outside[0, -1] = 0.0  # the whole drawing is the figure
    found = models.all_hypotheses(models.make_context(m, tables, outside), kinds)
    if not found:
        raise BadInput("recognise: no figure could be fitted to the drawing")
    return figure_of(found[0], (first_frame, first_frame + n_in - 1), q)


def recognise_strokes(strokes: Sequence[ArrayLike]) -> Figure:
    """Recognise a drawing made of pen-down strokes (a robot's ink), each (K_i, 2) board
    points in metres, in the order drawn. A cross drawn as two strokes is two strokes joined by
    their pen-up move. The figure's ``segment`` indexes the points of the joined strokes. Ink
    is read to the pen's precision (`models.INK_TAU_FLOOR_M`), not a hand's.

    Raises
    ------
    BadInput
        No strokes, a stroke that is not (K, 2), or too few points in all.
    """
    if len(strokes) == 0:
        raise BadInput("recognise: no strokes")
    arrays = []
    for k, s in enumerate(strokes):
        a = np.asarray(s, dtype=float)
        if a.ndim != 2 or a.shape[1] != 2:
            raise BadInput(f"recognise: stroke {k} must be (K, 2) board points, got {a.shape}")
        arrays.append(a[np.all(np.isfinite(a), axis=1)])
    joined = np.concatenate(arrays)
    if len(joined) == 0:
        raise BadInput("recognise: the strokes hold no finite points")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(joined, axis=0), axis=1) > _SAME_POINT_M])
    return recognise_path(joined[keep], floor_m=models.INK_TAU_FLOOR_M)

"""Arc length along a path, and a path resampled at equal steps of it: the one implementation
every package uses (drawings, pen plans, the recogniser, targets, the scripted figures).

A path is (N, D) points; its length is Euclidean over the first ``dims`` columns (all by
default), so further columns (a depth, say) are carried along and interpolated. A row with a
NaN separates two strokes: the step across it is no length (a pen-up move is not drawn).

>>> resample_by_arc_length([[0.0, 0.0], [2.0, 0.0]], 3).tolist()
[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]
>>> resample_by_arc_length([[0.0, 0.0], [0.0, 1.0]], step=0.4).shape
(4, 2)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput


def cumulative_arc_length(points: ArrayLike, counted: ArrayLike | None = None,
                          dims: int | None = None) -> NDArray[np.float64]:
    """(N,) the path's length from its first point to each point (0 at the first); a step
    where ``counted`` (N - 1,) is False adds nothing."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2:
        raise BadInput(f"arc length: a path is (N, D) points, got shape {p.shape}")
    step = np.linalg.norm(np.diff(p[:, :dims], axis=0), axis=1)
    if counted is not None:
        step = np.where(np.asarray(counted, dtype=bool), step, 0.0)
    return np.concatenate([[0.0], np.cumsum(step)])


def resample_by_arc_length(points: ArrayLike, n: int | None = None, *,
                           step: float | None = None, dims: int | None = None
                           ) -> NDArray[np.float64]:
    """The path's finite rows at ``n`` points equally spaced along its length, its ends kept;
    or, given ``step`` instead, at the fewest equal steps no longer than ``step``. A path of
    no length is its first point, ``n`` times (once for ``step``)."""
    if (n is None) == (step is None):
        raise BadInput("resample: give the number of points or the step, one of them")
    if (n is not None and n < 1) or (step is not None and not step > 0):
        raise BadInput(f"resample: n must be >= 1 and step > 0, got n={n}, step={step}")
    raw = np.asarray(points, dtype=float)
    if raw.ndim != 2:
        raise BadInput(f"resample: a path is (N, D) points, got shape {raw.shape}")
    kept = np.flatnonzero(np.all(np.isfinite(raw), axis=1))
    p = raw[kept]
    s = cumulative_arc_length(p, np.diff(kept) == 1, dims)  # across a NaN row the pen is up
    if s[-1] == 0.0:
        return np.repeat(p[:1], 1 if n is None else n, axis=0)
    if n is None:
        n = max(int(np.ceil(s[-1] / float(step or 0))), 1) + 1
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, p[:, k]) for k in range(p.shape[1])], axis=1)

"""Triangular fuzzy membership functions over a joint's range: fuzzify and defuzzify.

Thesis §4.5, Fig. 4.8: each joint is described by five fuzzy sets (`N_SETS`, `peaks`) spread
evenly over its range. `fuzzify` / `defuzzify` map angles to memberships and back on one range
(`fuzzify_joints` / `defuzzify_joints` per joint vector); defuzzifying onto another range is
how the imitator turns the actor's memberships into its own joints (DESIGN.md §12). numpy is
all this needs (a fuzzy library such as scikit-fuzzy would add a dependency for
``numpy.interp`` and a weighted mean, and its ``defuzz`` works on sampled universes).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput

N_SETS = 5  # fuzzy sets per joint (Fig. 4.8)
SET_NAMES = ("low", "half-low", "middle", "half-high", "high")


def _check_range(lower_rad: float, upper_rad: float) -> tuple[float, float]:
    lo, hi = float(lower_rad), float(upper_rad)
    if not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
        raise BadInput(f"a joint range needs finite lower < upper, got ({lo}, {hi})")
    return lo, hi


def peaks(lower_rad: float, upper_rad: float, n_sets: int = N_SETS) -> NDArray[np.float64]:
    """The peaks (radians) of ``n_sets`` evenly spread triangular sets over the range, (n_sets,)."""
    lo, hi = _check_range(lower_rad, upper_rad)
    if int(n_sets) != n_sets or n_sets < 2:
        raise BadInput(f"a fuzzy partition needs at least 2 sets, got {n_sets}")
    return np.linspace(lo, hi, int(n_sets))


def fuzzify(angle_rad: ArrayLike, lower_rad: float, upper_rad: float,
            n_sets: int = N_SETS) -> NDArray[np.float64]:
    """Memberships of angles in the triangular sets of a range.

    The peaks are at ``lower + k (upper - lower) / 4``, k = 0..4 (for the Aibo: "down",
    "half-down", "middle", "half-up", "up"); each triangle falls to 0 at its neighbours' peaks,
    and the two outer sets are shoulders (1 beyond the range). The memberships of an angle
    therefore form a partition of unity: they are >= 0, sum to 1, and at most two neighbours
    are non-zero.

    Parameters
    ----------
    angle_rad : array_like (...)
        Joint angles in radians. Angles outside the range belong fully to the outer set.
    lower_rad, upper_rad : float
        The joint's range.

    Returns
    -------
    ndarray (..., n_sets)
        Memberships in [0, 1] that sum to 1 along the last axis.
    """
    a = np.asarray(angle_rad, dtype=float)
    if not np.all(np.isfinite(a)):
        raise BadInput("fuzzify needs finite joint angles")
    c = peaks(lower_rad, upper_rad, n_sets)
    eye = np.eye(len(c))
    # the membership of set k is the piecewise-linear interpolation of the k-th unit vector
    return np.stack([np.interp(a, c, eye[k]) for k in range(len(c))], axis=-1)


def defuzzify(memberships: ArrayLike, lower_rad: float, upper_rad: float) -> NDArray[np.float64]:
    """Angles (radians) from memberships: the membership-weighted average of the set peaks.

    This is the centroid of singletons at the peaks (e.g. Ross, *Fuzzy Logic with Engineering
    Applications*, 3rd ed., §4.2). For a partition of unity of triangles it is the exact inverse
    of fuzzification on the same range, and defuzzifying onto *another* range is the linear map
    between the two ranges.

    Memberships predicted by a network are not exactly a partition of unity: they are clipped
    to [0, 1] first. Where all of a row's memberships are 0 the angle is the range's middle.

    Parameters
    ----------
    memberships : array_like (..., n_sets)
    lower_rad, upper_rad : float
        The range to defuzzify onto (the imitator's own joint range).

    Returns
    -------
    ndarray (...)

    >>> import numpy as np
    >>> mu = fuzzify(np.radians(30.0), np.radians(-117.0), np.radians(117.0))
    >>> mu.round(3).tolist()
    [0.0, 0.0, 0.487, 0.513, 0.0]
    >>> round(float(np.degrees(defuzzify(mu, np.radians(-117.0), np.radians(117.0)))), 6)
    30.0
    """
    m = np.asarray(memberships, dtype=float)
    if m.ndim < 1 or m.shape[-1] < 2:
        raise BadInput(f"memberships are (..., n_sets) with n_sets >= 2, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise BadInput("defuzzify needs finite memberships")
    c = peaks(lower_rad, upper_rad, m.shape[-1])
    m = np.clip(m, 0.0, 1.0)
    total = m.sum(axis=-1)
    mid = 0.5 * (c[0] + c[-1])
    with np.errstate(invalid="ignore", divide="ignore"):
        out = (m @ c) / total
    return np.where(total > 0, out, mid)


def fuzzify_joints(q_rad: ArrayLike, limits_rad: ArrayLike, n_sets: int = N_SETS
                   ) -> NDArray[np.float64]:
    """Joint vectors (N, J) -> memberships (N, J, n_sets), joint j on ``limits_rad[j]``."""
    q = np.asarray(q_rad, dtype=float)
    lim = _check_limits(limits_rad)
    if q.ndim != 2 or q.shape[1] != len(lim):
        raise BadInput(f"expected joint angles of shape (N, {len(lim)}), got {q.shape}")
    return np.stack([fuzzify(q[:, j], lim[j, 0], lim[j, 1], n_sets) for j in range(len(lim))],
                    axis=1)


def defuzzify_joints(memberships: ArrayLike, limits_rad: ArrayLike) -> NDArray[np.float64]:
    """Memberships (N, J, n_sets) -> joint vectors (N, J), joint j onto ``limits_rad[j]``."""
    m = np.asarray(memberships, dtype=float)
    lim = _check_limits(limits_rad)
    if m.ndim != 3 or m.shape[1] != len(lim):
        raise BadInput(f"expected memberships of shape (N, {len(lim)}, n_sets), got {m.shape}")
    return np.stack([defuzzify(m[:, j], *lim[j]) for j in range(len(lim))], axis=1)


def map_range(q_rad: ArrayLike, from_limits_rad: ArrayLike, to_limits_rad: ArrayLike,
              reversed_: ArrayLike | None = None) -> NDArray[np.float64]:
    """The linear map of joint vectors (N, J) from one set of ranges onto another.

    With ``reversed_[j]`` the range of joint j is flipped (its low end maps onto the other's high
    end). This is what fuzzify -> flip -> defuzzify does exactly; it is the ground truth the
    imitation is scored against.
    """
    q = np.asarray(q_rad, dtype=float)
    a, b = _check_limits(from_limits_rad), _check_limits(to_limits_rad)
    if len(a) != len(b) or q.shape[-1] != len(a):
        raise BadInput(f"map_range: {len(a)} source ranges, {len(b)} target ranges, "
                       f"joint vectors of shape {q.shape}")
    f = (q - a[:, 0]) / (a[:, 1] - a[:, 0])
    if reversed_ is not None:
        rev = np.asarray(reversed_, dtype=bool)
        f = np.where(rev, 1.0 - f, f)
    return b[:, 0] + f * (b[:, 1] - b[:, 0])


def _check_limits(limits_rad: ArrayLike) -> NDArray[np.float64]:
    lim = np.asarray(limits_rad, dtype=float)
    if lim.ndim != 2 or lim.shape[1] != 2:
        raise BadInput(f"joint limits are (J, 2) (lower, upper), got shape {lim.shape}")
    for lo, hi in lim:
        _check_range(lo, hi)
    return lim


__all__ = ["N_SETS", "SET_NAMES", "defuzzify", "defuzzify_joints", "fuzzify", "fuzzify_joints",
           "map_range", "peaks"]

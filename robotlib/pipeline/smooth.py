"""Step 7 of DESIGN.md §3: the moving average of the inverse models' joint sequence (thesis
§4.6.4, Fig. 4.22(b); window 5). The one moving average of the product: the main job, the fuzzy
imitation and the station's imitation view all smooth with it.

Requires: a joint sequence (N, J), radians, NaN rows for frames without joints.
Provides: the smoothed sequence, same shape.

Centred (the log is processed offline, so there is no lag), over the frames that have joints;
at the ends and next to gaps the window holds fewer frames and the mean is over those (MATLAB
``smooth``'s behaviour, which the thesis would have used). A NaN row stays NaN and never
contributes to a neighbour's mean: nothing is invented. (A window spanning a gap averages the
frames on both sides of it.)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.inverse.features import present_rows

WINDOW = 5  # frames, the thesis's


def check_joints(joints: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    j = np.asarray(joints, dtype=float)
    if j.ndim != 2 or j.shape[1] < 1:
        raise BadInput(f"a joint sequence is an (N, n_joints) array, got shape {j.shape}")
    return j, present_rows(j, "joint")


def moving_average(joints: ArrayLike, window: int = WINDOW) -> NDArray[np.float64]:
    """Centred moving average (N, n) over the frames present; NaN rows stay NaN.

    >>> moving_average([[0.0], [3.0], [6.0]], window=3).ravel().tolist()
    [1.5, 3.0, 4.5]
    """
    j, present = check_joints(joints)
    if int(window) != window or window < 1 or window % 2 == 0:
        raise BadInput(f"the moving-average window must be an odd positive integer, got {window}")
    half = int(window) // 2
    n = len(j)
    vals = np.where(present[:, None], j, 0.0)
    csum = np.concatenate([np.zeros((1, j.shape[1])), np.cumsum(vals, axis=0)])
    ccount = np.concatenate([[0], np.cumsum(present)])
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)
    count = (ccount[hi] - ccount[lo])[:, None]
    out = np.full_like(j, np.nan)
    ok = present & (count[:, 0] > 0)
    out[ok] = (csum[hi] - csum[lo])[ok] / count[ok]
    return out

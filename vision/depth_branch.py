"""Which depth root a segment is on: the two-state forward filter (a hidden Markov model) of the
perspective method (`vision.perspective`), thesis Fig. 4.15's ambiguity.

Each segment's far end lies on a ray at a known distance from its parent, so it has two
candidate positions, the near and the far root. Which one the arm is on (its *branch*) is
tracked per segment by `branch_step`, from temporal continuity, the blob-area cue and a weak
motion tie-breaker (`BranchModel` has the model); evidence accumulates over frames, so a noisy
area in one frame does not flip the branch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from vision.numba_cache import CACHE


@njit(cache=CACHE, nogil=True)
def angle_deg(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:  # pragma: no cover
    """Angle between two 3-vectors in degrees (atan2 form, accurate near 0 and 180)."""
    cx = a[1] * b[2] - a[2] * b[1]
    cy = a[2] * b[0] - a[0] * b[2]
    cz = a[0] * b[1] - a[1] * b[0]
    dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    return math.degrees(math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), dot))


@dataclass(frozen=True)
class BranchModel:
    """The filter's parameters.

    The evidence:

    - temporal continuity: the arm can change branch only where the two roots meet (the segment
      perpendicular to the line of sight), so the switch probability is ``0.5 * exp(-sep^2 / (2
      switch_scale_deg^2))`` (+1e-4), with sep the angle between the two candidate directions;
    - blob-area cue: a marker nearer the camera looks bigger, area ~ 1/range^2 relative to
      registration; the evidence is Gaussian in ln(area) with the spread seen over the registration
      frames;
    - a weak tie-breaker: closeness to the direction extrapolated from the last two frames
      (``motion_scale_deg``).
    """

    switch_scale_deg: float = 10.0
    area_weight: float = 1.0  # 0 disables the area cue
    # A tie-breaker only: the prediction comes from the branch the filter is on, so a strong
    # motion term holds a wrong branch once the roots part. At 10 deg a candidate 43 deg from the
    # prediction paid 9 nats, outweighing several frames of area evidence: over the 55 UTD logs
    # in the world frame 41 frames were off by more than 20 deg (mean 2.35 deg), against 20
    # (1.65) at 20 deg; in the body frame max 55.8 -> 16.0 deg; the 26 scripted logs unchanged.
    motion_scale_deg: float = 20.0


@njit(cache=CACHE, nogil=True)
def branch_step(p_near: float, p_far: float, near: NDArray[np.float64],
                far: NDArray[np.float64], t_near: float, t_far: float, area_px: float,
                area_reg_px: float, range_reg: float, log_area_sd: float,
                predicted: NDArray[np.float64], switch_scale_deg: float, area_weight: float,
                motion_scale_deg: float) -> tuple[float, float]:  # pragma: no cover (compiled)
    """One step of the filter, compiled (the perspective method calls it every frame):
    P(near), P(far) before -> after this frame's evidence. ``near``/``far`` are the segment's
    unit directions on the two roots, ``t_near``/``t_far`` their ranges (ray parameters),
    ``area_px`` the far-end marker's blob area; ``area_reg_px``, ``range_reg`` and
    ``log_area_sd`` what registration learnt of that marker (its area, range and ln(area)
    spread), and the rest the `BranchModel`. P(near), P(far) are 0.5, 0.5 at the start and
    after a miss."""
    sep = angle_deg(near, far)
    p_sw = min(0.5, 0.5 * math.exp(-0.5 * (sep / switch_scale_deg) ** 2) + 1e-4)
    keep = 1.0 - p_sw
    p0 = p_near * keep + p_far * p_sw
    p1 = p_far * keep + p_near * p_sw
    l0 = 0.0
    l1 = 0.0
    if area_weight > 0:
        # predicted ln(area) on each branch: area ~ 1 / range^2 (rays are unit: t = range)
        la_reg = math.log(area_reg_px)
        la_obs = math.log(max(area_px, 1e-9))
        d0 = (la_obs - (la_reg + 2.0 * math.log(range_reg / t_near))) / log_area_sd
        d1 = (la_obs - (la_reg + 2.0 * math.log(range_reg / t_far))) / log_area_sd
        l0 += -0.5 * area_weight * (d0 * d0)
        l1 += -0.5 * area_weight * (d1 * d1)
    e0 = angle_deg(near, predicted) / motion_scale_deg
    e1 = angle_deg(far, predicted) / motion_scale_deg
    l0 += -0.5 * (e0 * e0)
    l1 += -0.5 * (e1 * e1)
    top = max(l0, l1)
    q0 = p0 * math.exp(l0 - top)
    q1 = p1 * math.exp(l1 - top)
    total = q0 + q1
    q0 = max(q0 / total, 1e-12)
    q1 = max(q1 / total, 1e-12)
    total = q0 + q1
    return q0 / total, q1 / total


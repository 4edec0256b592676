"""Step 8 of DESIGN.md §3: target points at equal intervals of the smoothed joint sequence
(thesis §4.6.4, Fig. 4.22(c)).

Requires: the smoothed joint sequence (step 7).
Provides: the frame indices of the targets (and with `targets`, their joints).

``spacing="frames"`` (the default): every ``step``-th frame that has joints, counted from the
first one, plus the last one, so that the robot ends where the demonstrator did.
``spacing="arc"``: ``n_targets`` frames equally spaced in arc length of the smoothed joint path
(Euclidean in radians over the joints), each the frame nearest to its arc position; this puts
fewer targets where the arm rests. Targets are smoothed frames, never a frame without joints.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.arc_length import cumulative_arc_length
from robotlib.common.errors import BadInput
from robotlib.pipeline.smooth import WINDOW, check_joints, moving_average

STEP = 3  # frames between targets in the main job


def target_indices(smoothed: ArrayLike, step: int | None = STEP, n_targets: int | None = None,
                   spacing: str = "frames") -> NDArray[np.intp]:
    """Frame indices of the targets (see the module docstring), increasing, no repeats."""
    s, present = check_joints(smoothed)
    frames = np.flatnonzero(present)
    if frames.size == 0:
        return np.zeros(0, dtype=np.intp)
    if spacing == "frames":
        if n_targets is not None:
            if int(n_targets) < 1:
                raise BadInput(f"n_targets must be >= 1, got {n_targets}")
            pick = np.round(np.linspace(0, frames.size - 1, int(n_targets))).astype(int)
            return np.unique(frames[pick])
        if step is None or int(step) != step or step < 1:
            raise BadInput(f"the target step must be a positive integer of frames, got {step}")
        pick = frames[:: int(step)]
        return np.unique(np.append(pick, frames[-1]))
    if spacing == "arc":
        if n_targets is None or int(n_targets) < 1:
            raise BadInput("arc-length spacing needs n_targets >= 1")
        path = s[frames]
        arc = cumulative_arc_length(path)
        if arc[-1] == 0.0:
            return frames[[0]]
        want = np.linspace(0.0, arc[-1], int(n_targets))
        nearest = np.abs(arc[None, :] - want[:, None]).argmin(axis=1)
        return np.unique(frames[nearest])
    raise BadInput(f"target spacing must be 'frames' or 'arc', got {spacing!r}")


def postprocess(joints: ArrayLike, window: int = WINDOW, step: int | None = STEP,
                n_targets: int | None = None, spacing: str = "frames"
                ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.intp]]:
    """Joint sequence (N, n) -> (smoothed (N, n), targets (M, n), target frame indices (M,)).

    Parameters
    ----------
    joints : the inverse models' joints per frame, radians; NaN rows for missing frames.
    window : moving-average window in frames (odd; the thesis's is 5).
    step : with ``spacing="frames"``, a target every ``step`` frames present (plus the last).
    n_targets : with ``spacing="frames"``, overrides ``step``: this many targets evenly spread
        over the frames present; with ``spacing="arc"``, required.
    spacing : "frames" or "arc" (equal arc length of the joint path).
    """
    smoothed = moving_average(joints, window)
    idx = target_indices(smoothed, step=step, n_targets=n_targets, spacing=spacing)
    return smoothed, smoothed[idx], idx

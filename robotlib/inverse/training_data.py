"""The inverse nets' training data, from the forward model: net 1's shoulder grid (with an
off-grid validation set) and nets 2-3's random joint vectors, all away from singular directions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.inverse.features import (
    elbow_singular_deg,
    shoulder_singular_deg,
    yaw_axis_from_joints,
)
from robotlib.inverse.workspace import Workspace
from robotlib.robots import Arm
from vision.stick_figure import stick_directions


@dataclass(frozen=True)
class TrainingData:
    """Joint vectors (radians) and their stick figures from the forward model, per split."""

    shoulder_train_q: NDArray[np.float64]
    shoulder_val_q: NDArray[np.float64]
    elbow_train_q: NDArray[np.float64]
    elbow_val_q: NDArray[np.float64]
    excluded_singular: int  # configurations dropped as (near) singular


def non_singular(arm: Arm, q: NDArray[np.float64], margin_deg: float) -> NDArray[np.bool_]:
    d = stick_directions(arm.stick(q))
    ok = shoulder_singular_deg(arm, d[:, 0]) >= margin_deg - 1e-9
    axis = yaw_axis_from_joints(arm, q[:, :2])
    return ok & (elbow_singular_deg(axis, d[:, 1]) >= margin_deg - 1e-9)


def make_training_data(arm: Arm, workspace: Workspace, n_elbow: int = 4000,
                       n_shoulder_val: int = 200, val_fraction: float = 0.2,
                       singular_margin_deg: float = 2.0,
                       rng: np.random.Generator | None = None) -> TrainingData:
    """Net 1's grid (+ off-grid validation) and nets 2-3's random samples, non-singular."""
    rng = np.random.default_rng(0) if rng is None else rng
    if n_elbow < 10 or n_shoulder_val < 1 or not 0 < val_fraction < 1:
        raise BadInput("training needs n_elbow >= 10, n_shoulder_val >= 1, 0 < val_fraction < 1")
    grid = np.zeros((len(workspace.grid_rad()), 4))
    grid[:, :2] = workspace.grid_rad()
    grid[:, 3] = np.radians(workspace.elbow_roll_deg[1])  # the elbow does not matter to net 1
    val = workspace.sample_rad(n_shoulder_val, rng)
    elbow = workspace.sample_rad(n_elbow, rng)
    keep = [non_singular(arm, q, singular_margin_deg) for q in (grid, val, elbow)]
    excluded = int(sum((~k).sum() for k in keep))
    elbow = elbow[keep[2]]
    n_val = max(1, int(round(val_fraction * len(elbow))))
    return TrainingData(shoulder_train_q=grid[keep[0]], shoulder_val_q=val[keep[1]],
                        elbow_train_q=elbow[n_val:], elbow_val_q=elbow[:n_val],
                        excluded_singular=excluded)

"""Where the robot's drawing board stands (DESIGN.md §15): the experimenters placed the board in
front of the real robot where its pen would meet it; we do the same, by rule.

Requires: the joint targets (step 8) and the robot's pen (its description).
Provides: a `BoardPose` for the world's board.

The rule (the joints level, the thesis's): the pen-tip positions of the planned targets, with the
spring half compressed, are fitted by a vertical plane (least squares over its normal, which stays
horizontal; a weak prior towards facing the robot keeps the normal defined when the points are
nearly collinear, as for a vertical line); the board's surface is that plane, centred on the
points. A pen whose tip follows the planned path then presses with the spring half compressed,
and a path that leaves the plane by up to half the pen's travel still draws.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robotlib.backends.world import BoardPose
from robotlib.common.errors import BadInput
from robotlib.robots import Arm

BOARD_SIZE_M = (0.30, 0.30)  # a square board, larger than any figure the arm reaches
FACING_PRIOR_M = 0.01  # the prior's weight, as a spread (m) along the robot's forward axis


def pen_contact_points(arm: Arm, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Where the pen's tip would touch a board at joints q (N, 4), the spring half compressed:
    the front of the tip sphere (N, 3)."""
    pen = arm.robot.description.pen
    if pen is None:
        raise BadInput(f"{arm.robot.name} holds no pen: it cannot draw on a board")
    tip, axis = arm.pen(q, compression_m=pen.travel_m / 2)
    return tip + axis * pen.tip_radius_m


def fit_board(points_m: NDArray[np.float64], size_m: tuple[float, float] = BOARD_SIZE_M
              ) -> BoardPose:
    """The vertical plane through the points (see the module doc), as a board facing +x."""
    p = np.asarray(points_m, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2 or not np.all(np.isfinite(p)):
        raise BadInput(f"a board needs at least two finite points (N, 3), got {p.shape}")
    centre = p.mean(axis=0)
    d = p[:, :2] - centre[:2]
    # the normal n (horizontal) minimises sum (n . d)^2 + w (n . y)^2: near-collinear points
    # leave it facing the robot's forward axis
    scatter = d.T @ d + len(p) * FACING_PRIOR_M**2 * np.diag([0.0, 1.0])
    evals, evecs = np.linalg.eigh(scatter)
    n = evecs[:, 0]
    if n[0] < 0:
        n = -n  # the board faces the robot: its normal points away from it
    cx, cy, cz = (float(v) for v in centre)
    return BoardPose((cx, cy, cz), float(np.arctan2(n[1], n[0])), size_m)


def place_board(arm: Arm, targets_q: NDArray[np.float64]) -> BoardPose:
    """The board for these targets (the rule of the module doc)."""
    return fit_board(pen_contact_points(arm, targets_q))

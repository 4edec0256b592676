"""Where the robot's pen can draw on a board, and the joints that put it there (the path and
figure levels, DESIGN.md §14).

Requires: the robot's arm and pen (its description), a `BoardPose`.
Provides: `pen_ik`, the joints that put the pen's tip on board points; `comfortable_region`,
the rectangle of the board the pen reaches comfortably, into which a figure is scaled and
placed; `search_board`, where to stand the board.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from robotlib.backends.world import BoardPose
from robotlib.common.errors import BadInput
from robotlib.gesture.retarget import Region
from robotlib.robots import Arm, load_robot

# A board point is reached when the pen's contact point is within a millimetre of it: a tenth
# of the least tolerance the ink is read to (`robotlib.gesture.models.TAU_FLOOR_M`, 1 cm).
REACH_TOLERANCE_M = 0.001
# The joints are kept this far inside their limits (robotlib/robots/data/nao-v32.toml), room
# for the position controller's overshoot and for the next target's solve. Chosen, not tuned.
LIMIT_MARGIN_DEG = 5.0
# The pen may tilt this far from the board's normal: its spring works along the pen, and at 35°
# it still presses with cos 35° = 82% of its force. The drawing poses of the Nao's board tilt it
# by up to 18° (robotlib/robots/data/nao-v32.toml); the bound only keeps grazing poses out of
# the comfortable region. Chosen, not tuned.
MAX_TILT_DEG = 35.0
# The comfortable region's board cells are 1 cm: the least tolerance the ink is read to
# (`robotlib.gesture.models.TAU_FLOOR_M`). Its sides are then moved in half a cell at a time,
# at most ten times (5 cm), until the pen's inverse kinematics reaches all along them.
GRID_STEP_M = 0.01
SHRINK_STEP_M = 0.005
MAX_SHRINKS = 10
JOINT_SAMPLES = 24  # per joint, over its range less the margins (24^4 = 331,776 vectors)
SURFACE_BAND_M = 0.003  # a contact point this near the surface counts as on it
SQUARENESS_WEIGHT = 0.02  # per unit of (1 - cos tilt), against 1 per mm of position error
SMOOTHNESS_WEIGHT = 0.002  # per radian of change from the previous point's joints
POSTURE_WEIGHT = 0.002  # per radian away from the posture at the board's centre
_PER_MM = 1e3  # the solves' residuals are in millimetres (the weights above are per mm)
# least_squares stops when a step changes the joints or the residual by less than this
# fraction, or after this many evaluations (a target near the last one takes a few)
_SOLVER_TOL = 1e-10
_SOLVER_EVALS = 200
_MIN_AXIS_COS = 0.1  # bounds a lift along the pen's line tilted past 84°: never within 35°
# The seed of the centre posture: the best of 9 values per joint (9^4 = 6561 vectors), scored
# in metres of position error plus these per unit of (1 - cos tilt) and of distance from the
# joints' mid-range (as a fraction of the range): a seed only, refined by least squares.
CENTRE_GRID_SAMPLES = 9
_SEED_SQUARENESS_M = 0.02
_SEED_CENTRING_M = 0.002


@dataclass(frozen=True, eq=False)
class PenSolution:
    """Joints (N, 4) for board points (N, 2), whether each was reached, how far the contact
    point is from it (m) and how far the pen tilts from the board's normal (deg)."""

    q: NDArray[np.float64]
    reached: NDArray[np.bool_]
    error_m: NDArray[np.float64]
    tilt_deg: NDArray[np.float64]


def _contact(arm: Arm, q: NDArray[np.float64], depth_m: float = 0.0
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The tip's contact point with the spring half compressed (moved ``depth_m`` along the pen
    axis: negative lifts it off) and the pen's direction."""
    pen = arm.robot.description.pen
    assert pen is not None
    tip, axis = arm.pen(q, compression_m=pen.travel_m / 2 - depth_m)
    return tip + axis * pen.tip_radius_m, axis


def pen_ik(arm: Arm, board: BoardPose, uv_m: NDArray[np.float64],
           q0: NDArray[np.float64] | None = None, lift_m: ArrayLike = 0.0,
           along_axis: ArrayLike = False) -> PenSolution:
    """Joints that put the pen's contact point on each board point in turn, each solve starting
    from the previous one (or ``q0``).

    The inverse kinematics is numerical: for each board point, the joints minimise (scipy's
    bounded least squares, trust-region reflective) the distance from the tip's contact point,
    the spring half compressed, to the point (weight 1 per mm), plus a weak pull of the pen
    towards the board's normal (the pen meets the board squarely) and of the joints towards the
    previous point's (a smooth trace), within the joint limits less a margin. A point is
    reached when the contact point lies within ``REACH_TOLERANCE_M`` of it. The four arm joints
    against three coordinates leave one freedom, the elbow's swivel, which the two pulls fix.

    ``lift_m`` (one value or one per point) > 0 holds the contact point that far off the board:
    along the board's normal, or, where ``along_axis``, along the line of the pen pressing on
    that board point (a pen lowered along its own axis lands where it presses; lowered along the
    normal, a tilted pen's free tip, ``travel / 2`` further out, would land off the point).
    """
    if arm.robot.description.pen is None:
        raise BadInput(f"{arm.robot.name} holds no pen: it cannot draw on a board")
    uv = np.atleast_2d(np.asarray(uv_m, dtype=float))
    if uv.shape[1] != 2 or not np.all(np.isfinite(uv)):
        raise BadInput(f"board points are (N, 2) finite numbers, got {uv.shape}")
    lifts = np.broadcast_to(np.asarray(lift_m, dtype=float), (len(uv),))
    along = np.broadcast_to(np.asarray(along_axis, dtype=bool), (len(uv),))
    if not np.all(np.isfinite(lifts)):
        raise BadInput("pen lifts must be finite")
    margin = np.radians(LIMIT_MARGIN_DEG)
    lo, hi = arm.limits[:, 0] + margin, arm.limits[:, 1] - margin
    normal = board.axes[0]  # into the board
    posture = _centre_posture(arm, board, lo, hi)
    q = posture if q0 is None else np.clip(np.asarray(q0, dtype=float), lo, hi)

    def solve(target: NDArray[np.float64], start: NDArray[np.float64]) -> NDArray[np.float64]:
        def residual(x: NDArray[np.float64]) -> NDArray[np.float64]:
            p, axis = _contact(arm, x)
            return np.concatenate([(p - target) * _PER_MM,
                                   [SQUARENESS_WEIGHT * _PER_MM * (1.0 - float(axis @ normal))],
                                   SMOOTHNESS_WEIGHT * _PER_MM * (x - start),
                                   POSTURE_WEIGHT * _PER_MM * (x - posture)])

        return np.asarray(least_squares(residual, start, bounds=(lo, hi), method="trf",
                                        xtol=_SOLVER_TOL, ftol=_SOLVER_TOL,
                                        max_nfev=_SOLVER_EVALS).x)

    pressing_axis: dict[tuple[float, float], NDArray[np.float64]] = {}
    out_q, err, tilt = [], [], []
    for target_uv, lift, on_axis in zip(uv, lifts, along, strict=True):
        key = (float(target_uv[0]), float(target_uv[1]))
        surface = board.to_world(target_uv)
        if lift != 0.0 and on_axis:
            if key not in pressing_axis:
                pressing_axis[key] = _contact(arm, solve(surface, q))[1]
            axis = pressing_axis[key]
            target = surface - axis * float(lift) / max(float(axis @ normal), _MIN_AXIS_COS)
        else:
            target = board.to_world(target_uv, depth_m=-float(lift))
        q = solve(target, q)
        p, axis = _contact(arm, q)
        if lift == 0.0:
            pressing_axis[key] = axis
        out_q.append(q)
        err.append(float(np.linalg.norm(p - target)))
        tilt.append(float(np.degrees(np.arccos(np.clip(axis @ normal, -1.0, 1.0)))))
    e = np.array(err)
    return PenSolution(np.array(out_q), e <= REACH_TOLERANCE_M, e, np.array(tilt))


def _centre_posture(arm: Arm, board: BoardPose, lo: NDArray[np.float64],
                    hi: NDArray[np.float64]) -> NDArray[np.float64]:
    """The joints that press the pen squarely on the board's centre, as far inside the limits
    as they allow: the best of a grid of joint vectors, refined."""
    grid = np.stack(np.meshgrid(*[np.linspace(a, b, CENTRE_GRID_SAMPLES)
                                  for a, b in zip(lo, hi, strict=True)],
                                indexing="ij"), -1).reshape(-1, 4)
    p, axis = _contact(arm, grid)
    target = np.array(board.centre_m)
    normal = board.axes[0]
    mid = (lo + hi) / 2
    cost = (np.linalg.norm(p - target, axis=1) + _SEED_SQUARENESS_M * (1.0 - axis @ normal)
            + _SEED_CENTRING_M * np.linalg.norm((grid - mid) / (hi - lo), axis=1))
    x0 = grid[int(np.argmin(cost))]

    def residual(x: NDArray[np.float64]) -> NDArray[np.float64]:
        p, axis = _contact(arm, x)
        return np.concatenate([(p - target) * _PER_MM,
                               [SQUARENESS_WEIGHT * _PER_MM * (1.0 - float(axis @ normal))],
                               0.5 * (x - mid) / (hi - lo)])

    return np.asarray(least_squares(residual, x0, bounds=(lo, hi), method="trf").x)


def _largest_rectangle(ok: NDArray[np.bool_]) -> tuple[int, int, int, int]:
    """(row0, col0, row1, col1) inclusive of the largest all-True rectangle of a grid."""
    rows, cols = ok.shape
    heights = np.zeros(cols, dtype=int)
    best = (0, (0, 0, -1, -1))
    for r in range(rows):
        heights = np.where(ok[r], heights + 1, 0)
        stack: list[int] = []
        for c in range(cols + 1):
            h = heights[c] if c < cols else 0
            while stack and heights[stack[-1]] >= h:
                top = stack.pop()
                left = stack[-1] + 1 if stack else 0
                area = int(heights[top]) * (c - left)
                if area > best[0]:
                    best = (area, (r - int(heights[top]) + 1, left, r, c - 1))
            stack.append(c)
    return best[1]


def comfortable_region(robot: str, board: BoardPose, lift_m: float) -> Region:
    """The board's comfortable rectangle for the robot's pen, every cell reached both pressing
    and ``lift_m`` off the board (where a pen-up move passes), on a board of any tilt (its
    keep-out regions are the layout's business, `robotlib.gesture.layout`).

    It is the largest axis-aligned rectangle of board cells (a grid at ``GRID_STEP_M``) that the
    pen all reaches, ``LIMIT_MARGIN_DEG`` inside every joint limit, with the pen within
    ``MAX_TILT_DEG`` of the normal: a cell is reached when some vector of a dense grid of the
    joint space puts the pen's contact point on the board there.
    """
    return _region(robot, board.centre_m, board.yaw_rad, board.size_m, float(lift_m),
                   board.tilt_rad)


@lru_cache(maxsize=8)
def _region(robot: str, centre: tuple[float, float, float], yaw: float,
            size: tuple[float, float], lift_m: float, tilt: float) -> Region:
    arm = load_robot(robot).arm("right")
    board = BoardPose(centre, yaw, size, tilt)
    # the pen's contact points over a grid of the joint space (within the margins): a board
    # cell is reached when some joint vector puts the contact point on the board there (and
    # some other ``lift_m`` off it), the pen squarely enough
    margin = np.radians(LIMIT_MARGIN_DEG)
    axes = [np.linspace(a + margin, b - margin, JOINT_SAMPLES) for a, b in arm.limits]
    q = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 4)
    p, axis = _contact(arm, q)
    depth, u, v = board.to_board(p).T
    square = np.degrees(np.arccos(np.clip(axis @ board.axes[0], -1.0, 1.0))) <= MAX_TILT_DEG
    cols = int(round(size[0] / GRID_STEP_M))
    rows = int(round(size[1] / GRID_STEP_M))

    def cells(hit: NDArray[np.bool_]) -> NDArray[np.bool_]:
        c = np.floor((u[hit] + size[0] / 2) / GRID_STEP_M).astype(int)
        r = np.floor((size[1] / 2 - v[hit]) / GRID_STEP_M).astype(int)
        inside = (c >= 0) & (c < cols) & (r >= 0) & (r < rows)
        ok = np.zeros((rows, cols), dtype=bool)
        ok[r[inside], c[inside]] = True
        return ok

    ok = (cells(square & (np.abs(depth) <= SURFACE_BAND_M))
          & cells(square & (np.abs(depth + lift_m) <= SURFACE_BAND_M)))
    if not ok.any():
        raise BadInput(f"the {robot}'s pen reaches no point of its board")
    r0, c0, r1, c1 = _largest_rectangle(ok)
    edges = [-size[0] / 2 + c0 * GRID_STEP_M, size[1] / 2 - (r1 + 1) * GRID_STEP_M,
             -size[0] / 2 + (c1 + 1) * GRID_STEP_M, size[1] / 2 - r0 * GRID_STEP_M]
    return _verified(arm, board, edges, lift_m)


def _verified(arm: Arm, board: BoardPose, edges: list[float], lift_m: float) -> Region:
    """The rectangle (u0, v0, u1, v1) with each side moved in, ``SHRINK_STEP_M`` at a time,
    until the pen's inverse kinematics reaches every point along it, pressed and lifted: a
    cell of the sampled grid is reached somewhere inside it, not necessarily at its edge."""
    for _ in range(MAX_SHRINKS):
        u0, v0, u1, v1 = edges
        if u1 - u0 < 2 * SHRINK_STEP_M or v1 - v0 < 2 * SHRINK_STEP_M:
            break
        failed = False
        corners = [(u0, v0), (u1, v0), (u1, v1), (u0, v1)]
        for side in range(len(corners)):  # bottom, right, top, left: corner to corner
            a, b = np.array(corners[side]), np.array(corners[(side + 1) % len(corners)])
            n = int(np.ceil(np.linalg.norm(b - a) / GRID_STEP_M)) + 1
            points = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
            if not all(pen_ik(arm, board, points, lift_m=lift).reached.all()
                       for lift in (0.0, lift_m)):
                edge = (side + 1) % len(edges)  # u0 and v0 move up, u1 and v1 down
                edges[edge] += SHRINK_STEP_M if edge < len(edges) // 2 else -SHRINK_STEP_M
                failed = True
        if not failed:
            return Region(*edges)
    raise BadInput(f"the {arm.robot.name}'s pen reaches no rectangle of its board")


# Where `search_board` tries the board: 0.10 to 0.22 m ahead of the torso in 1 cm steps (the
# region's own cell; the Nao's arm is 0.14 m from shoulder to wrist, robotlib/robots/data/
# nao-v32.toml, and the hand and the pen reach on), turned -40 to 40° in 10° steps; each board
# 0.8 m square, several arm's reaches, so that only the arm bounds the region. A grid over what
# the arm can reach, not tuned; it found the scene's board (robotlib/scenes/imitation.toml).
SEARCH_DISTANCES_M = tuple(np.round(np.arange(0.10, 0.225, 0.01), 3))
SEARCH_YAWS_DEG = tuple(range(-40, 41, 10))
SEARCH_BOARD_SIZE_M = (0.8, 0.8)


def search_board(robot: str, lift_m: float,
                 distances_m: ArrayLike = SEARCH_DISTANCES_M,
                 yaws_deg: ArrayLike = SEARCH_YAWS_DEG,
                 centre_yz_m: tuple[float, float] = (-0.10, 0.10)
                 ) -> list[tuple[float, float, Region]]:
    """Where to stand the robot's board: (distance, yaw, region) for every board pose tried,
    best first (the largest shorter side of the region, then the largest area). Each board
    is large (0.8 m) so that only the arm bounds the region."""
    tried = []
    for x in np.asarray(distances_m, dtype=float):
        for yaw in np.asarray(yaws_deg, dtype=float):
            board = BoardPose((float(x), *centre_yz_m), float(np.radians(yaw)), SEARCH_BOARD_SIZE_M)
            try:
                tried.append((float(x), float(yaw), comfortable_region(robot, board, lift_m)))
            except BadInput:
                continue
    return sorted(tried, key=lambda t: (-min(t[2].size_m), -t[2].size_m[0] * t[2].size_m[1]))

"""Strokes on the board -> the pen's joint targets (the path and figure levels, DESIGN.md §14).

Requires: the strokes to draw (board u, v, metres, each (K, 2), in drawing order), the robot's
arm and pen, the `BoardPose` of its board.
Provides: `plan_pen`, a `PenPlan`: joint targets that lift the pen to each stroke's start,
press it onto the board, trace the stroke, and lift it again; as `Targets` for the executor
(step 9). `pen_path` is the plan's board points and heights, before the joints.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.arc_length import resample_by_arc_length
from robotlib.backends.world import BoardPose
from robotlib.common.errors import BadInput, RuntimeFailure
from robotlib.pipeline.pen_reach import pen_ik
from robotlib.pipeline.records import Targets
from robotlib.robots import Arm

# Between two targets the joints move on their own, so the pen strays from the stroke's
# chord by about half the targets' spacing: targets 4 mm apart made the ink zigzag ~2 mm
# across a triangle's side (the figure level on a11_s1_t2: ink against plan 0.125, ink 9%
# longer than planned). Along a stroke the targets are therefore twice the pen's reach
# tolerance apart (`pen_reach.REACH_TOLERANCE_M`, 1 mm): the pen strays between targets no
# further than each target is reached to (on the same clip, ink against plan 0.038, 2% longer).
# A pen-up move runs `CLEARANCE_M` of air above the board (`lift_height`), a centimetre, ten
# reach tolerances; its targets are a clearance apart (`MOVE_STEP_M`), so that straying half
# their spacing it stays half the clearance clear of the board. The pen goes down onto a
# stroke's start, and up from its end, in `DESCENT_STEPS`: the Nao's lift of 2 cm (half the
# pen's 2 cm travel and the clearance, robotlib/robots/data/nao-v32.toml) in steps of 5 mm,
# half a pen-up move's spacing. The three last are chosen, not tuned.
TRACE_STEP_M = 0.002
MOVE_STEP_M = 0.01
DESCENT_STEPS = 4
CLEARANCE_M = 0.01
#: From a start posture the pen first goes to a point this far off the board along its normal,
#: in front of the first stroke's start, then down to it. The board stands near the arm's
#: forward reach: on the default board the pen IK holds it 3 cm off over the whole region
#: centre, not 4 (`pen_ik(..., lift_m=0.04)` misses by 5-9 mm); the lifted pen-up moves are
#: 2 cm off (`lift_height`).
APPROACH_OFF_M = 0.03
APPROACH_FAR_M = 0.10  # and first as far off as the arm holds it, up to this (m)
APPROACH_STEP_RAD = np.radians(3.0)  # the joint-space path from the start, in steps this fine
#: A link nearer the board than this, over the board's face, counts as touching it: the links'
#: 15 mm collision radius (robotlib/robots/data/nao-v32.toml) and 5 mm of air.
ARM_CLEARANCE_M = 0.02
#: The pen's tip (its only colliding part) may come this near the board on the way (m): the
#: joint path from a start posture to the approach dips the tip to 0.7-1.3 cm off the default
#: board (the tip's centre; rest, raised, side), since the approach holds it only 3 cm off.
PEN_AIR_M = 0.005
# points along each of the forearm and the hand checked against the board: elbow to wrist and
# wrist to hand point are 5.1 and 6.0 cm on the Nao (its arm's points at zero, robotlib/robots),
# so 6 points lie 1-1.2 cm apart, finer than ARM_CLEARANCE_M: no part of a link passes the
# board between two of them
LINK_SAMPLES = 6


@dataclass(frozen=True, eq=False)
class PenPlan:
    """The pen's M targets, and how near the pen's inverse kinematics put the contact point to
    each (reached: within ``pen_reach.REACH_TOLERANCE_M``)."""

    uv_m: NDArray[np.float64]  # (M, 2) board points
    lift_m: NDArray[np.float64]  # (M,) height off the board, 0: pressing
    stroke: NDArray[np.int64]  # (M,) the stroke each traces, -1: moving with the pen up
    q: NDArray[np.float64]  # (M, 4) joints
    reached: NDArray[np.bool_]
    error_m: NDArray[np.float64]

    @property
    def pressed(self) -> NDArray[np.bool_]:
        """The targets on the board (the pen pressing)."""
        return np.asarray(self.lift_m == 0.0)

    def targets(self, names: tuple[str, ...]) -> Targets:
        """The plan as the executor's targets (``frames``: the target's index in the plan)."""
        return Targets(names, self.q, np.arange(len(self.q)))


def check_strokes(strokes: Sequence[ArrayLike]) -> list[NDArray[np.float64]]:
    """Strokes as finite (K, 2) arrays, K >= 1, at least one stroke; else `BadInput`."""
    out = [np.asarray(s, dtype=float) for s in strokes]
    if not out:
        raise BadInput("a drawing needs at least one stroke")
    for i, s in enumerate(out):
        if s.ndim != 2 or s.shape[1] != 2 or len(s) == 0 or not np.all(np.isfinite(s)):
            raise BadInput(f"stroke {i} must be finite (K, 2) board points, got {s.shape}")
    return out


def pen_path(strokes: Sequence[ArrayLike], lift_m: float
             ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64],
                        NDArray[np.bool_]]:
    """The pen's board points, heights and stroke indices for the strokes in order: down onto
    each start, along the stroke, up, across to the next; and which points go down or up (they
    share their board point with the stroke's first or last).

    Every target is a board point and a height off the board (0: pressing, the spring half
    compressed, as `robotlib.pipeline.board` defines contact). Targets are ``TRACE_STEP_M``
    apart along a stroke (the executor goes from target to target, so the spacing is how
    finely the ink follows the stroke), ``DESCENT_STEPS`` take the pen down and up, and a
    pen-up move between strokes runs at ``lift_m`` (`lift_height`) above the board.
    """
    uv: list[NDArray[np.float64]] = []
    lift: list[NDArray[np.float64]] = []
    which: list[NDArray[np.int64]] = []
    vertical: list[NDArray[np.bool_]] = []

    def add(points: NDArray[np.float64], heights: NDArray[np.float64], index: int,
            down_or_up: bool = False) -> None:
        uv.append(points)
        lift.append(heights)
        which.append(np.full(len(points), index, dtype=np.int64))
        vertical.append(np.full(len(points), down_or_up))

    down = np.linspace(lift_m, 0.0, DESCENT_STEPS + 1)[:-1]
    for i, stroke in enumerate(check_strokes(strokes)):
        start = stroke[0]
        if uv:  # across from the last stroke's end, the pen up
            across = resample_by_arc_length(np.stack([uv[-1][-1], start]), step=MOVE_STEP_M)[1:-1]
            add(across, np.full(len(across), lift_m), -1)
        add(np.repeat(start[None], len(down), axis=0), down, -1, True)
        trace = resample_by_arc_length(stroke, step=TRACE_STEP_M)
        add(trace, np.zeros(len(trace)), i)
        add(np.repeat(trace[-1][None], len(down), axis=0), down[::-1], -1, True)
    return (np.concatenate(uv), np.concatenate(lift), np.concatenate(which),
            np.concatenate(vertical))


def lift_height(arm: Arm) -> float:
    """How far off the board (m) the pen's contact point moves between strokes. A lifted pen's
    spring is free, so its tip stands ``travel / 2`` nearer the board than the pressed contact
    point: the lift is that plus ``CLEARANCE_M`` of air."""
    pen = arm.robot.description.pen
    if pen is None:
        raise BadInput(f"{arm.robot.name} holds no pen: it cannot draw on a board")
    return pen.travel_m / 2 + CLEARANCE_M


def plan_pen(arm: Arm, board: BoardPose, strokes: Sequence[ArrayLike],
             q0: NDArray[np.float64] | None = None) -> PenPlan:
    """The pen's targets for the strokes on the board (`pen_path`): each target's joints come
    from `robotlib.pipeline.pen_reach.pen_ik`, each solve starting from the previous target's
    joints (the first from ``q0``), so the whole plan is one smooth joint path."""
    uv, lift, which, down_or_up = pen_path(strokes, lift_height(arm))
    # down and up along the pen's line (robotlib.pipeline.pen_reach.pen_ik): the ink starts and
    # ends where planned
    sol = pen_ik(arm, board, uv, q0=q0, lift_m=lift, along_axis=down_or_up)
    return PenPlan(uv, lift, which, sol.q, sol.reached, sol.error_m)


def _clear_of_board(arm: Arm, board: BoardPose, q: NDArray[np.float64]) -> bool:
    """Whether every posture keeps the arm's links (elbow to wrist to hand, sampled)
    `ARM_CLEARANCE_M` and the pen's contact point `PEN_AIR_M` in front of the board, wherever
    they are over the board's face."""
    points = arm.points(q)
    pen = arm.robot.description.pen
    assert pen is not None
    tip, axis = arm.pen(q)
    chain = [points["elbow"], points["wrist"], points["hand"]]
    links = np.stack([a + t * (b - a) for a, b in zip(chain[:-1], chain[1:], strict=True)
                      for t in np.linspace(0.0, 1.0, LINK_SAMPLES)])
    w, h = board.size_m
    for where, clearance in ((links, ARM_CLEARANCE_M), (tip + axis * pen.tip_radius_m,
                                                        PEN_AIR_M)):
        depth, u, v = np.moveaxis(board.to_board(where), -1, 0)
        over = (np.abs(u) <= w / 2 + clearance) & (np.abs(v) <= h / 2 + clearance)
        if np.any(over & (depth > -clearance)):
            return False
    return True


def approach_from(arm: Arm, board: BoardPose, start_q: ArrayLike, plan: PenPlan) -> PenPlan:
    """The plan with the way to it from ``start_q`` in front: in joint space to a posture that
    holds the pen `APPROACH_OFF_M` off the board along its normal before the first stroke's
    start (as near as the IK reaches, at least a pen-up move's lift), never touching the board
    (`ARM_CLEARANCE_M`), then to the plan's first target (the pen lifted over that start).
    RuntimeFailure when the arm cannot get there clear of the board, or cannot hold the pen
    off it there."""
    start = arm.check(start_q)
    first = plan.uv_m[0][None]
    pen = arm.robot.description.pen
    assert pen is not None

    def lifted(q: NDArray[np.float64]) -> NDArray[np.float64]:
        """(depth, u, v) of the contact point, the spring half compressed (as `lift_m`)."""
        tip, axis = arm.pen(q, compression_m=pen.travel_m / 2)
        return board.to_board(tip + axis * pen.tip_radius_m)

    # as far off as the arm holds the pen over the first start, then APPROACH_OFF_M off
    q_far = pen_ik(arm, board, first, q0=plan.q[0], lift_m=APPROACH_FAR_M).q[0]
    q_off = pen_ik(arm, board, first, q0=q_far, lift_m=APPROACH_OFF_M).q[0]
    held = -float(lifted(q_off)[0])
    if held < lift_height(arm):  # not even as far off as a pen-up move
        raise RuntimeFailure(f"the pen cannot be held off the board before the first stroke "
                             f"(at most {held * 100:.1f} cm): no way to bring it there")

    def leg(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / APPROACH_STEP_RAD)))
        return np.asarray(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))

    # in steps of at most APPROACH_STEP_RAD, so the check sees every posture on the way
    to_off = np.concatenate([start[None], leg(start, q_far), leg(q_far, q_off)])
    if not _clear_of_board(arm, board, to_off):
        raise RuntimeFailure("the arm cannot come to the board from its start posture without "
                             "touching the board on the way (choose another --arm-start)")
    q = np.concatenate([to_off, leg(q_off, plan.q[0])[:-1]])
    contact = lifted(q)
    n = len(q)
    return PenPlan(np.concatenate([contact[:, 1:], plan.uv_m]),
                   np.concatenate([-contact[:, 0], plan.lift_m]),
                   np.concatenate([np.full(n, -1, dtype=np.int64), plan.stroke]),
                   np.concatenate([q, plan.q]), np.concatenate([np.ones(n, dtype=bool),
                                                               plan.reached]),
                   np.concatenate([np.zeros(n), plan.error_m]))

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
from robotlib.common.errors import BadInput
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

"""Step 9 of DESIGN.md §3: the controller drives a robot backend through the joint targets,
then stops (thesis 4.6.4).

Requires: the `Targets` (step 8) and a `RobotBackend` (by name from
`robotlib.backends.registry.BACKENDS`).
Provides: an `Execution`: the joints at every control step and when each target was met.

It commands each target in turn and steps the backend until every joint is within
``tolerance_rad`` of it or ``timeout_s`` passes, then moves on; after the last target it stops.
Joint limits and the speed limit are the backend's: commands outside the limits are clamped by
it and reported here. It never imports a simulator: it only knows `RobotBackend`.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.backends.base import RobotBackend
from robotlib.backends.registry import BACKENDS
from robotlib.backends.world import BoardPose, CollisionTrace, PenTrace
from robotlib.common.errors import BadInput
from robotlib.pipeline.records import Targets
from robotlib.robots import Arm


@dataclass(frozen=True)
class Execution:
    """What the robot did: the joints at every control step and when each target was met."""

    times_s: NDArray[np.float64]  # (S,) control step times
    measured: NDArray[np.float64]  # (S, J) joints at each step, radians
    commanded: NDArray[np.float64]  # (S, J) the target in force at each step
    step_target: NDArray[np.int64]  # (S,) the index of the target each step pursued
    reached: NDArray[np.float64]  # (M, J) joints when each target was met (or timed out)
    reached_in_time: NDArray[np.bool_]  # (M,)
    clamped_targets: tuple[int, ...]  # indices of targets that the backend clamped
    pen: PenTrace | None = None  # what the pen did on the board (backends that can draw)
    scene_rgb: NDArray[np.uint8] | None = None  # the robot at its board, after drawing
    # the links' contacts with the board and the robot's own body (backends with contact)
    collisions: CollisionTrace | None = None


def execute(backend: RobotBackend, targets: ArrayLike, dt_s: float = 1.0 / 30.0,
            tolerance_rad: float = np.radians(0.5), timeout_s: float = 3.0,
            on_step: Callable[[float, NDArray[np.float64]], None] | None = None) -> Execution:
    """Reach each target in turn; ``on_step(time, joints)`` sees every control step."""
    t = np.asarray(targets, dtype=float)
    if t.ndim != 2 or t.shape[1] != len(backend.joint_names) or len(t) == 0:
        raise BadInput(f"targets must be (M, {len(backend.joint_names)}), got {t.shape}")
    times, measured, commanded, step_target = [], [], [], []
    reached, in_time, clamped = [], [], []
    for i, target in enumerate(t):
        report = backend.command(target)
        if report.clamped:
            clamped.append(i)
        goal = report.accepted
        waited = 0.0
        while True:
            backend.step(dt_s)
            waited += dt_s
            q = backend.measured()
            times.append(backend.time_s)
            measured.append(q)
            commanded.append(goal)
            step_target.append(i)
            if on_step is not None:
                on_step(backend.time_s, q)
            done = np.max(np.abs(q - goal)) <= tolerance_rad
            if done or waited >= timeout_s:
                reached.append(q)
                in_time.append(bool(done))
                break
    return Execution(times_s=np.array(times), measured=np.array(measured),
                     commanded=np.array(commanded), step_target=np.array(step_target),
                     reached=np.array(reached),
                     reached_in_time=np.array(in_time), clamped_targets=tuple(clamped))


OpenBackend = Callable[[Arm, float | None, BoardPose | None],
                       AbstractContextManager[RobotBackend]]


def run_targets(backend_name: str, arm: Arm, targets: Targets, max_speed_rad_s: float,
                on_step: Callable[[float, NDArray[np.float64]], None] | None = None,
                board: BoardPose | None = None, open_backend: OpenBackend | None = None
                ) -> Execution:
    """Open the named backend for ``arm`` (with the drawing board, if one is given), or the
    one ``open_backend`` opens (a robot outside the process), start it at the first target,
    and reach them all; then take the pen's trace and a picture of the robot at its board,
    where the backend gives them."""
    opener = BACKENDS[backend_name].open if open_backend is None else open_backend
    with opener(arm, max_speed_rad_s, board) as backend:
        backend.reset(targets.q[0])
        ex = execute(backend, targets.q, on_step=on_step)
        scene = None
        if board is not None:
            eye, centre = scene_camera(board)
            scene = backend.scene_view(eye, centre, *SCENE_SIZE_PX)
        return replace(ex, pen=backend.pen_trace(), scene_rgb=scene,
                       collisions=backend.collision_trace())


SCENE_SIZE_PX = (640, 480)


def scene_camera(board: BoardPose) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A camera behind the robot's right shoulder and above it, looking at the board's centre
    (the thesis photographed its robot drawing from such a place, Figs. 4.23-4.25)."""
    centre = np.array(board.centre_m)
    back, right, up = board.axes  # into the board, the drawer's right, up
    return centre - 0.55 * back + 0.35 * right + 0.25 * up, centre

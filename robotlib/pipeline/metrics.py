"""Step 11 of DESIGN.md §3: everything the run measured, as `Metrics`, written as metrics.json
(DESIGN.md §8; the README says what each number means).

Requires: the perception, the joint trajectories (inverse models and closed form), the targets,
the execution and the drawing of a run, and its demonstration's ground truth where there is
some. Provides: `Metrics`, whose `to_json` is metrics.json; its parts are listed there.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.backends.world import BoardPose, CollisionTrace
from robotlib.log import Recovery
from robotlib.pipeline.drawing import Drawing
from robotlib.pipeline.execute import Execution
from vision.stick_figure import stick_error_deg


@dataclass(frozen=True)
class ErrorStats:
    mean: float | None
    rms: float | None

    @classmethod
    def of(cls, err_deg: ArrayLike) -> ErrorStats:
        e = np.asarray(err_deg, dtype=float)
        e = e[np.isfinite(e)]
        if e.size == 0:
            return cls(None, None)
        return cls(float(e.mean()), float(np.sqrt(np.mean(e**2))))


@dataclass(frozen=True)
class StickErrors:
    """Direction-angle errors (degrees) of stick figures against the true ones."""

    upper: ErrorStats
    lower: ErrorStats
    overall: ErrorStats
    frames: int

    @classmethod
    def of(cls, estimate: NDArray[np.float64], truth: NDArray[np.float64]) -> StickErrors:
        err = stick_error_deg(estimate, truth)
        return cls(ErrorStats.of(err[:, 0]), ErrorStats.of(err[:, 1]),
                   ErrorStats.of(err.reshape(-1)), int(len(err)))

    @classmethod
    def none(cls) -> StickErrors:
        empty = ErrorStats(None, None)
        return cls(empty, empty, empty, 0)


@dataclass(frozen=True)
class FrameCounts:
    total: int
    registration: int
    demonstration: int
    with_figure: int
    status: dict[str, int]
    markers_unseen: dict[str, int]  # by joint, frames its marker was missing or ambiguous


@dataclass(frozen=True)
class ReproductionMetrics:
    stick_error_deg: StickErrors
    targets: int
    targets_reached: int
    targets_clamped: int


@dataclass(frozen=True)
class InverseErrors:
    rms: float | None
    max: float | None
    per_joint_rms: list[float] | None
    against: str = "closed-form inverse on this run's perceived figures"

    @classmethod
    def of(cls, q: NDArray[np.float64], q_closed_form: NDArray[np.float64],
           frames: NDArray[np.bool_]) -> InverseErrors:
        err = np.degrees(np.abs(q - q_closed_form))[frames]
        if not err.size:
            return cls(None, None, None)
        return cls(float(np.sqrt(np.nanmean(err**2))), float(np.nanmax(err)),
                   np.sqrt(np.nanmean(err**2, axis=0)).tolist())


@dataclass(frozen=True)
class TrackingErrors:
    """How closely the joints followed the controller under gravity and the motors' effort
    limits (degrees, over all joints): at each target when the controller moved on, and at
    every control step against the motion of an ideal robot (no dynamics, the same speed
    limit) under the same commands."""

    at_targets: ErrorStats
    at_targets_max: float
    against_ideal: ErrorStats
    against_ideal_max: float

    @classmethod
    def of(cls, ex: Execution, targets_q: NDArray[np.float64],
           max_speed_rad_s: NDArray[np.float64]) -> TrackingErrors:
        last = np.flatnonzero(np.diff(np.append(ex.step_target, -1)) != 0)  # each target's end
        at = np.degrees(ex.reached - ex.commanded[last])  # against the accepted (clamped) target
        ideal = np.empty_like(ex.measured)
        q = np.asarray(targets_q[0], dtype=float)
        dt = np.diff(np.concatenate([[0.0], ex.times_s]))
        for k in range(len(ex.measured)):
            limit = max_speed_rad_s * dt[k]
            q = q + np.clip(ex.commanded[k] - q, -limit, limit)
            ideal[k] = q
        dev = np.degrees(ex.measured - ideal)
        return cls(ErrorStats.of(np.abs(at).reshape(-1)), float(np.abs(at).max()),
                   ErrorStats.of(np.abs(dev).reshape(-1)), float(np.abs(dev).max()))


@dataclass(frozen=True)
class Timing:
    """Per-stage cost: milliseconds per frame, or seconds for a whole stage."""

    render_ms_per_frame: float
    perception_ms_per_frame: float  # the mean over every frame perceived, registration
    # included (not over frames a damaged log lost)
    inverse_ms_per_frame: float
    postprocess_ms: float
    execution_s: float
    watch_s: float | None = None
    reproduce_s: float | None = None
    total_s: float | None = None
    perception_ms: dict[str, float] | None = None  # median and p95 after registration
    vision_tracking: dict[str, object] | None = None  # frames tracked / searched whole


BOARD_RULES = {
    "joints": "vertical plane fitted to the planned pen-tip points, spring half compressed",
    "path": "the scene's board (robotlib/scenes/imitation.toml), the figure placed in the "
            "region the pen reaches comfortably",
}


@dataclass(frozen=True)
class Metrics:
    """metrics.json.

    - ``perception.stick_error_deg``: the perceived stick figures against the true ones, per
      segment and overall, mean and RMS of the angle between direction vectors, over the
      demonstration frames with a figure;
    - ``reproduction.stick_error_deg``: the robot's executed figures (the forward model on the
      joints it reached at each target) against the true figures of the targets' frames;
    - ``drawing``: `robotlib.pipeline.drawing.Drawing`;
    - ``inverse.joint_error_deg``: the chosen inverse model against the closed form on the same
      figures;
    - ``execution``: how the joints tracked the controller (`TrackingErrors`), and the arm's
      collisions (`CollisionTrace.summary`: contacts of its links, other than the pen's tip on
      the board, with the board or its own body; null on a backend without contact);
    - ``timing``: per-stage cost.
    """

    config: dict[str, Any]
    frames: FrameCounts
    perception: StickErrors
    reproduction: ReproductionMetrics
    drawing: Drawing
    inverse: InverseErrors
    timing: Timing
    tracking: TrackingErrors | None = None  # how the executor followed its targets
    board: BoardPose | None = None  # the robot's board
    layout: dict[str, Any] | None = None  # where the program was planned on it (path, figure)
    log_recovery: Recovery | None = None  # a damaged log read: what was recovered
    replayed_from: str | None = None  # a replay: the log it read
    collisions: CollisionTrace | None = None  # the arm's contacts (None: no contact backend)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        d = self.drawing
        out: dict[str, Any] = {"config": self.config}
        if self.log_recovery is not None:
            out["log_recovery"] = self.log_recovery.to_json()
        out |= {
            "frames": asdict(self.frames),
            "perception": {"stick_error_deg": asdict(self.perception)},
            "reproduction": asdict(self.reproduction),
            "drawing": {"level": d.level, "drawn_from": d.drawn_from,
                        "demo_figure": d.demo_figure, "robot_figure": d.robot_figure,
                        **({} if d.true_figure is None else {"true_figure": d.true_figure}),
                        "reference": d.reference,
                        "shape_error": d.shape_error,
                        "perceived_shape_error": d.perceived_shape_error,
                        "plan_shape_error": d.plan_shape_error,
                        "loop_shape_error": d.loop_shape_error,
                        "figure_shape_errors": (None if d.figure_shape_errors is None
                                                else list(d.figure_shape_errors)),
                        "figure_shape_error_max": d.figure_shape_error_max,
                        "demo_class": d.demo_class,
                        "robot_class": d.robot_class, "closure": d.closure,
                        "demo_closure": d.demo_closure, "inked_fraction": d.inked_fraction,
                        "source": d.source, "no_drawing_reason": d.no_drawing_reason,
                        "pen": None if d.pen is None else asdict(d.pen),
                        "program": d.program, "program_text": d.program_text,
                        "layout": d.layout, "robot_program": d.robot_program,
                        "robot_program_text": d.robot_program_text,
                        "robot_layout": d.robot_layout,
                        **({} if d.true_program is None else {"true_program": d.true_program}),
                        "board": None if self.board is None else {
                            **self.board.describe(),
                            "rule": BOARD_RULES.get(d.level, BOARD_RULES["path"])},
                        **({} if self.layout is None else {"board_layout": self.layout})},
            "inverse": {"joint_error_deg": asdict(self.inverse)},
            **({} if self.tracking is None else {"execution": {"tracking_error_deg": {
                "rms": self.tracking.against_ideal.rms, "max": self.tracking.against_ideal_max,
                "mean": self.tracking.against_ideal.mean,
                "against": "an ideal robot's speed-limited motion under the same commands",
                "at_targets": {"rms": self.tracking.at_targets.rms,
                               "max": self.tracking.at_targets_max,
                               "against": "the commanded targets, when the controller moved "
                                          "on"}},
                "collisions": None if self.collisions is None
                else self.collisions.summary()}}),
            "timing": {k: v for k, v in asdict(self.timing).items() if v is not None},
        }
        out |= self.extra
        if self.replayed_from is not None:
            out["replayed_from"] = self.replayed_from
        return out

    def write(self, path: Path) -> None:
        path.write_text(json.dumps(self.to_json(), indent=2))

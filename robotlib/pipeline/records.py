"""The typed records handed from step to step (DESIGN.md §3): plain, frozen, no hidden state;
`robotlib steps` lists which step requires and which provides each.

Per frame: `Observation` (step 1: the camera frame and its camera, in simulation the ground
truth) -> `PerceivedFrame` (step 5's stick figure and status). Per run: `Observations` ->
`Perception` -> `InverseJoints` (step 6) -> `SmoothedJoints` (step 7) -> `Targets` (step 8),
and at the path and figure levels `HandPath`; then `robotlib.pipeline.execute.Execution`,
`robotlib.pipeline.drawing.Drawing` and `robotlib.pipeline.metrics.Metrics`.

Arrays are radians and metres; a frame without a figure is a row of NaN.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from robotlib.log.schema import CameraModel
from vision.blobs import Blob
from vision.camera import Camera
from vision.frame import YUV422Frame
from vision.markers import JOINTS, OK, Markers

REGISTERING = "registering"
INTERPOLATED = "interpolated"
ORACLE = "oracle"
LOST = "lost"  # a frame a damaged log lost: nothing to perceive


def _frozen(a: NDArray[np.float64] | Sequence[float]) -> NDArray[np.float64]:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class GroundTruth:
    """What the simulator knows of one frame (never seen by perception, except the oracle)."""

    demo_q: NDArray[np.float64]  # (4,) the demonstrator's joints, radians
    stick: NDArray[np.float64]  # (4,) the true stick figure (r1, q1, r2, q2)
    marker_positions_m: Mapping[str, NDArray[np.float64]] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Observation:
    """Step 1's output for frame ``index``: the camera frame (None where a source needs none)
    and its camera, the phase of the demonstration, and the ground truth in simulation."""

    index: int
    phase: str  # registration, transition or demonstration
    frame: YUV422Frame | None = None
    camera: Camera | None = None
    truth: GroundTruth | None = None
    camera_record: CameraModel | None = None  # the camera as the log records it
    lost: bool = False  # a frame a damaged log lost (no frame, no truth): see `LOST`
    time_s: float | None = None  # a live camera's: the robot's timestamp, from its first frame


@dataclass(frozen=True, eq=False)
class Observations:
    """Step 1's output for the run: its observations in frame order (rendered ahead, or as a
    camera or a log delivers them), the first ``n_register`` of them the registration."""

    frames: Iterable[Observation]
    n_frames: int  # 0 where the end is not known (a live camera)
    n_register: int
    rendered_s: Callable[[], float] = lambda: 0.0  # the rendering's cost so far
    progress_told: bool = False  # the frames were counted to the progress as they came


@dataclass(frozen=True, eq=False)
class PerceivedFrame:
    """Step 5's output for one frame: the figure (NaN when none) and why.

    ``status``: ``registering``, ``oracle``, ``interpolated`` (a short gap bridged), ``lost``
    (the frame was lost from a damaged log), or the estimator's (``ok``, flags such as
    ``ray_missed``, ``missing``, ``ambiguous``).
    """

    stick: NDArray[np.float64]  # (4,), NaN when no figure
    status: str
    seconds: float = 0.0  # time spent perceiving this frame
    markers: Markers | None = None  # None for the oracle
    blobs: tuple[Blob, ...] = ()  # the marker colours' blobs

    @property
    def has_figure(self) -> bool:
        return bool(np.all(np.isfinite(self.stick)))


@dataclass(frozen=True, eq=False)
class Perception:
    """The perceived sequence, one `PerceivedFrame` per demonstration frame."""

    frames: tuple[PerceivedFrame, ...]
    tracking: dict[str, object] | None = None  # the vision chain's window tracking counts
    segment_lengths: tuple[float, float] | None = None  # upper, lower arm as registered (only
    # the ratio is known); None for a source that registers nothing

    @property
    def sticks(self) -> NDArray[np.float64]:
        """(N, 4) stick figures, NaN rows where there is none."""
        if not self.frames:
            return np.zeros((0, 4))
        return np.array([p.stick for p in self.frames])

    @property
    def status_counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for p in self.frames:
            out[p.status] = out.get(p.status, 0) + 1
        return out

    @property
    def markers_unseen(self) -> dict[str, int]:
        """By joint, the frames in which its marker was missing or ambiguous (which marker the
        camera lost, not only that a figure was lost: e.g. the elbow hidden while the upper arm
        points away). Frames without markers (the oracle's, those a log lost) count for none."""
        out = dict.fromkeys(JOINTS, 0)
        for p in self.frames:
            if p.markers is not None:
                for joint, status in zip(JOINTS, p.markers.joint_status, strict=True):
                    out[joint] += status != OK
        return out

    @property
    def seconds(self) -> NDArray[np.float64]:
        return np.array([p.seconds for p in self.frames])


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """Joints per frame (N, J), radians, NaN rows for frames without joints."""

    names: tuple[str, ...]
    q: NDArray[np.float64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", _frozen(self.q))


@dataclass(frozen=True, eq=False)
class Targets:
    """Step 8's output: the joint targets (M, J) and the frame each was taken from."""

    names: tuple[str, ...]
    q: NDArray[np.float64]
    frames: NDArray[np.int64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", _frozen(self.q))
        f = np.array(self.frames, dtype=np.int64)
        f.setflags(write=False)
        object.__setattr__(self, "frames", f)


@dataclass(frozen=True, eq=False)
class SmoothedJoints(JointTrajectory):
    """Step 7's output: the moving average of the inverse model's joints."""


@dataclass(frozen=True, eq=False)
class InverseJoints:
    """Step 6's output: the inverse model's joints of the frames imitated, the closed form's
    on the same figures (the limit the model is measured against), and those figures."""

    joints: JointTrajectory
    closed_form: JointTrajectory
    sticks: NDArray[np.float64]  # (N, 4) the figures imitated, NaN rows elsewhere
    seconds: float  # the inverse model's time (the closed form's not counted)


@dataclass(frozen=True, eq=False)
class HandPath:
    """The demonstrator's wrist relative to the shoulder (N, 3), metres, body frame, NaN rows
    outside the performed frames (`robotlib.pipeline.goal.perceived_hand_path`)."""

    path_m: NDArray[np.float64]

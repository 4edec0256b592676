"""The records that motion sources hand on: named point trajectories and arm motions.

A reader (TRC, BVH, C3D) produces `PointTrajectories`: named 3-D points in metres, in the
recording's own frame, with times in seconds. Role resolution, the body frame and resampling
turn that into an `ArmMotion`: per frame, the unit directions of the right upper arm and forearm
in the demonstrator's body frame (x forward, y left, z up; DESIGN.md §4-§5). Scripted figures
produce an `ArmMotion` directly, with the wrist path on the board beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from vision.stick_figure import direction_to_rq


def _frozen(a: NDArray) -> NDArray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class PointTrajectories:
    """Named 3-D point trajectories from a recording.

    Attributes
    ----------
    times_s : (N,) strictly increasing sample times, seconds.
    names : the M point (marker or joint) names, in file order.
    points_m : (N, M, 3) positions in metres in the recording's frame; NaN where missing.
    rate_hz : the nominal sample rate stated by the file.
    source : where it came from (a path or a description).
    """

    times_s: NDArray[np.float64]
    names: tuple[str, ...]
    points_m: NDArray[np.float64]
    rate_hz: float
    source: str

    def __post_init__(self) -> None:
        t = _frozen(self.times_s)
        p = _frozen(self.points_m)
        if t.ndim != 1 or p.ndim != 3 or p.shape[0] != t.shape[0] or p.shape[2] != 3:
            raise BadInput(
                f"{self.source}: point trajectories need times (N,) and points (N, M, 3), "
                f"got {t.shape} and {p.shape}"
            )
        if p.shape[1] != len(self.names):
            raise BadInput(f"{self.source}: {p.shape[1]} point columns but {len(self.names)} names")
        if len(set(self.names)) != len(self.names):
            dup = sorted({n for n in self.names if self.names.count(n) > 1})
            raise BadInput(f"{self.source}: duplicate point names {dup}")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise BadInput(f"{self.source}: sample times must be finite and strictly increasing")
        object.__setattr__(self, "times_s", t)
        object.__setattr__(self, "points_m", p)
        object.__setattr__(self, "names", tuple(self.names))

    @property
    def n_frames(self) -> int:
        return int(self.times_s.shape[0])

    def point(self, name: str) -> NDArray[np.float64]:
        """The (N, 3) trajectory of one named point."""
        try:
            return self.points_m[:, self.names.index(name), :]
        except ValueError:
            raise BadInput(
                f"{self.source}: no point named {name!r}; available: {', '.join(self.names)}"
            ) from None


@dataclass(frozen=True, eq=False)
class ArmMotion:
    """The demonstrator's right-arm motion as absolute segment directions.

    Attributes
    ----------
    times_s : (N,) frame times, seconds, starting at 0, spaced 1/fps.
    upper : (N, 3) unit direction shoulder -> elbow, body frame (x forward, y left, z up).
    lower : (N, 3) unit direction elbow -> wrist, body frame.
    source : a path or a figure description.
    fps : the frame rate, frames per second.
    wrist_board_m : (N, 2) for scripted figures, the wrist on the board (u to the
        demonstrator's right, v up, metres from the board origin), NaN in frames where the hand
        is off the board (registration, transitions); None for recordings.
    registration_frames : how many leading frames hold the registration pose (the arm
        stretched out in the image plane, DESIGN.md §4); 0 if there are none.
    gap_filled : (N,) bool for recordings: True where the frame was interpolated across
        missing samples; None when nothing was missing or for scripted figures.
    """

    times_s: NDArray[np.float64]
    upper: NDArray[np.float64]
    lower: NDArray[np.float64]
    source: str
    fps: float
    wrist_board_m: NDArray[np.float64] | None = None
    registration_frames: int = 0
    gap_filled: NDArray[np.bool_] | None = None

    def __post_init__(self) -> None:
        t, u, lo = _frozen(self.times_s), _frozen(self.upper), _frozen(self.lower)
        n = t.shape[0]
        if t.ndim != 1 or u.shape != (n, 3) or lo.shape != (n, 3) or n == 0:
            raise BadInput(
                f"{self.source}: an arm motion needs times (N,), upper (N, 3) and lower (N, 3), "
                f"got {t.shape}, {u.shape}, {lo.shape}"
            )
        for name, d in (("upper", u), ("lower", lo)):
            if not np.all(np.isfinite(d)) or np.any(
                np.abs(np.linalg.norm(d, axis=1) - 1.0) > 1e-9
            ):
                raise BadInput(f"{self.source}: {name} directions must be finite unit vectors")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise BadInput(f"{self.source}: fps must be positive, got {self.fps}")
        object.__setattr__(self, "times_s", t)
        object.__setattr__(self, "upper", u)
        object.__setattr__(self, "lower", lo)
        if self.wrist_board_m is not None:
            w = _frozen(self.wrist_board_m)
            if w.shape != (n, 2):
                raise BadInput(f"{self.source}: wrist_board_m must be (N, 2), got {w.shape}")
            object.__setattr__(self, "wrist_board_m", w)
        if self.gap_filled is not None:
            g = np.array(self.gap_filled, dtype=bool)
            if g.shape != (n,):
                raise BadInput(f"{self.source}: gap_filled must be (N,), got {g.shape}")
            g.setflags(write=False)
            object.__setattr__(self, "gap_filled", g if g.any() else None)
        if not 0 <= int(self.registration_frames) <= n:
            raise BadInput(f"{self.source}: registration_frames must be in 0..{n}")

    @property
    def n_frames(self) -> int:
        return int(self.times_s.shape[0])

    def stick(self) -> NDArray[np.float64]:
        """The stick figures (N, 4): r1, q1, r2, q2 in radians (DESIGN.md §4)."""
        return np.concatenate([direction_to_rq(self.upper), direction_to_rq(self.lower)], axis=1)

    def joint_points(
        self, upper_arm_m: float, forearm_m: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Elbow and wrist (each (N, 3), metres) relative to the shoulder, for given lengths."""
        elbow = upper_arm_m * self.upper
        return elbow, elbow + forearm_m * self.lower

"""The demonstrator's motion sources: recorded human motion and scripted figures (DESIGN.md §5).

A recording (TRC, BVH or C3D) is read into named point trajectories; the right shoulder, elbow
and wrist and the body-frame points are found by role; the arm directions are expressed in the
performer's body frame (x forward, y left, z up) and resampled to the camera's rate. A scripted
figure (`make_figure`) gives the same `ArmMotion` record from two-segment inverse kinematics.
`with_registration` prepends the stretched-arm frames that perception registers on.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TypedDict, Unpack

from robotlib.common.errors import BadInput
from robotlib.motion.body_frame import arm_directions_in_body, body_axes
from robotlib.motion.bvh import parse_bvh, read_bvh
from robotlib.motion.c3d import parse_c3d, read_c3d
from robotlib.motion.figures import (
    FIGURES,
    ArmGeometry,
    Board,
    FigureSpec,
    figure_path,
    make_figure,
    parse_figure_spec,
    two_segment_ik,
)
from robotlib.motion.records import ArmMotion, PointTrajectories
from robotlib.motion.registration import REGISTRATION_FRAMES, slerp, with_registration
from robotlib.motion.resample import (
    DEFAULT_FPS,
    DEFAULT_MAX_GAP_S,
    DEFAULT_MIN_VALID_FRACTION,
    resample_directions,
)
from robotlib.motion.roles import ROLES, RoleMap, parse_role_spec, resolve_roles, role_points
from robotlib.motion.trc import parse_trc, read_trc
from robotlib.motion.world_frame import FRAMES, arm_directions_in_world

#: The demonstrator puppet's upper arm and forearm (`ArmGeometry`, DESIGN.md §5).
DEMONSTRATOR_SEGMENTS_M = (ArmGeometry.upper_arm_m, ArmGeometry.forearm_m)
READERS = {".trc": read_trc, ".bvh": read_bvh, ".c3d": read_c3d}


def check_motion_path(path: str | Path) -> str:
    """A motion file's extension (its format), if it is a file of a known format; else
    BadInput."""
    ext = Path(path).suffix.lower()
    if ext not in READERS:
        raise BadInput(
            f"{path}: unknown motion file type {ext or '(none)'!r}; "
            f"supported: {', '.join(READERS)}"
        )
    if not Path(path).is_file():
        raise BadInput(f"{path}: no such file")
    return ext


def read_points(path: str | Path) -> PointTrajectories:
    """Read a motion file's named point trajectories, choosing the reader by extension."""
    return READERS[check_motion_path(path)](path)


def arm_motion_from_points(
    traj: PointTrajectories,
    markers: Mapping[str, str] | str | None = None,
    fps: float = DEFAULT_FPS,
    *,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    min_valid_fraction: float = DEFAULT_MIN_VALID_FRACTION,
    phase_s: float = 0.0,
    frame: str = "body",
    segments_m: tuple[float, float] = DEMONSTRATOR_SEGMENTS_M,
) -> ArmMotion:
    """Point trajectories -> arm directions resampled to ``fps``, the first frame ``phase_s``
    after the first valid sample (`resample_directions`).

    ``frame`` is ``body`` (the arm's posture in the torso frame of each sample,
    `body_frame`) or ``world`` (the puppet's arm of ``segments_m`` with its hand where the
    recorded hand went, in the performer's stance, `world_frame`).
    """
    if frame not in FRAMES:
        raise BadInput(f"unknown motion frame {frame!r}; choose one of {', '.join(FRAMES)}")
    roles = resolve_roles(traj.names, markers, source=traj.source)
    pts = role_points(traj, roles)
    if frame == "world":
        upper, lower = arm_directions_in_world(pts, segments_m=segments_m, source=traj.source)
    else:
        upper, lower = arm_directions_in_body(pts)
    times, upper, lower, gap_filled = resample_directions(
        traj.times_s,
        upper,
        lower,
        fps,
        max_gap_s=max_gap_s,
        min_valid_fraction=min_valid_fraction,
        source=traj.source,
        phase_s=phase_s,
    )
    return ArmMotion(
        times,
        upper,
        lower,
        f"{traj.source} [{roles.describe()}]" + (" world frame" if frame == "world" else ""),
        float(fps),
        gap_filled=gap_filled,
    )


class MotionOptions(TypedDict, total=False):
    """`load_motion`'s keyword options, as `arm_motion_from_points` takes them."""

    max_gap_s: float
    min_valid_fraction: float
    phase_s: float
    frame: str
    segments_m: tuple[float, float]


def load_motion(path: str | Path, markers: Mapping[str, str] | str | None = None,
                fps: float = DEFAULT_FPS, **options: Unpack[MotionOptions]) -> ArmMotion:
    """Load a recorded motion (.trc, .bvh, .c3d) as an `ArmMotion` at ``fps``; ``options`` as
    `arm_motion_from_points` takes them (phase, frame ``body`` or ``world``, ...).

    ``markers`` overrides role names: a mapping or a ``"ROLE=NAME,..."`` string (roles:
    right_shoulder, right_elbow, right_wrist, left_shoulder, pelvis).
    """
    return arm_motion_from_points(read_points(path), markers, fps, **options)


__all__ = [
    "DEFAULT_FPS",
    "DEMONSTRATOR_SEGMENTS_M",
    "FIGURES",
    "FRAMES",
    "READERS",
    "REGISTRATION_FRAMES",
    "ROLES",
    "ArmGeometry",
    "ArmMotion",
    "Board",
    "FigureSpec",
    "MotionOptions",
    "PointTrajectories",
    "RoleMap",
    "arm_directions_in_body",
    "arm_motion_from_points",
    "body_axes",
    "figure_path",
    "load_motion",
    "make_figure",
    "parse_bvh",
    "parse_c3d",
    "parse_figure_spec",
    "parse_role_spec",
    "parse_trc",
    "read_bvh",
    "read_c3d",
    "read_points",
    "read_trc",
    "resample_directions",
    "resolve_roles",
    "role_points",
    "slerp",
    "two_segment_ik",
    "with_registration",
]

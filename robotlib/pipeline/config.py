"""The main job's configuration, checked when it is built: an unknown name or a bad number is a
`BadInput` (exit 2) before any work is done.

Every variant is a name looked up in its step's registry: the perception method
(`robotlib.pipeline.stick_figure_step.SOURCES`), the inverse model (`robotlib.pipeline.inverse.
INVERSE_MODELS`), the backend (`robotlib.backends.registry.BACKENDS`). The recorded form of a
configuration (`to_json`) goes into the perception log's metadata, so that a replay knows how the
log was made.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from robotlib.backends.registry import BACKENDS
from robotlib.backends.scene import arm_posture, default_scene, robot_board
from robotlib.backends.world import BoardPose
from robotlib.common.errors import BadInput
from robotlib.common.input_files import check_input_file
from robotlib.motion import FRAMES as MOTION_FRAMES
from robotlib.motion import check_motion_path
from robotlib.motion.figures import FIGURES
from robotlib.motion.program import parse_program
from robotlib.pipeline.inverse import INVERSE_MODELS
from robotlib.pipeline.stick_figure_step import SOURCES
from robotlib.robots import load_robot

IMITATORS = ("nao", "nao-v32", "nao-v5")  # robots with the Nao's four-joint right arm
#: What the robot imitates (DESIGN.md §14): the arm's posture (the thesis's way), the hand's
#: path on the drawing plane, or the figure that path makes.
JOINTS, PATH, FIGURE = "joints", "path", "figure"
LEVELS = (JOINTS, PATH, FIGURE)


def default_motion_frame(level: str, *, recording: bool) -> str:
    """The frame a recording is read in unless told (`--motion-frame`): the world at the path
    and figure levels, the body at the joints level and for a scripted figure.

    A drawing is made in the world, not in the torso, which turns and carries the shoulder
    (`robotlib.motion.world_frame`). The joints level copies the arm's posture, which the body
    frame keeps. Measured on the 55 UTD clips' true hand paths at 8 sampling phases
    (`python -m robotlib.gesture.evaluate --phases 8 --motion-frame {body,world}`): 437 of 440
    readings as the action's figure in the world frame, 414 in the body frame (README).
    """
    return "world" if recording and level in (PATH, FIGURE) else "body"


#: The camera rates a run accepts, frames per second. Below 1 fps the thesis's 5-frame moving
#: average (robotlib.pipeline.smooth.WINDOW) spans more than 5 s, most of a scripted figure, and
#: a 1e-9 fps frame period does not fit a log's 64-bit nanosecond times; 240 fps is the top
#: rate of common high-speed camera modes (the Nao's runs at 15 or 30), and every frame is
#: rendered, so the cost of a run grows with it.
MIN_FPS = 1.0
MAX_FPS = 240.0


@dataclass(frozen=True)
class ImitationConfig:
    figure: str | None = "circle"  # a scripted figure (robotlib.motion.figures.FIGURES), or
    # a program of them (robotlib.motion.program.parse_program: "circle*3", "line-left,circle")
    motion_path: Path | None = None  # or a recorded motion (.bvh, .c3d, .trc)
    more_motions: tuple[Path, ...] = ()  # recordings done after ``motion_path``, one after
    # another (robotlib.motion.program.compose_motions)
    rest_between: bool = True  # a scripted program's arm rests between two figures
    markers: str | None = None  # ROLE=NAME,... for recordings
    perception: str = "perspective"
    robot: str = "nao"
    backend: str = "pybullet"
    inverse: str = "nets"
    seed: int = 0
    colour_table: Path | None = None
    inverse_models: Path | None = None
    max_speed_deg_s: float = 90.0  # the controller's joint speed limit
    target_step: int = 3  # every k-th smoothed frame becomes a target
    fps: float | None = None  # the camera's frame rate; None: the scene's (`camera_fps` of
    # robotlib/scenes/imitation.toml, whose [recording] table has the rate for recordings)
    noise_sigma: float = 2.0  # camera noise on Y and on U/V, 8-bit code values
    level: str = "auto"  # what is imitated (LEVELS); auto: figure for a recording, else joints
    # (the thesis)
    from_rest: bool = False  # a scripted figure starts and ends with the arm hanging
    phase: float = 0.0  # where a recording's first camera frame falls after its first sample,
    # as a fraction of a frame (0 <= phase < 1): chance for a real camera, and at 15 fps it can
    # decide what a three-frame swipe looks like
    board_offset_m: float = 0.0  # the robot's board stands this much further along its normal
    # (away from the robot; negative: towards it) than where the plan put it, unknown to the
    # plan: a misplaced board (out of reach: no ink; in the arm's path: collisions)
    board: str = "default"  # the robot's board at the path and figure levels: a named board
    # of the scene file (robotlib.backends.scene.board_names), changed by the options below
    board_size_m: tuple[float, float] | None = None  # its width and height
    board_distance_m: float | None = None  # its centre's x in V (ahead of the torso)
    board_height_m: float | None = None  # its centre's z in V
    board_tilt_deg: float | None = None  # tilted back about u: 0 vertical, 90 a table
    board_keep_out: tuple[tuple[float, float, float, float], ...] | None = None  # u0, v0,
    # u1, v1 rectangles of the board never drawn in
    arm_start: str | None = None  # where the robot's arm starts at the path and figure levels:
    # a posture of the scene file or joint degrees (robotlib.backends.scene.arm_posture); None:
    # at the pen plan's first target
    motion_frame: str = "auto"  # the recorded arm's frame (robotlib.motion.FRAMES): body, its
    # posture in the torso of each sample; world, the hand where it went, in the stance; auto:
    # `default_motion_frame` of the level

    def __post_init__(self) -> None:
        if self.figure is not None and self.figure not in FIGURES:
            parse_program(self.figure)
        object.__setattr__(self, "more_motions", tuple(Path(p) for p in self.more_motions))
        if self.more_motions and self.motion_path is None:
            raise BadInput("recordings to compose follow a first --motion")
        if not isinstance(self.rest_between, bool):
            raise BadInput(f"rest_between is true or false, got {self.rest_between!r}")
        if self.fps is None:
            object.__setattr__(self, "fps", default_scene(
                recording=self.motion_path is not None).camera_fps)
        if self.level == "auto":
            object.__setattr__(self, "level", "figure" if self.motion_path is not None
                               else "joints")
        if not isinstance(self.from_rest, bool):
            raise BadInput(f"from_rest is true or false, got {self.from_rest!r}")
        if self.from_rest and self.motion_path is not None:
            raise BadInput("--from-rest applies to a scripted figure: a recording shows its "
                           "own rest")
        if isinstance(self.phase, bool) or not isinstance(self.phase, int | float) or not (
                math.isfinite(self.phase) and 0.0 <= self.phase < 1.0):
            raise BadInput(f"--phase is a fraction of a frame, 0 <= phase < 1, got "
                           f"{self.phase!r}")
        if self.phase and self.motion_path is None:
            raise BadInput("--phase applies to a --motion recording: a scripted figure is made "
                           "at the camera's frames")
        if self.level not in LEVELS:
            raise BadInput(f"unknown imitation level {self.level!r}; choose one of "
                           f"{', '.join(LEVELS)}")
        if self.motion_frame == "auto":
            object.__setattr__(self, "motion_frame", default_motion_frame(
                self.level, recording=self.motion_path is not None))
        if self.motion_frame not in MOTION_FRAMES:
            raise BadInput(f"unknown motion frame {self.motion_frame!r}; choose one of "
                           f"{', '.join(MOTION_FRAMES)}")
        if self.motion_frame != "body" and self.motion_path is None:
            raise BadInput("--motion-frame applies to a --motion recording: a scripted figure "
                           "is made in the puppet's own frame")
        SOURCES.check(self.perception)
        INVERSE_MODELS.check(self.inverse)
        BACKENDS.check(self.backend)
        if self.robot not in IMITATORS:
            raise BadInput(f"robot {self.robot!r} cannot imitate (it needs the Nao's right "
                           f"arm); choose one of {', '.join(IMITATORS)}")
        load_robot(self.robot)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise BadInput(f"a seed is a whole number >= 0, got {self.seed!r}")
        for name, option, low in (("noise_sigma", "--noise", 0.0),
                                  ("max_speed_deg_s", "the joint speed limit", None),
                                  ("fps", "--fps (the camera's frame rate)", None)):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not math.isfinite(value) or (
                    value < low if low is not None else value <= 0):
                bound = f">= {low:g}" if low is not None else "> 0"
                raise BadInput(f"{option} must be a finite number {bound}, got {value!r}")
        if not MIN_FPS <= self.camera_fps <= MAX_FPS:
            raise BadInput(f"--fps (the camera's frame rate) must be {MIN_FPS:g}..{MAX_FPS:g} "
                           f"frames per second, got {self.camera_fps:g}")
        offset = self.board_offset_m
        if isinstance(offset, bool) or not isinstance(offset, int | float) or not math.isfinite(
                offset):
            raise BadInput(f"--board-offset-m must be a finite number of metres, got {offset!r}")
        self._check_board()
        if int(self.target_step) != self.target_step or self.target_step < 1:
            raise BadInput(f"target_step must be a whole number >= 1, got {self.target_step!r}")

    def _check_board(self) -> None:
        """The board options as tuples (a recorded configuration has lists), checked by
        building the board; they apply at the path and figure levels only."""
        for name in ("board_size_m", "board_keep_out"):
            value = getattr(self, name)
            if value is not None and not isinstance(value, list | tuple):
                raise BadInput(f"--{name.replace('_', '-')} is a list of numbers, got "
                               f"{value!r}")
        if self.board_size_m is not None:
            object.__setattr__(self, "board_size_m", tuple(self.board_size_m))
        if self.board_keep_out is not None:
            if not all(isinstance(k, list | tuple) for k in self.board_keep_out):
                raise BadInput(f"--board-keep-out is rectangles U0,V0,U1,V1, got "
                               f"{self.board_keep_out!r}")
            object.__setattr__(self, "board_keep_out",
                               tuple(tuple(k) for k in self.board_keep_out))
        if not isinstance(self.board, str):
            raise BadInput(f"--board is a board's name, got {self.board!r}")
        changed = self.board != "default" or any(getattr(self, n) is not None for n in (
            "board_size_m", "board_distance_m", "board_height_m", "board_tilt_deg",
            "board_keep_out"))
        _ = self.robot_board  # built, to check the options
        if self.arm_start is not None:
            if not isinstance(self.arm_start, str):
                raise BadInput(f"--arm-start is a posture's name or joint degrees, got "
                               f"{self.arm_start!r}")
            _ = self.start_q
            if self.level == JOINTS:
                raise BadInput("--arm-start applies at the path and figure levels (the joints "
                               "level starts at its first posture)")
        if changed and self.level == JOINTS:
            raise BadInput("the board options apply at the path and figure levels (the joints "
                           "level puts its board where the joints take the pen)")

    @property
    def start_q(self) -> tuple[float, ...] | None:
        """The arm's start posture (radians), or None: at the pen plan's first target."""
        if self.arm_start is None:
            return None
        limits = load_robot(self.robot).arm("right").limits
        return arm_posture(self.arm_start, [(float(a), float(b)) for a, b in limits])

    @property
    def robot_board(self) -> BoardPose:
        """The robot's board at the path and figure levels (`robotlib.backends.scene.
        robot_board` of the board options)."""
        return robot_board(self.board, self.board_size_m, self.board_distance_m,
                           self.board_height_m, self.board_tilt_deg, self.board_keep_out)

    def check_files(self, motion: bool = True) -> ImitationConfig:
        """Raise BadInput unless the files this run reads exist (``motion``: the recording
        too; a replay reads its frames from the log instead). Returns self."""
        if motion:
            for path in self.motion_paths:
                if os.path.lexists(path):  # what is there, then its format
                    check_input_file(path, "--motion")
                check_motion_path(path)
        for name in ("colour_table", "inverse_models"):
            path = getattr(self, name)
            if path is not None:
                check_input_file(path, f"--{name.replace('_', '-')}")
        return self

    @property
    def camera_fps(self) -> float:
        """The camera's frame rate, frames per second (`fps`, resolved when built)."""
        assert self.fps is not None
        return float(self.fps)

    @property
    def motion_paths(self) -> tuple[Path, ...]:
        """The recordings, in the order done (none for a scripted figure)."""
        return () if self.motion_path is None else (self.motion_path, *self.more_motions)

    @property
    def name(self) -> str:
        """The demonstration's name: the figure (program) or the motion files', joined by +."""
        return self.figure or (" + ".join(p.name for p in self.motion_paths)
                               if self.motion_path else "replay")

    @property
    def inverse_workspace(self) -> str:
        """The nets' workspace: recordings leave the drawing workspace the thesis's nets were
        trained on."""
        return "wide" if self.motion_path is not None else "drawing"

    def to_json(self) -> str:
        d = asdict(self)
        d["more_motions"] = [str(p) for p in self.more_motions]
        return json.dumps({k: str(v) if isinstance(v, Path) else v for k, v in d.items()},
                          sort_keys=True)

    @classmethod
    def from_json(cls, text: str, where: str) -> ImitationConfig:
        """A configuration as `to_json` wrote it; unknown keys are left out."""
        try:
            d: dict[str, Any] = json.loads(text)
            if not isinstance(d, dict):
                raise TypeError("not an object")
        except (json.JSONDecodeError, TypeError) as exc:
            raise BadInput(f"{where}: the recorded configuration is unreadable ({exc})"
                           ) from None
        known = {f.name for f in fields(cls)}
        d.setdefault("motion_frame", "body")  # a log from before the world frame: the body's
        for k in ("motion_path", "colour_table", "inverse_models"):
            if d.get(k) is not None:
                d[k] = Path(d[k])
        if isinstance(d.get("more_motions"), list):
            d["more_motions"] = tuple(Path(p) for p in d["more_motions"])
        try:
            return cls(**{k: v for k, v in d.items() if k in known})
        except TypeError as exc:
            raise BadInput(f"{where}: the recorded configuration is unreadable ({exc})"
                           ) from None

"""The grid of an evaluation: demonstrations x level x perception x robot x inverse x backend x
camera rate x sampling phase x seed, each combination a `Cell` with a stable id (DESIGN.md §16).

`build` checks every name by the registries the main job uses (an unknown one is a `BadInput`
naming the known ones; ``all`` stands for every registered name); the demonstrations are
recorded motions (glob patterns, each of which must match a file) or scripted figures. A cell's
id is made of its parameters only, so the same command gives the same ids (what ``--resume``
relies on): `Cell` shows how.
"""

from __future__ import annotations

import glob
import itertools
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from robotlib.backends.registry import BACKENDS
from robotlib.backends.scene import board_names, default_scene
from robotlib.common.errors import BadInput
from robotlib.motion.figures import FIGURES
from robotlib.motion.program import parse_program
from robotlib.pipeline.config import (
    IMITATORS,
    LEVELS,
    MAX_FPS,
    MIN_FPS,
    ImitationConfig,
    default_motion_frame,
)
from robotlib.pipeline.inverse import INVERSE_MODELS
from robotlib.pipeline.stick_figure_step import SOURCES
from robotlib.robots import load_robot

ALL = "all"
COMPOSE = "+"  # recordings done one after another: their paths joined by it (`--motions A+B`)
#: ``--compose``'s kinds: every two recordings of different actions by the same subject in the
#: same trial, once each, in the order given; each recording three times.
PAIRS, TRIPLES = "pairs", "triples"
COMPOSITIONS = (PAIRS, TRIPLES)
#: The grid's dimensions besides the demonstration and the seed, which a summary groups by: in
#: the order of a cell id, then the camera rate (the rate the cells ran at).
DIMENSIONS = ("level", "perception", "robot", "inverse", "backend", "fps", "board")
#: The main job's defaults (`ImitationConfig`), which a grid's dimensions default to.
DEFAULTS: dict[str, Any] = {f.name: f.default for f in fields(ImitationConfig)}
_UNSAFE = re.compile(r"[^A-Za-z0-9_+-]+")


@dataclass(frozen=True)
class Cell:
    """One imitation run of the grid: plain values only (it travels to a worker as JSON).

    >>> Cell("figure", "circle", "joints", "oracle", "nao", "nets", "kinematic", 3).id
    'circle.joints.oracle.nao.nets.kinematic.s3'

    A camera rate given explicitly (``--fps``) is part of the demonstration's name in the id; left
    out, a cell runs at the scene's rate for its demonstration and its id has none:

    >>> Cell("figure", "circle", "joints", "oracle", "nao", "nets", "kinematic", 3, fps=30.0).id
    'circle-30fps.joints.oracle.nao.nets.kinematic.s3'

    A recording read at a sampling phase other than 0 (``--phases``) has it in the name too, like a
    seed a repetition of the same demonstration:

    >>> Cell("motion", "/d/a1_s1_t4.trc", "figure", "perspective", "nao", "nets", "pybullet", 0,
    ...      phase=0.25).id
    'a1_s1_t4-ph0p25.figure.perspective.nao.nets.pybullet.s0'

    A recording's arm frame is named only where it is not the level's default (the world at the
    path and figure levels, `robotlib.pipeline.config.default_motion_frame`):

    >>> Cell("motion", "/d/a1_s1_t4.trc", "figure", "perspective", "nao", "nets", "pybullet", 0,
    ...      motion_frame="body").id
    'a1_s1_t4-body.figure.perspective.nao.nets.pybullet.s0'
    """

    source: str  # "figure" or "motion"
    demo: str  # the figure's name, or the motion file's absolute path
    level: str
    perception: str
    robot: str
    inverse: str
    backend: str
    seed: int
    noise_sigma: float = float(DEFAULTS["noise_sigma"])
    markers: str | None = None  # ROLE=NAME,... for recordings
    write_log: bool = False  # keep the perception log (perception.mcap) of the cell
    from_rest: bool = False  # a scripted figure starts and ends with the arm hanging
    fps: float | None = None  # the camera's frame rate; None: the scene's for the demonstration
    phase: float = 0.0  # where a recording's first frame falls, a fraction of a frame
    motion_frame: str = "auto"  # a recording's arm: its posture (body), its hand (world), or
    # the level's default (auto: `robotlib.pipeline.config.default_motion_frame`)
    board: str = "default"  # the robot's named board (robotlib.backends.scene.board_names)

    @property
    def camera_fps(self) -> float:
        """The rate the cell runs at: its own, or the scene's for its demonstration
        (`robotlib.pipeline.config.ImitationConfig.fps`)."""
        return self.fps if self.fps is not None else default_scene(
            recording=self.source == "motion").camera_fps

    @property
    def frame(self) -> str:
        """The arm frame the cell runs in: its own, or the level's default."""
        if self.motion_frame != "auto":
            return self.motion_frame
        return default_motion_frame(self.level, recording=self.source == "motion")

    @property
    def motion_paths(self) -> tuple[Path, ...]:
        """A motion cell's recordings, in the order done (`COMPOSE` joins them in ``demo``)."""
        return tuple(Path(p) for p in self.demo.split(COMPOSE)) if self.source == "motion" \
            else ()

    @property
    def demo_name(self) -> str:
        """The figure's (program's) name, or the motion files' stems joined by ``+``."""
        return self.demo if self.source == "figure" else COMPOSE.join(
            p.stem for p in self.motion_paths)

    @property
    def id(self) -> str:
        name = _UNSAFE.sub("-", self.demo_name).strip("-.") or "motion"
        if self.from_rest:
            name += "-from-rest"
        if self.fps is not None:
            name += "-" + f"{self.fps:g}".replace(".", "p") + "fps"
        if self.phase:
            name += "-ph" + f"{self.phase:.4g}".replace(".", "p")
        if self.frame != default_motion_frame(self.level, recording=self.source == "motion"):
            name += "-" + self.frame
        if self.board != "default":
            name += "-on-" + _UNSAFE.sub("-", self.board)
        return ".".join([name, self.level, self.perception, self.robot, self.inverse,
                         self.backend, f"s{self.seed}"])

    @property
    def group(self) -> tuple[str, ...]:
        """The parameters a summary groups by (all but the demonstration and the seed)."""
        return tuple(str(self.camera_fps if d == "fps" else getattr(self, d))
                     for d in DIMENSIONS)

    def config(self) -> ImitationConfig:
        """The main job's configuration of this cell (checked when built)."""
        motion = self.source == "motion"
        paths = self.motion_paths
        return ImitationConfig(
            figure=None if motion else self.demo,
            motion_path=paths[0] if motion else None, more_motions=paths[1:],
            markers=self.markers,
            perception=self.perception, robot=self.robot, backend=self.backend,
            inverse=self.inverse, seed=self.seed, noise_sigma=self.noise_sigma,
            level=self.level, from_rest=self.from_rest, fps=self.fps, phase=self.phase,
            motion_frame=self.motion_frame, board=self.board)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Cell:
        known = {f.name for f in fields(cls)}
        d = {"motion_frame": "body", **d}  # a cell from before the world frame: the body's
        return cls(**{k: v for k, v in d.items() if k in known})

    def same_run(self, other: Cell) -> bool:
        """Whether the two give the same results (keeping the log or not does not count; a
        frame left to the level's default is that frame)."""
        a, b = self.to_json(), other.to_json()
        for d, cell in ((a, self), (b, other)):
            d.pop("write_log")
            d["motion_frame"] = cell.frame
        return a == b


def names(option: str, text: str | None, known: Sequence[str], default: str) -> list[str]:
    """A comma-separated list of names (``all``: every known one), each checked, duplicates
    dropped; ``default`` when ``text`` is None."""
    if text is None:
        return [default]
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise BadInput(f"{option} needs at least one name; choose from {', '.join(known)}")
    out: list[str] = []
    for item in items:
        expanded = list(known) if item == ALL else [item]
        for name in expanded:
            if name not in known:
                raise BadInput(f"{option}: unknown name {name!r}; choose from "
                               f"{', '.join(known)} (or {ALL})")
            if name not in out:
                out.append(name)
    return out


def robots() -> tuple[str, ...]:
    """The robots that can imitate, one name per model (aliases left out)."""
    seen: dict[str, str] = {}
    for name in IMITATORS:
        seen.setdefault(load_robot(name).name, name)
    return tuple(seen.values())


def seeds(text: str | None) -> list[int]:
    """``"0,1,2"`` or ranges ``"0-9"`` (both ends included) -> seeds, duplicates dropped."""
    if text is None:
        return [int(DEFAULTS["seed"])]
    out: list[int] = []
    for item in (t.strip() for t in text.split(",")):
        m = re.fullmatch(r"(\d+)(?:-(\d+))?", item)
        if m is None:
            raise BadInput(f"--seeds: {item!r} is not a seed (a whole number >= 0) or a range "
                           "A-B")
        lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
        if hi < lo:
            raise BadInput(f"--seeds: the range {item!r} is empty")
        out.extend(s for s in range(lo, hi + 1) if s not in out)
    return out


def rates(text: str | None) -> list[float | None]:
    """``"15,30"`` -> camera rates, frames per second, each in MIN_FPS..MAX_FPS, duplicates
    dropped; ``[None]`` (the scene's rate) when ``text`` is None."""
    if text is None:
        return [None]
    out: list[float | None] = []
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise BadInput("--fps needs at least one frame rate")
    for item in items:
        try:
            value = float(item)
        except ValueError:
            raise BadInput(f"--fps: {item!r} is not a frame rate (a number)") from None
        if not (math.isfinite(value) and MIN_FPS <= value <= MAX_FPS):
            raise BadInput(f"--fps: a frame rate is {MIN_FPS:g}..{MAX_FPS:g} frames per "
                           f"second, got {item!r}")
        if value not in out:
            out.append(value)
    return out


def phases(count: int | None) -> list[float]:
    """``count`` evenly spaced sampling phases of a frame, 0, 1/count, ...; ``[0.0]`` for
    None."""
    if count is None:
        return [0.0]
    if isinstance(count, bool) or int(count) != count or count < 1:
        raise BadInput(f"--phases: a count of phases is a whole number >= 1, got {count!r}")
    return [k / int(count) for k in range(int(count))]


def _natural(path: str) -> list[Any]:
    """Sort key: digits as numbers (a2 before a10)."""
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path)]


def motion_files(patterns: Iterable[str]) -> list[str]:
    """The files the glob patterns match (absolute, in natural order, each once); a pattern
    that matches no file is a BadInput. A pattern of terms joined by ``+`` is a composition:
    each term one file (a pattern that matches exactly one), the paths joined by ``+``."""
    out: list[str] = []
    for pattern in patterns:
        if COMPOSE in pattern:
            terms = [motion_files([t]) for t in pattern.split(COMPOSE)]
            for t, found in zip(pattern.split(COMPOSE), terms, strict=True):
                if len(found) != 1:
                    raise BadInput(f"--motions {pattern!r}: {t!r} matches {len(found)} files; "
                                   "each term of a composition names one")
            joined = COMPOSE.join(f[0] for f in terms)
            if joined not in out:
                out.append(joined)
            continue
        found = sorted((str(Path(p).resolve()) for p in glob.glob(str(Path(pattern).expanduser()),
                                                                   recursive=True)
                        if not Path(p).is_dir()), key=_natural)
        if not found:
            raise BadInput(f"--motions {pattern!r} matches no file")
        out.extend(p for p in found if p not in out)
    return out


def _subject_trial(path: str) -> tuple[str, str] | None:
    m = re.match(r"^a\d+_(s\d+)_(t\d+)$", Path(path).stem)
    return (m.group(1), m.group(2)) if m else None


def compositions(files: Sequence[str], kinds: str) -> list[str]:
    """``--compose``: from recordings named like UTD-MHAD's (``a9_s1_t2``), every pair of two
    of different actions by the same subject in the same trial, once, in the order the files
    are given (``pairs``),
    and each recording three times (``triples``); a comma-separated list of kinds."""
    chosen = names("--compose", kinds, COMPOSITIONS, PAIRS)
    out: list[str] = []
    for f in files:
        if COMPOSE in f or _subject_trial(f) is None:
            raise BadInput(f"--compose needs recordings named ACTION_SUBJECT_TRIAL (a9_s1_t2), "
                           f"got {Path(f).name}")
    if PAIRS in chosen:
        out += [COMPOSE.join((a, b)) for i, a in enumerate(files) for b in files[i + 1:]
                if _subject_trial(a) == _subject_trial(b)
                and Path(a).stem.split("_")[0] != Path(b).stem.split("_")[0]]
    if TRIPLES in chosen:
        out += [COMPOSE.join((f, f, f)) for f in files]
    if not out:
        raise BadInput("--compose: the recordings make no composition (pairs need two actions "
                       "by the same subject in the same trial)")
    return out


def programs(texts: Sequence[str]) -> list[str]:
    """``--programs``: each a figure program (`robotlib.motion.program.parse_program`);
    ``all*N`` stands for every figure drawn N times, ``all`` for every figure once."""
    out: list[str] = []
    for text in texts:
        head, star, count = text.partition("*")
        expanded = [f + star + count for f in FIGURES] if head.strip() == ALL else [text]
        for t in expanded:
            parse_program(t)
            if t not in out:
                out.append(t)
    return out


@dataclass(frozen=True)
class Grid:
    """The lists a grid is the product of."""

    source: str  # "figure" or "motion"
    demos: tuple[str, ...]
    level: tuple[str, ...]
    perception: tuple[str, ...]
    robot: tuple[str, ...]
    inverse: tuple[str, ...]
    backend: tuple[str, ...]
    seeds: tuple[int, ...]
    noise_sigma: float = float(DEFAULTS["noise_sigma"])
    markers: str | None = None
    write_log: bool = False
    from_rest: bool = False
    fps: tuple[float | None, ...] = (None,)  # camera rates; None: the scene's
    phases: tuple[float, ...] = (0.0,)  # sampling phases of the recordings, of a frame
    motion_frame: str = "auto"  # the recordings' arm frame (`robotlib.motion.FRAMES`), or auto
    boards: tuple[str, ...] = ("default",)  # the robot's named boards

    @classmethod
    def build(cls, *, motions: Sequence[str] | None = None, figures: str | None = None,
              level: str | None = None, perception: str | None = None,
              robot: str | None = None, inverse: str | None = None,
              backend: str | None = None, seeds_text: str | None = None,
              noise_sigma: float | None = None, markers: str | None = None,
              write_log: bool = False, from_rest: bool = False,
              fps_text: str | None = None, phase_count: int | None = None,
              motion_frame: str | None = None, programs_texts: Sequence[str] | None = None,
              compose: str | None = None, boards: str | None = None) -> Grid:
        """The grid of the command-line options (each a comma-separated list, None for the
        main job's default: the level's is figure for motions and joints for figures), every
        name checked."""
        if sum(x is not None for x in (motions, figures, programs_texts)) != 1:
            raise BadInput("give either --motions or --figures (or --programs)")
        if compose is not None and motions is None:
            raise BadInput("--compose composes --motions recordings")
        if markers is not None and motions is None:
            raise BadInput("--markers names the points of --motions recordings")
        if from_rest and motions is not None:
            raise BadInput("--from-rest applies to --figures: a recording shows its own rest")
        if phase_count is not None and motions is None:
            raise BadInput("--phases applies to --motions: a scripted figure is made at the "
                           "camera's frames")
        if motion_frame is not None and motions is None:
            raise BadInput("--motion-frame applies to --motions recordings")
        if motions is not None:
            source, demos = "motion", motion_files(motions)
            if compose is not None:
                demos = compositions(demos, compose)
        elif programs_texts is not None:
            source, demos = "figure", programs(programs_texts)
        else:
            source, demos = "figure", names("--figures", figures, FIGURES, ALL)
        grid = cls(
            source, tuple(demos),
            tuple(names("--level", level, LEVELS, "figure" if motions is not None else "joints")),
            tuple(names("--perception", perception, SOURCES.names, DEFAULTS["perception"])),
            tuple(names("--robot", robot, robots(), DEFAULTS["robot"])),
            tuple(names("--inverse", inverse, INVERSE_MODELS.names, DEFAULTS["inverse"])),
            tuple(names("--backend", backend, BACKENDS.names, DEFAULTS["backend"])),
            tuple(seeds(seeds_text)),
            float(DEFAULTS["noise_sigma"] if noise_sigma is None else noise_sigma),
            markers, write_log, from_rest, tuple(rates(fps_text)), tuple(phases(phase_count)),
            motion_frame or "auto", tuple(names("--boards", boards, board_names(), "default")))
        grid.check()
        return grid

    def cells(self) -> list[Cell]:
        """Every combination, the demonstration outermost."""
        return [Cell(self.source, demo, lv, pe, ro, inv, be, seed, self.noise_sigma,
                     self.markers, self.write_log, self.from_rest, fps, phase, self.motion_frame,
                     board)
                for demo, lv, pe, ro, inv, be, fps, phase, board, seed in itertools.product(
                    self.demos, self.level, self.perception, self.robot, self.inverse,
                    self.backend, self.fps, self.phases, self.boards, self.seeds)]

    def check(self) -> None:
        """Every combination of the dimensions is a configuration the main job accepts, and no
        two cells share an id (two motion files of the same name)."""
        demo = self.demos[0]
        for lv, pe, ro, inv, be, fps, board in itertools.product(
                self.level, self.perception, self.robot, self.inverse, self.backend, self.fps,
                self.boards):
            Cell(self.source, demo, lv, pe, ro, inv, be, self.seeds[0], self.noise_sigma,
                 self.markers, fps=fps, motion_frame=self.motion_frame, board=board).config()
        by_name: dict[str, str] = {}
        for d in self.demos:
            name = Cell(self.source, d, self.level[0], self.perception[0], self.robot[0],
                        self.inverse[0], self.backend[0], self.seeds[0]).id.split(".")[0]
            if name in by_name:
                raise BadInput(f"two motions are named {name!r} ({by_name[name]} and {d}): a "
                               "cell's id is made of the file's name; evaluate them apart")
            by_name[name] = d

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

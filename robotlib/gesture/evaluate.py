"""Measure the goal levels: recognition of real demonstrations and of scripted figures.

`evaluate_clips` reads UTD-MHAD clips (TRC), optionally with perception's direction noise;
`phase_sweep` reads them at evenly spaced sampling phases; `evaluate_scripted` reads the
scripted figures from rest (`robotlib.motion.figures`) against their truth. Run as
``python -m robotlib.gesture.evaluate [--data DIR] [--noise DEG] [--phases N]`` to print the
tables.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.gesture.actions import action_table
from robotlib.gesture.read import hand_path, read_gesture
from robotlib.gesture.recognise import recognise_path
from robotlib.gesture.records import Figure, GestureReading
from robotlib.motion import (
    DEMONSTRATOR_SEGMENTS_M,
    FRAMES,
    FigureSpec,
    load_motion,
    make_figure,
)
from robotlib.motion.figures import FIGURES, figure_frames, figure_path, figure_truth

# UTD-MHAD actions that draw a figure (the table of actions, DESIGN.md §14): action -> (kind,
# direction, name). Triangles are drawn in either sense, so only their kind is expected.
UTD_ACTIONS: dict[str, tuple[str, str | None, str]] = {
    action: (row.figure.kind, row.figure.direction, row.name or action)
    for action, row in action_table("utd").items() if row.figure is not None}
# the demonstrator puppet's segments (DESIGN.md §5), to make a hand path
UPPER_ARM_M, FOREARM_M = DEMONSTRATOR_SEGMENTS_M


@dataclass(frozen=True, eq=False)
class ClipResult:
    """One clip read at the figure level.

    ``correct`` is the kind right and, where one is expected, the direction too.
    """

    clip: str
    action: str
    expected_kind: str
    expected_direction: str | None
    kind: str
    direction: str | None
    corners: int | None
    first: int
    last: int
    n_frames: int
    search_kind: str
    correct: bool
    path_m: NDArray[np.float64]
    reading: GestureReading


@dataclass(frozen=True, eq=False)
class ScriptedResult:
    """One scripted figure from rest: the drawing part against the truth."""

    figure: str
    expected: tuple[str, str | None, int | None]
    kind: str
    direction: str | None
    corners: int | None
    true_first: int
    true_last: int
    first: int
    last: int
    correct: bool
    path_m: NDArray[np.float64]
    reading: GestureReading

    @property
    def boundary_error_frames(self) -> int:
        """The larger of the two boundaries' errors, frames."""
        return max(abs(self.first - self.true_first), abs(self.last - self.true_last))


def perturb_directions(directions: NDArray[np.float64], noise_deg: float,
                       rng: np.random.Generator) -> NDArray[np.float64]:
    """Unit directions (N, 3) turned by Gaussian noise of ``noise_deg`` per tangent axis."""
    d = np.asarray(directions, dtype=float)
    ref = np.where(np.abs(d[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    t1 = np.cross(d, ref)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(d, t1)
    e = rng.normal(0.0, np.radians(noise_deg), size=(len(d), 2))
    out = d + e[:, :1] * t1 + e[:, 1:] * t2
    return np.asarray(out / np.linalg.norm(out, axis=1, keepdims=True))


def clip_action(path: str | Path) -> str:
    """The action of a UTD-MHAD clip from its name (``a9_s1_t2.trc`` -> ``a9``)."""
    name = Path(path).stem
    action = name.split("_")[0]
    if action not in UTD_ACTIONS:
        raise BadInput(f"{path}: not a UTD-MHAD drawing action (expected one of "
                       f"{', '.join(UTD_ACTIONS)})")
    return action


def _correct(fig: Figure, kind: str, direction: str | None) -> bool:
    return fig.kind == kind and (direction is None or fig.direction == direction)


def evaluate_clips(paths: Iterable[str | Path], *, fps: float = 15.0, noise_deg: float = 0.0,
                   seed: int = 0, phase: float = 0.0, frame: str = "world"
                   ) -> list[ClipResult]:
    """Read each UTD-MHAD clip (TRC) at ``fps`` and recognise its figure.

    Per clip: the expected figure, the recognised kind, direction and corners, and the drawing
    part's frames; with ``noise_deg``, Gaussian direction noise on each arm segment per frame,
    as perception adds (DESIGN.md §4).

    Parameters
    ----------
    paths : clip files named like ``a9_s1_t2.trc``.
    fps : the rate the clips are resampled to (the robot's camera: 15).
    noise_deg : standard deviation of the direction noise per arm segment and frame, degrees.
    seed : seed of the noise (one generator for all clips, in order).
    phase : where the first frame falls after the recording's first sample, in frames
        (0 <= phase < 1).
    frame : the recorded arm's frame (`robotlib.motion.load_motion`): ``world``, the main
        job's default at the figure level, or ``body``.
    """
    rng = np.random.default_rng(seed)
    out = []
    for p in paths:
        action = clip_action(p)
        kind, direction, _ = UTD_ACTIONS[action]
        motion = load_motion(p, fps=fps, phase_s=phase / fps, frame=frame,
                             segments_m=(UPPER_ARM_M, FOREARM_M))
        upper, lower = motion.upper, motion.lower
        if noise_deg > 0:
            upper = perturb_directions(upper, noise_deg, rng)
            lower = perturb_directions(lower, noise_deg, rng)
        path = hand_path(upper, lower, (UPPER_ARM_M, FOREARM_M))
        reading = read_gesture(path, in_air=True)
        f = reading.figure
        out.append(ClipResult(Path(p).stem, action, kind, direction, f.kind, f.direction,
                              f.corners, reading.part.first, reading.part.last, len(path),
                              reading.part.kind, _correct(f, kind, direction), path, reading))
    return out


@dataclass(frozen=True, eq=False)
class PhaseSweep:
    """One clip read at evenly spaced sampling phases: ``readings[k]`` at phase k / n."""

    clip: str
    action: str
    readings: tuple[ClipResult, ...]

    @property
    def n_correct(self) -> int:
        return sum(r.correct for r in self.readings)


def phase_sweep(paths: Sequence[str | Path], phases: int = 8, *, fps: float = 15.0,
                frame: str = "world") -> list[PhaseSweep]:
    """Each clip read at the sampling phases 0, 1/phases, ..., (phases - 1)/phases of a frame
    (`evaluate_clips` at each phase).

    Where a camera's frames fall in a recording is chance, and a swipe lasts three frames at
    15 fps, so one reading per clip can be right or wrong by luck: the sweep shows how many of
    a clip's phases are read right.
    """
    if int(phases) != phases or phases < 1:
        raise BadInput(f"phases must be a positive integer, got {phases}")
    by_phase = [evaluate_clips(paths, fps=fps, phase=k / phases, frame=frame)
                for k in range(int(phases))]
    return [PhaseSweep(rows[0].clip, rows[0].action, tuple(rows))
            for rows in zip(*by_phase, strict=True)]


def evaluate_scripted(kinds: Sequence[str] = FIGURES, *, fps: float = 15.0,
                      speed_m_s: float | None = None) -> list[ScriptedResult]:
    """Each scripted figure from rest, read like a demonstration (the puppet's own lengths):
    the drawing part against the true first and last frame, and the figure against what was
    scripted."""
    out = []
    for k in kinds:
        spec = FigureSpec(k, from_rest=True, speed_m_s=speed_m_s)
        motion = make_figure(spec, fps)
        first, last = figure_frames(motion)
        path = hand_path(motion.upper, motion.lower, (UPPER_ARM_M, FOREARM_M))
        reading = read_gesture(path)
        f = reading.figure
        truth = figure_truth(spec)
        ok = f.kind == truth[0] and (truth[1] is None or f.direction == truth[1]) and (
            truth[2] is None or f.corners == truth[2])
        out.append(ScriptedResult(k, truth, f.kind, f.direction, f.corners, first, last,
                                  reading.part.first, reading.part.last, ok, path, reading))
    return out


def recognise_scripted_paths(kinds: Sequence[str] = FIGURES) -> dict[str, Figure]:
    """The recogniser on each scripted figure's clean board path (no rise, no noise)."""
    out = {}
    for k in kinds:
        uv = figure_path(FigureSpec(k))
        out[k] = recognise_path(uv)
    return out


def summarise(rows: Sequence[ClipResult]) -> dict[str, tuple[int, int]]:
    """Per action: (clips recognised correctly, clips)."""
    return _tally(rows, lambda r: r.action)


def summarise_subjects(rows: Sequence[ClipResult]) -> dict[str, tuple[int, int]]:
    """Per subject (``a9_s3_t2`` -> ``s3``): (clips recognised correctly, clips)."""
    return _tally(rows, lambda r: r.clip.split("_")[1])


def _tally(rows: Sequence[ClipResult], key: Callable[[ClipResult], str]
           ) -> dict[str, tuple[int, int]]:
    out: dict[str, tuple[int, int]] = {}
    for r in rows:
        ok, n = out.get(key(r), (0, 0))
        out[key(r)] = (ok + int(r.correct), n + 1)
    return dict(sorted(out.items(), key=lambda kv: int(kv[0][1:])))


def _label(kind: str, direction: str | None) -> str:
    return kind if direction is None else f"{kind} {direction}"


def format_clips(rows: Sequence[ClipResult]) -> str:
    """A text table: one row per clip, then the rate per action, then per subject (with the
    clips missed)."""
    lines = [f"{'clip':12s} {'expected':15s} {'recognised':20s} {'corners':>7s} "
             f"{'part':>9s} {'frames':>6s}  ok"]
    for r in rows:
        lines.append(f"{r.clip:12s} {_label(r.expected_kind, r.expected_direction):15s} "
                     f"{_label(r.kind, r.direction):20s} {str(r.corners or '-'):>7s} "
                     f"{f'{r.first}-{r.last}':>9s} {r.n_frames:6d}  {'yes' if r.correct else 'NO'}")
    lines.append("")
    for action, (ok, n) in summarise(rows).items():
        lines.append(f"{action:4s} {UTD_ACTIONS[action][2]:42s} {ok}/{n} = {ok / n:.0%}")
    lines.append("")
    for subject, (ok, n) in summarise_subjects(rows).items():
        missed = ", ".join(r.clip for r in rows if r.clip.split("_")[1] == subject
                           and not r.correct)
        lines.append(f"{subject:4s} {ok}/{n} = {ok / n:.0%}" + (f"  missed {missed}" if missed
                                                                   else ""))
    return "\n".join(lines)


def format_phase_sweep(rows: Sequence[PhaseSweep]) -> str:
    """A text table: per clip the phases read right and what the others were read as, then per
    action the readings right and the clips right at every phase."""
    n = len(rows[0].readings) if rows else 0
    lines = [f"{'clip':12s} {'expected':15s} {'right':>6s}  read otherwise at phases (of {n})"]
    for s in rows:
        r0 = s.readings[0]
        misses = ", ".join(f"{k}: {_label(r.kind, r.direction)}"
                           for k, r in enumerate(s.readings) if not r.correct)
        lines.append(f"{s.clip:12s} {_label(r0.expected_kind, r0.expected_direction):15s} "
                     f"{f'{s.n_correct}/{n}':>6s}  {misses}")
    lines.append("")
    for action in sorted({s.action for s in rows}, key=lambda a: int(a[1:])):
        group = [s for s in rows if s.action == action]
        right = sum(s.n_correct for s in group)
        always = sum(s.n_correct == n for s in group)
        lines.append(f"{action:4s} {UTD_ACTIONS[action][2]:42s} readings {right}/{n * len(group)}"
                     f" = {right / (n * len(group)):.0%}, clips right at every phase "
                     f"{always}/{len(group)}")
    return "\n".join(lines)


def format_scripted(rows: Sequence[ScriptedResult]) -> str:
    """A text table of the scripted figures from rest."""
    lines = [f"{'figure':11s} {'expected':18s} {'recognised':18s} {'true part':>10s} "
             f"{'found':>9s} {'error':>5s}  ok"]
    for r in rows:
        exp = _label(r.expected[0], r.expected[1])
        lines.append(f"{r.figure:11s} {exp:18s} {_label(r.kind, r.direction):18s} "
                     f"{f'{r.true_first}-{r.true_last}':>10s} {f'{r.first}-{r.last}':>9s} "
                     f"{r.boundary_error_frames:5d}  {'yes' if r.correct else 'NO'}")
    return "\n".join(lines)


def default_utd_folder() -> Path:
    """``../shared/data/mocap/utd_mhad`` beside the checkout (a worktree sits a level deeper)."""
    root = Path(__file__).resolve().parents[2]
    for base in (root.parent, root.parent.parent):
        folder = base / "shared" / "data" / "mocap" / "utd_mhad"
        if folder.is_dir():
            return folder
    return root.parent / "shared" / "data" / "mocap" / "utd_mhad"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=default_utd_folder(),
                        help="folder of UTD-MHAD TRC clips (default ../shared/data/...)")
    parser.add_argument("--noise", type=float, default=0.0, help="direction noise, degrees")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--phases", type=int, default=0,
                        help="also read every clip at this many sampling phases of a frame")
    parser.add_argument("--motion-frame", choices=FRAMES, default="world",
                        help="the recorded arm's frame, as `robotlib imitate --motion-frame` "
                             "(default world, as at the figure level)")
    parser.add_argument("--plots", type=Path, help="write the confusion table and pictures here")
    args = parser.parse_args(argv)
    clips = sorted(args.data.glob("a*_s*_t*.trc"), key=lambda p: (int(p.stem.split("_")[0][1:]),
                                                                  p.stem))
    clips = [c for c in clips if c.stem.split("_")[0] in UTD_ACTIONS]
    if not clips:
        print(f"no UTD-MHAD drawing clips (a1, a2, a3, a8-a11) in {args.data}", file=sys.stderr)
        return 2
    if args.phases < 0:
        parser.error(f"--phases must be 0 or more, got {args.phases}")
    rows = evaluate_clips(clips, noise_deg=args.noise, seed=args.seed, frame=args.motion_frame)
    print(format_clips(rows))
    print()
    sweep = phase_sweep(clips, args.phases, frame=args.motion_frame) if args.phases else []
    if sweep:
        print(format_phase_sweep(sweep))
        print()
    scripted = evaluate_scripted()
    print(format_scripted(scripted))
    if args.plots:
        from robotlib.gesture.reading_plots import plot_actions, plot_confusion

        plot_confusion(rows, args.plots / f"confusion_noise{args.noise:g}.png")
        plot_actions(rows, args.plots / f"actions_noise{args.noise:g}.png")
        if sweep:
            from robotlib.gesture.reading_plots import plot_phase_sweep

            plot_phase_sweep(sweep, args.plots / f"phases{args.phases}.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

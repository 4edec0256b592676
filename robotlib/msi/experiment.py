"""MSI trials and their metrics: does the watcher infer the actor's target, and how early?

Reference: thesis §4.4 (the toy simulator of Fig. 4.7) replicating Oztop, Wolpert & Kawato
(2005). One trial (`run_trial`): draw a scene, let the actor reach (controller.py), let the
watcher observe the hand with Gaussian noise in its own frame, and run one search (watcher.py's
exhaustive search or sgd_search.py) online, one observation at a time; `summarise` gives the
metrics (its docstring says when an inference is correct, and how early). Every trial has its
own seed streams for the scene, the motor noise, the observation noise and the search, so both
searches and every noise level of a sweep (`noise_sweep`) see the same scenes and movements.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.msi.arm import ArmGeometry
from robotlib.msi.controller import ControllerParams, Movement, reach
from robotlib.msi.sgd_search import SgdParams, sgd_search
from robotlib.msi.watcher import ScoreParams, exhaustive_search
from robotlib.msi.world import Frame, Scene, WorldLayout, make_scene, watcher_view

FloatArray = NDArray[np.float64]
SEARCHES = ("exhaustive", "sgd")
CURVE_POINTS = 21  # fractions 0, 0.05, ..., 1 of the movement for the averaged curve


@dataclass(frozen=True)
class MsiConfig:
    """Everything one MSI run depends on, apart from the seed."""

    search: str = "exhaustive"
    n_targets: int = 5
    noise_m: float = 0.01  # std of the watcher's observation of the hand, per axis, m
    tolerance_fraction: float = 0.1  # sgd counts as correct within this share of board width
    geometry: ArmGeometry = field(default_factory=ArmGeometry)
    controller: ControllerParams = field(default_factory=ControllerParams)
    score: ScoreParams = field(default_factory=ScoreParams)
    sgd: SgdParams = field(default_factory=SgdParams)
    layout: WorldLayout = field(default_factory=WorldLayout.default)

    def __post_init__(self) -> None:
        if self.search not in SEARCHES:
            raise BadInput(f"unknown search {self.search!r}; choose one of {', '.join(SEARCHES)}")
        if not 1 <= self.n_targets <= 100:
            raise BadInput(f"the number of targets must be 1..100, got {self.n_targets}")
        if not (math.isfinite(self.noise_m) and self.noise_m >= 0):
            raise BadInput(f"noise must be a finite number >= 0 (m), got {self.noise_m}")
        if not 0 < self.tolerance_fraction <= 1:
            raise BadInput(f"tolerance_fraction must be in (0, 1], got {self.tolerance_fraction}")

    @property
    def board_width_m(self) -> float:
        return self.layout.board_size_m[0]


@dataclass(frozen=True, eq=False)
class TrialResult:
    """One trial, in the world frame (m). Per-step arrays are indexed 0..n_steps."""

    scene: Scene
    movement: Movement
    observed_m: FloatArray  # (n+1, 2) the noisy hand observations, mapped to the world frame
    guess_m: FloatArray  # (n+1, 2) the inference after each observation
    guess_index: NDArray[np.int64] | None  # (n+1,) exhaustive search only
    correct: NDArray[np.bool_]  # (n+1,)
    n_steps: int  # steps of the movement observed (its length)

    @property
    def final_correct(self) -> bool:
        return bool(self.correct[-1])

    @property
    def final_error_m(self) -> float:
        return float(np.hypot(*(self.guess_m[-1] - self.scene.true_target_m)))

    @property
    def fraction_when_correct(self) -> float | None:
        """Share of the movement observed when the inference becomes and stays correct."""
        if not self.final_correct:
            return None
        wrong = np.flatnonzero(~self.correct)
        first = 0 if len(wrong) == 0 else int(wrong[-1]) + 1
        return first / max(self.n_steps, 1)


def _trial_streams(seed: int, n_trials: int) -> list[list[np.random.Generator]]:
    children = np.random.SeedSequence(seed).spawn(n_trials)
    return [[np.random.default_rng(s) for s in child.spawn(4)] for child in children]


def run_trial(cfg: MsiConfig, streams: Sequence[np.random.Generator]) -> TrialResult:
    """One trial with the four generators (scene, motor, observation, search)."""
    rng_scene, rng_motor, rng_obs, rng_search = streams
    geom, ctrl, lay = cfg.geometry, cfg.controller, cfg.layout
    scene = make_scene(rng_scene, cfg.n_targets, geom, lay)
    target_body = lay.actor_base.to_local(scene.true_target_m)
    movement = reach(geom, ctrl, scene.rest_theta_rad, target_body, rng_motor)
    n = movement.finished_step
    hand_world = lay.actor_base.to_parent(movement.hand_m[: n + 1])
    hand_watcher = lay.watcher_base.to_local(hand_world)
    noisy_watcher = hand_watcher + rng_obs.normal(0.0, cfg.noise_m, size=hand_watcher.shape)
    view = watcher_view(scene)
    guess_index = None
    if cfg.search == "exhaustive":
        trace = exhaustive_search(geom, ctrl, view, noisy_watcher, cfg.score)
        guess_index = trace.best_index
        guess_m = scene.targets_m[guess_index]
        correct = guess_index == scene.true_index
    else:
        sgd = sgd_search(geom, ctrl, view, noisy_watcher, cfg.score, cfg.sgd, rng_search)
        guess_m = lay.watcher_base.to_parent(sgd.estimate_m)
        error_m = np.hypot(*(guess_m - scene.true_target_m).T)
        correct = error_m <= cfg.tolerance_fraction * cfg.board_width_m
    return TrialResult(
        scene=scene,
        movement=movement,
        observed_m=lay.watcher_base.to_parent(noisy_watcher),
        guess_m=guess_m,
        guess_index=guess_index,
        correct=np.asarray(correct, dtype=bool),
        n_steps=n,
    )


def run_trials(
    cfg: MsiConfig, n_trials: int, seed: int, progress: bool = False, label: str = "msi"
) -> list[TrialResult]:
    """`n_trials` seeded trials; `progress` shows a tqdm bar on stderr."""
    if n_trials < 1:
        raise BadInput(f"the number of trials must be >= 1, got {n_trials}")
    if seed < 0:
        raise BadInput(f"the seed must be >= 0, got {seed}")
    streams = _trial_streams(seed, n_trials)
    if progress:
        from tqdm import tqdm

        streams = tqdm(streams, desc=label, file=sys.stderr, unit="trial", leave=False)
    return [run_trial(cfg, s) for s in streams]


def _median_p90(values: Sequence[float]) -> dict[str, float | None]:
    if len(values) == 0:
        return {"median": None, "p90": None}
    v = np.asarray(values, dtype=float)
    return {"median": float(np.median(v)), "p90": float(np.percentile(v, 90))}


def inference_curve(results: Sequence[TrialResult], cfg: MsiConfig) -> dict[str, list[float]]:
    """Share of trials correct, and mean error / board width, against the fraction observed."""
    fractions = np.linspace(0.0, 1.0, CURVE_POINTS)
    correct = np.zeros((len(results), CURVE_POINTS))
    error = np.zeros((len(results), CURVE_POINTS))
    for i, r in enumerate(results):
        steps = np.rint(fractions * r.n_steps).astype(int)
        correct[i] = r.correct[steps]
        error[i] = np.hypot(*(r.guess_m[steps] - r.scene.true_target_m).T) / cfg.board_width_m
    return {
        "fraction_observed": fractions.round(6).tolist(),
        "share_correct": correct.mean(axis=0).tolist(),
        "mean_error_fraction_of_board": error.mean(axis=0).tolist(),
    }


def summarise(results: Sequence[TrialResult], cfg: MsiConfig, seed: int) -> dict:
    """metrics.json's content for one run.

    A trial's inference is *correct* at step n when the exhaustive search names the true target, or
    when the stochastic search's estimate lies within `tolerance_fraction` of the board's width of
    it. "Fraction observed when correct" is n / (steps of the movement) for the first n from which
    the inference stays correct to the end of the movement.
    """
    width = cfg.board_width_m
    when = [f for r in results if (f := r.fraction_when_correct) is not None]
    return {
        "search": cfg.search,
        "targets": cfg.n_targets,
        "trials": len(results),
        "noise_m": cfg.noise_m,
        "seed": seed,
        "board_width_m": width,
        "accuracy": float(np.mean([r.final_correct for r in results])),
        "fraction_observed_when_correct": {**_median_p90(when), "n": len(when)},
        "final_error_fraction_of_board": _median_p90([r.final_error_m / width for r in results]),
        "correct_tolerance_fraction_of_board": cfg.tolerance_fraction
        if cfg.search == "sgd" else None,
        "movement_steps": _median_p90([r.n_steps for r in results]),
        "actor_reached_share": float(np.mean([r.movement.reached for r in results])),
        "delay_steps": cfg.controller.delay_steps,
        "gamma": cfg.score.gamma,
        "inference_curve": inference_curve(results, cfg),
    }


def trial_frames(result: TrialResult, cfg: MsiConfig, hold: int = 8) -> list[Frame]:
    """Animation frames of one trial: one per observation, then `hold` copies of the last."""
    frames = []
    width = cfg.board_width_m
    for n in range(result.n_steps + 1):
        fraction = n / max(result.n_steps, 1)
        if result.guess_index is not None:
            verdict = f"target {result.guess_index[n]}"
        else:
            err = np.hypot(*(result.guess_m[n] - result.scene.true_target_m)) / width
            verdict = f"error {err:.2f} board widths"
        ok = bool(result.correct[n])
        frames.append(Frame(
            actor_theta_rad=result.movement.theta_rad[n],
            trail_m=result.observed_m[: n + 1],
            guess_m=result.guess_m[n],
            guess_index=None if result.guess_index is None else int(result.guess_index[n]),
            correct=ok,
            caption=f"{cfg.search}: {fraction:4.0%} observed, inference {verdict}"
            f" ({'right' if ok else 'wrong'})",
            guess_history_m=result.guess_m[: n + 1] if result.guess_index is None
            else np.zeros((0, 2)),
        ))
    return frames + [frames[-1]] * hold


def representative_trial(results: Sequence[TrialResult]) -> int:
    """Index of the first trial whose movement is at least the median length (for display)."""
    median = float(np.median([r.n_steps for r in results]))
    return next(i for i, r in enumerate(results) if r.n_steps >= median)


def plot_inference_curve(path: Path, metrics: dict) -> Path:
    """Share of trials correct (and mean error for sgd) against the fraction observed."""
    from matplotlib.figure import Figure

    curve = metrics["inference_curve"]
    f = np.asarray(curve["fraction_observed"]) * 100
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.subplots()
    ax.plot(f, np.asarray(curve["share_correct"]) * 100, "-o", color="tab:red", ms=4,
            label="trials whose inference is right (%)")
    if metrics["search"] == "exhaustive":
        ax.axhline(100.0 / metrics["targets"], color="0.5", ls=":", label="chance (%)")
    ax.set_xlabel("movement observed (%)")
    ax.set_ylabel("trials right (%)")
    ax.set_ylim(-3, 103)
    ax.grid(alpha=0.3)
    handles = ax.get_lines()
    if metrics["search"] == "sgd":
        ax2 = ax.twinx()
        handles += ax2.plot(f, np.asarray(curve["mean_error_fraction_of_board"]) * 100, "-s",
                            color="tab:blue", ms=3, label="mean error (% of board width)")
        ax2.set_ylabel("mean error (% of board width)", color="tab:blue")
        ax2.set_ylim(bottom=0)
    ax.legend(handles=handles, loc="center right", fontsize=8)
    ax.set_title(f"MSI {metrics['search']} search: {metrics['trials']} trials, "
                 f"{metrics['targets']} targets, noise {metrics['noise_m']} m", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def noise_sweep(
    base: MsiConfig, noises_m: Sequence[float], n_trials: int, seed: int, progress: bool = False
) -> dict:
    """Both searches at each noise level, on the same seeded trials."""
    rows = []
    for search in SEARCHES:
        for noise in noises_m:
            cfg = replace(base, search=search, noise_m=float(noise))
            results = run_trials(cfg, n_trials, seed, progress, label=f"{search} {noise:g} m")
            m = summarise(results, cfg, seed)
            rows.append({k: m[k] for k in ("search", "noise_m", "accuracy",
                                            "fraction_observed_when_correct",
                                            "final_error_fraction_of_board")})
    return {"trials_per_point": n_trials, "targets": base.n_targets, "seed": seed, "rows": rows}


def plot_noise_sweep(path: Path, sweep: dict) -> Path:
    """Accuracy, time to a correct inference and final error against observation noise."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 3.8))
    axes = fig.subplots(1, 3)
    for search, colour in zip(SEARCHES, ("tab:red", "tab:blue"), strict=True):
        rows = [r for r in sweep["rows"] if r["search"] == search]
        noise_cm = [r["noise_m"] * 100 for r in rows]
        axes[0].plot(noise_cm, [r["accuracy"] * 100 for r in rows], "-o", color=colour,
                     label=search)
        med = [r["fraction_observed_when_correct"]["median"] for r in rows]
        axes[1].plot(noise_cm, [np.nan if v is None else v * 100 for v in med], "-o",
                     color=colour, label=search)
        err = [r["final_error_fraction_of_board"]["median"] for r in rows]
        axes[2].plot(noise_cm, [v * 100 for v in err], "-o", color=colour, label=search)
    axes[0].set_ylabel("final inference right (% of trials)")
    axes[0].set_ylim(-3, 103)
    axes[1].set_ylabel("movement observed when right (%, median)")
    axes[1].set_ylim(0, 100)
    axes[2].set_ylabel("final error (% of board width, median)")
    axes[2].set_ylim(bottom=0)
    for ax in axes:
        ax.set_xscale("symlog", linthresh=1.0)  # linear below 1 cm, logarithmic above
        ax.set_xlim(0.0, 1.3 * max(r["noise_m"] for r in sweep["rows"]) * 100 + 0.1)
        ax.set_xlabel("observation noise σ (cm; board is 100 cm wide)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"MSI noise sweep: {sweep['trials_per_point']} trials per point, "
                 f"{sweep['targets']} targets", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


"""`robotlib msi`: the mental-state-inference toy simulator (thesis §2.4.1, §4.4).

Thin front end: parsing and printing only; the work is in `robotlib.msi.experiment`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from robotlib.commands.shared.options import SubParsers, add_force
from robotlib.common.errors import BadInput

HELP = """\
Run MSI trials: the actor (green) reaches for one of the blue targets with the control loop of
eqs. 2.3-2.6; the watcher (red) observes its hand with noise and infers the target by mental
simulation, with the exhaustive search of Fig. 2.2 or the stochastic gradient search of
Fig. 2.3 over the continuous board. The sgd watcher ignores the blue targets (it searches the
whole board); the actor still reaches one of them, so both searches see the same trials. It is
right when its estimate lies within 10% of the board's width of the true target.

Writes to OUT: metrics.json; inference.png (inference against the fraction of the movement
observed, averaged over trials); trialK.gif, an animation of trial K (the first trial whose
movement is at least the median length), and trialK.png (its start, a quarter in, and end).
With --sweep, also noise_sweep.json and noise_sweep.png: both searches at each listed noise
level, on the same seeded trials (--sweep-trials per level). series.json holds the trials
themselves (board, targets, hand, inference per step; robotlib/msi/series.py), for
`station render OUT --plugin msi`.

The board is 1.0 m x 0.6 m, so a noise of 0.01 m is 1% of the board's width."""


def _parse_sweep(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise BadInput(f"--sweep wants comma-separated noise levels in m, got {text!r}") from None
    if not values or not all(math.isfinite(v) and v >= 0 for v in values):
        raise BadInput(f"--sweep noise levels must be finite numbers >= 0, got {text!r}")
    return sorted(set(values))


def register(subparsers: SubParsers) -> None:
    p = subparsers.add_parser(
        "msi", help="mental state inference toy simulator (two 2-D arms)", description=HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--search", required=True, choices=("exhaustive", "sgd"),
                   help="exhaustive over the discrete targets (Fig. 2.2), or stochastic "
                        "gradient over the board (Fig. 2.3)")
    p.add_argument("--targets", type=int, default=5, help="blue targets on the board (1..100)")
    p.add_argument("--trials", type=int, default=100, help="number of trials (default 100)")
    p.add_argument("--noise", type=float, default=0.01, metavar="SIGMA",
                   help="std of the watcher's observation of the actor's hand, m (default 0.01)")
    p.add_argument("--delay", type=int, default=3,
                   help="the actor's visual feedback delay, steps (default 3)")
    p.add_argument("--seed", type=int, default=0, help="seed of the run (default 0)")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--sweep", metavar="S1,S2,...",
                   help="also run both searches over these noise levels (m), e.g. "
                        "0,0.01,0.02,0.04,0.08,0.16,0.32, and plot them")
    p.add_argument("--sweep-trials", type=int, default=30,
                   help="trials per noise level of the sweep (default 30)")
    p.add_argument("--no-animation", action="store_true",
                   help="skip the animated trial (trialK.gif, trialK.png)")
    add_force(p)
    p.set_defaults(func=run)


#: The files `msi` writes to --out (a previous run's are refused without --force).
OUTPUTS = ("metrics.json", "series.json", "inference.png", "trial*.png", "trial*.gif",
           "noise_sweep.json", "noise_sweep.png")


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from robotlib.msi.controller import ControllerParams
    from robotlib.msi.experiment import MsiConfig
    from robotlib.msi.series import FILE_NAME as SERIES_FILE

    if args.trials < 1:
        raise BadInput(f"--trials must be >= 1, got {args.trials}")
    if not (math.isfinite(args.noise) and args.noise >= 0):
        raise BadInput(f"--noise must be a finite number >= 0 (m), got {args.noise}")
    if not 1 <= args.targets <= 100:
        raise BadInput(f"--targets must be 1..100, got {args.targets}")
    if args.sweep_trials < 1:
        raise BadInput(f"--sweep-trials must be >= 1, got {args.sweep_trials}")
    sweep_levels = _parse_sweep(args.sweep) if args.sweep is not None else None
    cfg = MsiConfig(search=args.search, n_targets=args.targets, noise_m=args.noise,
                    controller=replace(ControllerParams(), delay_steps=args.delay))
    from robotlib.common.output_files import check_output_folder, staged_outputs

    assert SERIES_FILE in OUTPUTS
    out: Path = check_output_folder(args.out, OUTPUTS, force=args.force)
    with staged_outputs(out, OUTPUTS, force=args.force) as staging:
        _run(args, cfg, staging.path, sweep_levels)
    print(f"wrote {out}: " + ", ".join(staging.written), file=sys.stderr)
    return 0


def _run(args: argparse.Namespace, cfg: Any, out: Path, sweep_levels: list[float] | None
         ) -> list[Path]:
    """The trials (and the sweep), their files written to ``out``; the files' paths."""
    from robotlib.msi.experiment import (
        noise_sweep,
        plot_inference_curve,
        plot_noise_sweep,
        representative_trial,
        run_trials,
        summarise,
        trial_frames,
    )
    from robotlib.msi.series import FILE_NAME as SERIES_FILE
    from robotlib.msi.series import to_series
    from robotlib.msi.world import save_gif, save_png

    results = run_trials(cfg, args.trials, args.seed, progress=True, label=args.search)
    metrics = summarise(results, cfg, args.seed)
    written = [plot_inference_curve(out / "inference.png", metrics)]
    if not args.no_animation:
        k = representative_trial(results)
        trial = results[k]
        frames = trial_frames(trial, cfg)
        n = trial.n_steps
        written.append(save_png(out / f"trial{k}.png", trial.scene, cfg.geometry,
                                [frames[0], frames[max(1, n // 4)], frames[n]]))
        written.append(save_gif(out / f"trial{k}.gif", trial.scene, cfg.geometry, frames))
        metrics["animated_trial"] = k
    if sweep_levels is not None:
        sweep = noise_sweep(cfg, sweep_levels, args.sweep_trials, args.seed, progress=True)
        (out / "noise_sweep.json").write_text(json.dumps(sweep, indent=2) + "\n")
        written.append(plot_noise_sweep(out / "noise_sweep.png", sweep))
        metrics["noise_sweep"] = "noise_sweep.json"
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    (out / SERIES_FILE).write_text(json.dumps(to_series(results, cfg, metrics),
                                              allow_nan=False) + "\n")
    written.append(out / SERIES_FILE)

    when = metrics["fraction_observed_when_correct"]
    err = metrics["final_error_fraction_of_board"]
    fmt = lambda v: "n/a" if v is None else f"{v:.3f}"  # noqa: E731
    print(f"msi {args.search}: {metrics['trials']} trials, {args.targets} targets, "
          f"noise {args.noise} m: accuracy {metrics['accuracy']:.3f}; "
          f"fraction observed when correct median {fmt(when['median'])} p90 {fmt(when['p90'])}; "
          f"final error / board width median {fmt(err['median'])} p90 {fmt(err['p90'])}")
    return written

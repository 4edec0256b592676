"""`robotlib fuzzy`: fuzzy-membership imitation between two robots (thesis §4.5, Fig. 4.11).

The actor moves at random (400 steps), the imitator learns from its own camera's view of the
actor's marker blobs to estimate the actor's fuzzy joint memberships (15 networks), then watches
a fresh motion and reproduces it in its own joint ranges. Writes metrics.json, fuzzy.png,
learning_curves.png and series.json (the time series, for `station render DIR --plugin fuzzy`;
format in robotlib/fuzzy/series.py) to --out.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from robotlib.commands.shared.options import SubParsers, add_force, count, seed
from robotlib.common.errors import BadInput


def register(sub: SubParsers) -> None:
    p = sub.add_parser("fuzzy", help="fuzzy-membership imitation between robots (thesis 4.5)",
                       description=__doc__)
    p.add_argument("--actor", choices=("ers210", "ers7", "nao"), required=True)
    p.add_argument("--imitator", choices=("ers210", "ers7"), required=True)
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--nao-elbow-yaw", choices=("fixed", "free"), default="fixed",
                   help="'free' lets the Nao's elbow yaw move too, breaking the one-to-one "
                        "joint mapping (default: fixed at 0, as in the thesis)")
    p.add_argument("--perception", choices=("colour-table", "oracle"), default="colour-table",
                   help="class images from a trained colour table (default) or the renderer's "
                        "segmentation labels")
    p.add_argument("--inputs", choices=("centre-area", "centre-area-orientation"),
                   default="centre-area", help="blob properties the networks see")
    p.add_argument("--smooth", type=count, default=1, metavar="FRAMES",
                   help="centred moving average of the imitator's targets, odd (1: none)")
    p.add_argument("--train-steps", type=count, default=400)
    p.add_argument("--test-steps", type=count, default=400)
    add_force(p)
    p.set_defaults(func=run)


#: The files `fuzzy` writes to --out (a previous run's are refused without --force).
OUTPUTS = ("metrics.json", "series.json", "fuzzy.png", "learning_curves.png")


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from robotlib.common.output_files import check_output_folder, staged_outputs
    from robotlib.fuzzy.experiment import FuzzyConfig, run_fuzzy
    from robotlib.fuzzy.fuzzy_plots import plot_learning_curves, plot_tracking
    from robotlib.fuzzy.series import FILE_NAME as SERIES_FILE
    from robotlib.fuzzy.series import to_series

    assert SERIES_FILE in OUTPUTS
    check_output_folder(args.out, OUTPUTS, force=args.force)
    if args.nao_elbow_yaw == "free" and args.actor != "nao":
        raise BadInput("--nao-elbow-yaw free needs --actor nao")
    cfg = FuzzyConfig(actor=args.actor, imitator=args.imitator, seed=args.seed,
                      n_train=args.train_steps, n_test=args.test_steps,
                      perception=args.perception, nao_elbow_yaw=args.nao_elbow_yaw,
                      inputs=args.inputs, smooth_window=args.smooth)
    bars: dict[str, tqdm] = {}

    def progress(stage: str, total: int) -> None:
        if total >= 0:
            for b in bars.values():
                b.close()
            bars[stage] = tqdm(total=total, desc=stage, file=sys.stderr, leave=False)
        else:
            bars[stage].update(1)

    result = run_fuzzy(cfg.check(), progress=progress)
    for b in bars.values():
        b.close()
    with staged_outputs(args.out, OUTPUTS, force=args.force) as staging:
        stage = staging.path
        (stage / "metrics.json").write_text(json.dumps(result.metrics, indent=2) + "\n")
        (stage / SERIES_FILE).write_text(json.dumps(to_series(result), allow_nan=False) + "\n")
        plot_tracking(result, stage / "fuzzy.png")
        plot_learning_curves(result, stage / "learning_curves.png")
    m = result.metrics
    rms = ", ".join(f"{k} {v:.3f}" for k, v in m["rms_fraction"].items())
    print(f"{m['actor']} -> {m['imitator']} (seed {m['seed']}, {m['perception']}): "
          f"RMS error / range: {rms}; arm-pose error {m['pose_error_deg']['measured']} deg; "
          f"wrote {args.out}/metrics.json, fuzzy.png, learning_curves.png, {SERIES_FILE}")
    return 0

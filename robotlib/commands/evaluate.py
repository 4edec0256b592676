"""`robotlib evaluate`: a grid of imitation runs (recorded motions or scripted figures x level x
perception x robot x inverse x backend x camera rate x seed) on a local Dask cluster or an
existing one; one row per cell in DIR/results.csv, DIR/summary.json, plots, each cell's files
in DIR/cells/<id>/.

Every list option takes comma-separated names, or `all`; each defaults to what `robotlib
imitate` does. A killed run continues with --resume; a cell that fails is recorded and the run
goes on (exit 0; the table says which and why)."""

from __future__ import annotations

import argparse
from pathlib import Path

from robotlib.backends.registry import BACKENDS
from robotlib.commands.shared.options import SubParsers, count, seconds
from robotlib.evaluate.grid import DEFAULTS, robots
from robotlib.evaluate.progress import duration
from robotlib.motion import FRAMES as MOTION_FRAMES
from robotlib.motion.figures import FIGURES
from robotlib.pipeline.config import LEVELS
from robotlib.pipeline.inverse import INVERSE_MODELS
from robotlib.pipeline.stick_figure_step import SOURCES


def register(sub: SubParsers) -> None:
    p = sub.add_parser("evaluate", help="run a grid of imitation jobs on Dask and collect "
                       "their metrics", description=__doc__)
    demos = p.add_mutually_exclusive_group(required=True)
    demos.add_argument("--motions", nargs="+", metavar="GLOB",
                       help="recorded motions (.bvh, .c3d, .trc), as glob patterns (quote them)")
    demos.add_argument("--figures", metavar="F,...",
                       help=f"scripted figures: {', '.join(FIGURES)} or all")
    demos.add_argument("--programs", nargs="+", metavar="PROGRAM",
                       help="scripted programs of figures, each as robotlib imitate --figure "
                            "takes it (circle*3, line-left,circle-cw); all*N: every figure N "
                            "times")
    p.add_argument("--compose", metavar="K,...",
                   help="compose the --motions recordings (named aN_sM_tK): pairs (every two "
                        "of different actions by the same subject in the same trial, once, in "
                        "the order given), triples (each three times), or both; a --motions "
                        "term A+B is one composition")
    for option, what, known in (("--level", "imitation levels", LEVELS),
                                ("--perception", "perception methods", SOURCES.names),
                                ("--robot", "robots", robots()),
                                ("--inverse", "inverse models", INVERSE_MODELS.names),
                                ("--backend", "robot backends", BACKENDS.names)):
        name = option.lstrip("-")
        default = ("figure for --motions, joints for --figures" if name == "level"
                   else DEFAULTS[name])
        p.add_argument(option, metavar=f"{name[0].upper()},...",
                       help=f"{what}: {', '.join(known)} or all (default: {default})")
    p.add_argument("--fps", metavar="RATE,...",
                   help="the robot's camera rates, frames per second, each finite and > 0 (the "
                        "Nao's runs at 15 or 30; default: the scene's, as robotlib imitate)")
    p.add_argument("--phases", type=count, metavar="N",
                   help="read each recording at N sampling phases of a frame (0, 1/N, ...): "
                        "where a camera's frames fall is chance (default: phase 0 only)")
    p.add_argument("--seeds", metavar="N,...",
                   help=f"seeds, or ranges A-B (default: {DEFAULTS['seed']})")
    p.add_argument("--noise", type=float, metavar="SIGMA", help="camera noise on Y and U/V, "
                   f"8-bit code values (default {DEFAULTS['noise_sigma']:g})")
    p.add_argument("--markers", help="ROLE=NAME,... names of the recordings' points")
    p.add_argument("--motion-frame", choices=MOTION_FRAMES,
                   help="the recordings' arm: world (the hand where it went; the default at "
                        "the path and figure levels) or body (its posture in the torso of each "
                        "sample; the default at the joints level), as robotlib imitate")
    p.add_argument("--boards", metavar="B,...",
                   help="the robot's named boards at the path and figure levels (robotlib/"
                        "scenes/imitation.toml: default, tilted-30, table, half, "
                        "keep-out-middle) or all (default: default)")
    p.add_argument("--from-rest", action="store_true",
                   help="scripted figures start and end with the arm hanging, as a person's")
    p.add_argument("--labels", type=Path, metavar="FILE.csv",
                   help="the action of each motion (columns motion, action[, figure, class]); "
                        "default: from UTD-style names aN_sM_tK")
    p.add_argument("--logs", action="store_true", help="keep each cell's perception log")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=count, metavar="N",
                       help="worker processes of the local Dask cluster (default: the cores)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="submit to an existing Dask cluster (tcp://HOST:PORT) instead")
    p.add_argument("--connect-timeout", type=seconds, default=10.0, metavar="SECONDS",
                   help="how long to try to reach --scheduler (default 10)")
    p.add_argument("--resume", action="store_true",
                   help="continue an evaluation in --out: skip the cells it finished")
    p.add_argument("--force", action="store_true",
                   help="run every cell again into an --out that holds an evaluation (each "
                        "cell's files replaced as it finishes; other files are kept)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from robotlib.evaluate.grid import Grid
    from robotlib.evaluate.labels import Labels
    from robotlib.evaluate.runner import evaluate
    from robotlib.evaluate.summary import (
        program_table,
        recognition_table,
        subject_table,
        table,
    )

    grid = Grid.build(motions=args.motions, figures=args.figures, level=args.level,
                      perception=args.perception, robot=args.robot, inverse=args.inverse,
                      backend=args.backend, seeds_text=args.seeds, noise_sigma=args.noise,
                      markers=args.markers, write_log=args.logs, from_rest=args.from_rest,
                      fps_text=args.fps, phase_count=args.phases,
                      motion_frame=args.motion_frame, programs_texts=args.programs,
                      compose=args.compose, boards=args.boards)
    labels = Labels.read(args.labels) if args.labels is not None else None
    res = evaluate(grid, args.out, workers=args.workers, scheduler=args.scheduler,
                   resume=args.resume, force=args.force, labels=labels,
                   connect_timeout_s=args.connect_timeout)
    print(table(res.summary))
    recognised = recognition_table(res.summary)
    if recognised:
        print(recognised)
    subjects = subject_table(res.summary)
    if subjects:
        print(subjects)
    composed = program_table(res.summary)
    if composed:
        print(composed)
    rate = f", {res.ran / res.run_seconds * 60:.1f} cells/min" if res.run_seconds else ""
    retried = f", {res.retried} retried after a worker died" if res.retried else ""
    inkless = res.summary.get("no_ink", 0)
    print(f"{res.cells} cells: {res.ok} ok ({inkless} of them without ink), {res.failed} "
          f"failed ({res.skipped} finished "
          f"before, {res.ran} run in {duration(res.seconds)}{rate}{retried})")
    print(f"wrote {args.out}/{', '.join(res.written)} and cells/<id>/")
    return 0

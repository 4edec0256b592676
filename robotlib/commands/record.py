"""`robotlib record`: record a demonstration only (what the robot's camera saw, its
perception, and the simulation's ground truth) to a perception log, without imitating it.
`robotlib replay` imitates it later."""

from __future__ import annotations

import argparse
from pathlib import Path

from robotlib.commands.imitate import add_demonstration, seed
from vision.errors import BadInput


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("record", help="record a demonstration to a perception log",
                       description=__doc__)
    add_demonstration(p)
    p.add_argument("--perception", choices=("thesis", "perspective"), default="perspective")
    p.add_argument("--robot", choices=("nao", "nao-v5"), default="nao")
    p.add_argument("--colour-table", type=Path)
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--out", type=Path, required=True, help="the log file to write (.mcap)")
    p.add_argument("--force", action="store_true", help="replace an existing log")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from robotlib.pipeline.config import ImitationConfig
    from robotlib.pipeline.job import record

    if args.markers and not args.motion:
        raise BadInput("--markers names the points of a --motion recording")
    config = ImitationConfig(figure=args.figure, motion_path=args.motion, markers=args.markers,
                             perception=args.perception, robot=args.robot, seed=args.seed,
                             colour_table=args.colour_table, noise_sigma=args.noise,
                             from_rest=args.from_rest, fps=args.fps, phase=args.phase,
                             motion_frame=args.motion_frame or "auto")
    record(config, args.out, force=args.force)
    return 0

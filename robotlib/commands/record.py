"""`robotlib record`: record a demonstration only (what the robot's camera saw, its
perception, and the simulation's ground truth) to a perception log, without imitating it.
`robotlib replay` imitates it later."""

from __future__ import annotations

import argparse
from pathlib import Path

from robotlib.commands.imitate import add_demonstration
from robotlib.commands.shared.console import Bar
from robotlib.commands.shared.options import SubParsers, add_force, add_live, seed
from robotlib.common.errors import BadInput


def register(sub: SubParsers) -> None:
    p = sub.add_parser("record", help="record a demonstration to a perception log",
                       description=__doc__)
    add_demonstration(p)
    p.add_argument("--perception", choices=("thesis", "perspective"), default="perspective")
    p.add_argument("--robot", choices=("nao", "nao-v5"), default="nao")
    p.add_argument("--colour-table", type=Path)
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--out", type=Path, required=True, help="the log file to write (.mcap)")
    add_force(p, "an existing log")
    add_live(p, "record what this robot's camera sees (a Nao, or robotlib naoqi-sim); --fps "
             "is then 15 or 30", "with --robot-url: the demonstration lasts this long "
             "(default: found online, the arm back at rest for 1 s)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from robotlib.pipeline.config import ImitationConfig
    from robotlib.pipeline.recorded import record

    if args.markers and not args.motion:
        raise BadInput("--markers names the points of a --motion recording")
    config = ImitationConfig(figure=args.figure, motion_path=args.motion, markers=args.markers,
                             perception=args.perception, robot=args.robot, seed=args.seed,
                             colour_table=args.colour_table, noise_sigma=args.noise,
                             from_rest=args.from_rest, fps=args.fps, phase=args.phase,
                             motion_frame=args.motion_frame or "auto")
    if args.robot_url is not None:
        from robotlib.backends.naoqi_client import check_url
        from robotlib.pipeline.live import LiveOptions, record_live

        fps = 15 if args.fps is None else args.fps
        if fps not in (15, 30):
            raise BadInput(f"the Nao's camera runs at 15 or 30 fps, got --fps {fps:g}")
        record_live(config, args.out, LiveOptions(url=check_url(args.robot_url), fps=int(fps),
                                                  duration_s=args.duration), force=args.force)
        return 0
    if args.duration is not None:
        raise BadInput("--duration needs --robot-url")
    watching = Bar("watching")
    watched = record(config, args.out, force=args.force, watching=watching)
    watching.close()
    seen = sum(p.has_figure for p in watched.perception.frames)
    print(f"wrote {args.out}: {watched.demo.n_frames} frames, {seen} with a stick figure")
    return 0

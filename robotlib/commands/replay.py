"""`robotlib replay LOG --out DIR`: re-run perception on a log's raw frames (with the table
and method you choose), then the inverse models, post-processing and execution, as
`robotlib imitate` does; writes the same metrics.json, drawing.png and joints.png.
Options left out take the values the log was recorded with."""

from __future__ import annotations

import argparse
from pathlib import Path

from robotlib.backends.registry import BACKENDS
from robotlib.commands.shared.console import hooks
from robotlib.commands.shared.options import SubParsers, add_force
from robotlib.pipeline.config import LEVELS
from robotlib.pipeline.inverse import INVERSE_MODELS
from robotlib.pipeline.stick_figure_step import SOURCES


def register(sub: SubParsers) -> None:
    p = sub.add_parser("replay", help="imitate from a recorded perception log",
                       description=__doc__)
    p.add_argument("log", type=Path, help="a perception log (.mcap)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--perception", choices=SOURCES.names)
    p.add_argument("--colour-table", type=Path)
    p.add_argument("--inverse", choices=INVERSE_MODELS.names)
    p.add_argument("--inverse-models", type=Path)
    p.add_argument("--backend", choices=BACKENDS.names)
    p.add_argument("--level", choices=LEVELS,
                   help="what the robot imitates: joints, path or figure (default: the log's)")
    add_force(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from robotlib.pipeline.recorded import replay

    replay(args.log, args.out, {"perception": args.perception,
                                "colour_table": args.colour_table, "inverse": args.inverse,
                                "inverse_models": args.inverse_models,
                                "backend": args.backend, "level": args.level},
           force=args.force, hooks=hooks("perceiving"))
    return 0

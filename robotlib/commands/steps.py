"""`robotlib steps`: the registered chains of the main job, each step in order with the
records it requires and provides and the module that implements it."""

from __future__ import annotations

import argparse

from robotlib.commands.shared.options import SubParsers


def register(sub: SubParsers) -> None:
    p = sub.add_parser("steps", help="list the main job's chains of steps", description=__doc__)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from robotlib.pipeline.steps import listing

    print(listing())
    return 0

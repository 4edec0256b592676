"""Option types and option blocks the commands share: a number checked as argparse reads it
(`whole_number`, `real_number`: its error is one line, exit 2), ``--force``, and the live
robot's ``--robot-url`` and ``--duration``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import TypeAlias, TypeVar

from robotlib.pipeline.config import MAX_FPS, MIN_FPS

N = TypeVar("N", int, float)

#: argparse gives no public name to the types of what ``add_subparsers`` and
#: ``add_argument_group`` return, which the commands' ``register`` and the option blocks take:
#: these two aliases are the one place that names argparse's private classes
#: (tests/test_architecture.py allows them here only, and fails if argparse renames them).
SubParsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"
ArgumentGroup: TypeAlias = "argparse._ArgumentGroup"


def _checked(convert: Callable[[str], N], kind: str, what: str, rule: str,
             ok: Callable[[N], bool]) -> Callable[[str], N]:
    def parse(text: str) -> N:
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} is {kind}, got {text!r}") from None
        if not ok(value):
            raise argparse.ArgumentTypeError(f"{what} is {rule}, got {text!r}")
        return value

    parse.__name__ = what.split()[-1]
    return parse


def whole_number(what: str, minimum: int) -> Callable[[str], int]:
    """An argparse type: ``what`` ("a seed") is a whole number >= ``minimum``."""
    return _checked(int, "a whole number", what, f">= {minimum}", lambda v: v >= minimum)


def real_number(what: str, rule: str, ok: Callable[[float], bool]) -> Callable[[str], float]:
    """An argparse type: ``what`` is a finite number for which ``ok`` holds (``rule`` says
    which)."""
    return _checked(float, "a number", what, rule, lambda v: math.isfinite(v) and ok(v))


def numbers(what: str, n: int) -> Callable[[str], tuple[float, ...]]:
    """An argparse type: ``what`` is ``n`` comma-separated numbers (each checked where it is
    used)."""
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} is {n} numbers a,b,..., got {text!r}"
                                             ) from None
        if len(values) != n:
            raise argparse.ArgumentTypeError(f"{what} is {n} comma-separated numbers, got "
                                             f"{text!r}")
        return values

    parse.__name__ = what.split()[-1]
    return parse


seed = whole_number("a seed", 0)  # what numpy's generators take
count = whole_number("a count", 1)
frame_rate = real_number("a frame rate", f"{MIN_FPS:g}..{MAX_FPS:g} frames per second",
                         lambda v: MIN_FPS <= v <= MAX_FPS)  # robotlib.pipeline.config: why
duration = real_number("a duration", "a number of seconds > 0", lambda v: v > 0)
seconds = real_number("a time", "a number of seconds > 0", lambda v: v > 0)


def add_force(p: argparse.ArgumentParser, what: str = "a previous run's files in --out (its "
              "other files are kept)") -> None:
    """``--force``: the same words for every command that writes a folder."""
    p.add_argument("--force", action="store_true", help=f"replace {what}")


def add_live(p: argparse.ArgumentParser | ArgumentGroup, url_help: str,
             duration_help: str) -> None:
    """``--robot-url`` and ``--duration``: a live run on a robot through NAOqi."""
    p.add_argument("--robot-url", metavar="tcp://HOST:9559", help=url_help)
    p.add_argument("--duration", type=duration, metavar="SECONDS", help=duration_help)

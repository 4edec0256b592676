"""The `robotlib` command: discovers the sub-commands in `robotlib.commands` and runs one.

Exit codes: 0 done, 2 bad input (one line on stderr, no traceback; a path this user may not read
or write too), 1 runtime failure (`robotlib.common.errors.exit_code`).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Callable
from typing import NoReturn

from robotlib import commands
from robotlib.common.errors import EXIT_BAD_INPUT, ImitationError, exit_code


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose own errors are bad input too: exit 2 and one line (the
    `robotlib` and `station` commands)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def escape_unencodable_output() -> None:
    """Print a path that is not UTF-8 escaped (backslashreplace) instead of failing on it."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            reconfigure(errors="backslashreplace")


def run_reporting(func: Callable[[argparse.Namespace], int | None], args: argparse.Namespace,
                  name: str, bad_input: str = "error: ") -> int:
    """``func(args)``'s exit code; an error of ours (or of the OS) is reported in one line on
    stderr, ``NAME: BAD_INPUT message`` or ``NAME: failed: message``, and ends with its code
    (`robotlib.common.errors.exit_code`)."""
    try:
        return int(func(args) or 0)
    except (ImitationError, OSError) as exc:
        code = exit_code(exc)
        print(f"{name}: {bad_input if code == EXIT_BAD_INPUT else 'failed: '}{exc}",
              file=sys.stderr)
        return code


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="robotlib", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.ispkg:  # what the commands share (robotlib.commands.shared), not a command
            continue
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    escape_unencodable_output()
    args = build_parser().parse_args(argv)
    try:
        return run_reporting(args.func, args, "robotlib")
    except KeyboardInterrupt:
        print("robotlib: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

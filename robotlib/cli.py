"""The `robotlib` command: discovers the sub-commands in `robotlib.commands` and runs one.

Exit codes: 0 done, 2 bad input (one line on stderr, no traceback; a path this user may not read
or write too), 1 runtime failure (`robotlib.common.errors.exit_code`).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from typing import NoReturn

from robotlib import commands
from robotlib.common.errors import EXIT_BAD_INPUT, ImitationError, exit_code


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # argparse's own errors are bad input too: one line
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="robotlib", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.ispkg:  # what the commands share (robotlib.commands.shared), not a command
            continue
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    for stream in (sys.stdout, sys.stderr):  # a path that is not UTF-8 is printed escaped
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            reconfigure(errors="backslashreplace")
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ImitationError, OSError) as exc:
        code = exit_code(exc)
        print(f"robotlib: {'error' if code == EXIT_BAD_INPUT else 'failed'}: {exc}",
              file=sys.stderr)
        return code
    except KeyboardInterrupt:
        print("robotlib: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

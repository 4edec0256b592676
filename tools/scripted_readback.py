"""Scripted figures and programs read back from their true hand path, one line each.

Usage: python tools/scripted_readback.py [--fps FPS] [PROGRAM ...]

Each program (default: every scripted figure of `robotlib.motion.figures` alone, each twice,
and 'circle*3', 'cross*3', 'line-left,circle-cw', 'triangle,cross,wave') is made from rest on
the default board, its demonstrator's true hand path is read as the pipeline reads a scripted
demonstration (`robotlib.gesture.program.read_program`, on a board), and the reading is
printed beside what was scripted. Exit 1 when any reads wrong.
"""
from __future__ import annotations

import argparse
import sys

from robotlib.common.errors import BadInput
from robotlib.gesture import FigureName, hand_path
from robotlib.gesture.program import read_program
from robotlib.motion import DEMONSTRATOR_SEGMENTS_M
from robotlib.motion.figures import FIGURES
from robotlib.motion.program import make_program, parse_program

PROGRAMS = (*FIGURES, *(f"{f}*2" for f in FIGURES), "circle*3", "cross*3",
            "line-left,circle-cw", "triangle,cross,wave")


def _names(names: tuple[FigureName, ...]) -> str:
    return ", ".join(" ".join(x for x in (n.kind, n.direction) if x) for n in names)


def readback(text: str, fps: float) -> tuple[bool, str, str]:
    """(read right, read, expected) for the program ``text`` from rest at ``fps``."""
    program = parse_program(text, from_rest=True)
    motion = make_program(program, fps)
    path = hand_path(motion.upper, motion.lower, DEMONSTRATOR_SEGMENTS_M)
    expected = tuple(FigureName(k, d) for k, d, _ in program.truth())
    try:
        read = read_program(path).program.names
    except BadInput as exc:
        return False, f"unreadable ({exc})", _names(expected)
    return read == expected, _names(read), _names(expected)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("programs", nargs="*", default=list(PROGRAMS))
    parser.add_argument("--fps", type=float, default=15.0)
    args = parser.parse_args(argv)
    wrong = 0
    for text in args.programs:
        try:
            ok, read, expected = readback(text, args.fps)
        except BadInput as exc:
            print(f"scripted_readback: {exc}", file=sys.stderr)
            return 2
        wrong += not ok
        print(f"{'ok   ' if ok else 'WRONG'} {text:24s} read: {read:40s} expected: {expected}")
    print(f"{len(args.programs) - wrong}/{len(args.programs)} read right")
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main())

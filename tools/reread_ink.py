"""Read the robot's ink of past runs again with the current reader: each run folder's (or each
cell's of an evaluation) ``ink.csv``, read as `robotlib imitate` reads it, beside the program
the run read from the demonstration and the one it read from the ink then.

    python tools/reread_ink.py DIR [DIR ...]

A DIR is a run's folder (metrics.json and ink.csv) or an evaluation's (its cells/*/). Prints
one row per run and the tally: how many robot programs now equal the demonstration's.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from robotlib.common.errors import BadInput
from robotlib.evaluate.labels import program_names
from robotlib.gesture.program import read_ink_program
from robotlib.pipeline.ink_file import INK_FILE, read_ink


def run_folders(paths: list[str]) -> list[Path]:
    out: list[Path] = []
    for p in map(Path, paths):
        if (p / INK_FILE).is_file():
            out.append(p)
        else:
            out += sorted(c for c in (p / "cells").glob("*") if (c / INK_FILE).is_file())
    return out


def names_text(program: object) -> str:
    names = program_names(program)
    return "-" if names is None else "; ".join(n.label for n in names)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dirs", nargs="+")
    folders = run_folders(p.parse_args().dirs)
    if not folders:
        print("no run folder with an ink.csv", file=sys.stderr)
        return 2
    equal = before = 0
    for folder in folders:
        drawing = json.loads((folder / "metrics.json").read_text()).get("drawing", {})
        demo = names_text(drawing.get("program"))
        then = names_text(drawing.get("robot_program"))
        try:
            ink = read_ink(folder / INK_FILE)
            now = names_text(read_ink_program(ink.strokes, ink.figures).program.as_json())
        except BadInput as exc:
            now = f"unread ({exc})"
        equal += now == demo
        before += then == demo
        mark = "" if now == then else "  (changed)"
        print(f"{folder.name[:60]:60s} demo {demo:32s} robot {now}{mark}")
    print(f"robot's program equal to the demonstration's: {equal}/{len(folders)} now, "
          f"{before}/{len(folders)} when run")
    return 0


if __name__ == "__main__":
    sys.exit(main())

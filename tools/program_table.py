"""The composed and scripted programs of a `robotlib evaluate` run, from its results.csv: per
composition kind and subject-trial, pair of actions or robot's board, how many cells ran, how
many demonstrations were read as the expected program, and of those how many robot programs
equal the read one. Reads a run still going (its results.csv grows cell by cell): the grid's
total is given beside the cells done.

    python tools/program_table.py OUT_DIR [OUT_DIR ...] [--by subject-trial|pair|board]

Several runs (the same grid on other boards, other trials) are counted as one.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from collections import defaultdict
from pathlib import Path

_CLIP = re.compile(r"(a\d+)_(s\d+)_(t\d+)")


GROUPINGS = ("subject-trial", "pair", "board")


def _key(row: dict[str, str], by: str) -> str:
    if by == "board":
        return row.get("board") or "default"
    demo = row["cell"].split(".")[0]
    clips = _CLIP.findall(demo)
    if not clips:
        return demo
    if by == "pair":
        return "+".join(c[0] for c in clips)
    return f"{clips[0][1]}_{clips[0][2]}"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="+", help="evaluation folders, counted together")
    p.add_argument("--by", choices=GROUPINGS, default=GROUPINGS[0],
                   help="one row per subject and trial (the default), per pair of actions (over "
                        "subjects and trials) or per robot's board")
    args = p.parse_args()
    rows: list[dict[str, str]] = []
    total = 0
    for out in map(Path, args.out):
        try:
            with (out / "results.csv").open(newline="") as fh:
                rows += list(csv.DictReader(fh))
            total += int(json.loads((out / "grid.json").read_text())["cells"])
        except (OSError, ValueError, KeyError, TypeError) as exc:
            print(f"{out}: not an evaluation folder ({exc})", file=sys.stderr)
            return 2
    table: dict[tuple[str, str], list[int]] = defaultdict(lambda: [0, 0, 0, 0])
    for r in rows:
        kind = r.get("composition") or "program"
        t = table[(kind, _key(r, args.by))]
        t[0] += 1
        t[1] += r["status"] != "ok"
        t[2] += r["correct_program"] == "true"
        t[3] += r["correct_program"] == "true" and r["robot_program_equal"] == "true"
    print(f"{'kind':8s} {'group':22s} cells failed  read right  robot's program equal")
    sums: dict[str, list[int]] = defaultdict(lambda: [0, 0, 0, 0])
    for (kind, group), (n, failed, right, equal) in sorted(table.items()):
        print(f"{kind:8s} {group:22s} {n:5d} {failed:6d}  {right:4d}/{n:<5d}  {equal:4d}/{right}")
        s = sums[kind]
        for i, v in enumerate((n, failed, right, equal)):
            s[i] += v
    for kind, (n, failed, right, equal) in sorted(sums.items()):
        print(f"{kind:8s} {'all':22s} {n:5d} {failed:6d}  {right:4d}/{n:<5d}  {equal:4d}/{right}"
              f"   ({right / n:.0%} read right, {equal / max(right, 1):.0%} equal)")
    print(f"{len(rows)} of the grid's {total} cells done")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The composed and scripted programs of a `robotlib evaluate` run, from its results.csv: per
composition kind and subject-trial, and per pair of actions, how many cells ran, how many
demonstrations were read as the expected program, and of those how many robot programs equal
the read one. Reads a run still going (its results.csv grows cell by cell): the grid's total
is given beside the cells done.

    python tools/program_table.py OUT_DIR [--by-pair]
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


def _key(cell: str, by_pair: bool) -> str:
    clips = _CLIP.findall(cell.split(".")[0])
    if not clips:
        return cell.split(".")[0]
    subject_trial = f"{clips[0][1]}_{clips[0][2]}"
    if by_pair:
        return "+".join(c[0] for c in clips)
    return subject_trial


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out")
    p.add_argument("--by-pair", action="store_true",
                   help="one row per pair of actions (over subjects and trials)")
    args = p.parse_args()
    out = Path(args.out)
    try:
        rows = list(csv.DictReader((out / "results.csv").open()))
        total = json.loads((out / "grid.json").read_text()).get("cells")
    except (OSError, ValueError) as exc:
        print(f"{out}: not an evaluation folder ({exc})", file=sys.stderr)
        return 2
    table: dict[tuple[str, str], list[int]] = defaultdict(lambda: [0, 0, 0, 0])
    for r in rows:
        kind = r.get("composition") or "program"
        t = table[(kind, _key(r["cell"], args.by_pair))]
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

"""Which cells of two `robotlib evaluate` runs give different metrics, and where.

Usage: python tools/compare_cells.py RUN_A RUN_B [--rel 1e-9] [--show N]

For every cell id both runs hold (``cells/<id>/metrics.json``), the two metrics are compared
field by field as the golden tests compare (tests/golden.py): floats to a relative tolerance
(default 1e-9, with an absolute floor of 1e-12), everything else exactly; the ``timing``
section (the run's cost, not its result) is left out. Prints each differing cell with its
first differing fields, then the counts. Exit 0 when every common cell agrees, 1 when some
differ, 2 on bad input."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import golden  # noqa: E402  (the one tolerant comparison of metrics documents)

VOLATILE = ("timing",)


def differences(a: dict[str, Any], b: dict[str, Any], rel: float) -> list[str]:
    """Every field where metrics ``a`` and ``b`` differ, the volatile sections left out (the
    comparison is the golden tests' one, tests/golden.py)."""
    def kept(m: dict[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in m.items() if k not in VOLATILE}
    return list(golden.differences(kept(a), kept(b), rel=rel))


def cells(run: Path) -> dict[str, Path]:
    if not (run / "cells").is_dir():
        raise ValueError(f"{run} is not a robotlib evaluate run (no cells/ folder)")
    return {p.parent.name: p for p in sorted((run / "cells").glob("*/metrics.json"))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_a", type=Path)
    parser.add_argument("run_b", type=Path)
    parser.add_argument("--rel", type=float, default=1e-9, help="relative float tolerance")
    parser.add_argument("--show", type=int, default=3, help="differing fields shown a cell")
    args = parser.parse_args(argv)
    try:
        a, b = cells(args.run_a), cells(args.run_b)
        common = sorted(set(a) & set(b))
        differing = 0
        for cell in common:
            found = differences(json.loads(a[cell].read_text()),
                                json.loads(b[cell].read_text()), args.rel)
            if found:
                differing += 1
                print(f"{cell}: {len(found)} fields differ; " + "; ".join(found[:args.show]))
    except (OSError, ValueError) as exc:
        print(f"compare_cells: {exc}", file=sys.stderr)
        return 2
    print(f"{len(common)} common cells ({len(set(a) - set(b))} only in A, "
          f"{len(set(b) - set(a))} only in B): {len(common) - differing} agree, "
          f"{differing} differ")
    return 1 if differing else 0


if __name__ == "__main__":
    sys.exit(main())

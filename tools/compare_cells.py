"""Which cells of two `robotlib evaluate` runs give different metrics, and where.

Usage: python tools/compare_cells.py RUN_A RUN_B [--rel 1e-9] [--show N]

For every cell id both runs hold (``cells/<id>/metrics.json``), the two metrics are compared
field by field: floats to a relative tolerance (default 1e-9, with an absolute floor of
1e-12), everything else exactly; the ``timing`` section (the run's cost, not its result) is
left out. Prints each differing cell with its first differing fields, then the counts. Exit 0
when every common cell agrees, 1 when some differ, 2 on bad input."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

VOLATILE = ("timing",)


def differences(a: Any, b: Any, rel: float, path: str = "") -> Iterator[str]:
    """``path: a != b`` for every leaf where ``a`` and ``b`` differ beyond the tolerance."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if not path and key in VOLATILE:
                continue
            where = f"{path}.{key}" if path else key
            if key not in a or key not in b:
                yield f"{where}: only in {'B' if key not in a else 'A'}"
            else:
                yield from differences(a[key], b[key], rel, where)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield f"{path}: length {len(a)} != {len(b)}"
        else:
            for i, (x, y) in enumerate(zip(a, b, strict=True)):
                yield from differences(x, y, rel, f"{path}[{i}]")
    elif isinstance(a, bool) or isinstance(b, bool):
        if type(a) is not type(b) or a != b:  # true is not 1.0 in a metrics file
            yield f"{path}: {a!r} != {b!r}"
    elif (isinstance(a, float) or isinstance(b, float)) and isinstance(a, int | float) \
            and isinstance(b, int | float):
        if not math.isclose(a, b, rel_tol=rel, abs_tol=1e-12):
            yield f"{path}: {a!r} != {b!r}"
    elif a != b:
        yield f"{path}: {a!r} != {b!r}"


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
            found = list(differences(json.loads(a[cell].read_text()),
                                     json.loads(b[cell].read_text()), args.rel))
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

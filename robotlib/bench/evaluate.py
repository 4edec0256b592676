"""`robotlib bench evaluate`: cells per minute of `robotlib evaluate` with 1 and 2 local
workers on the same grid, and their ratio (the goal: >= 1.7 on 2 cores).

The grid is the three scripted figures x two seeds with the main job's defaults: six cells, the
same work for each worker count. `run_evaluate_bench` says how a rate is counted; beside each
it records the machine's load and the ratio plain processes get without Dask
(`machine_parallelism`), which the workers' ratio cannot exceed on a shared machine.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from robotlib.evaluate.grid import Grid
from robotlib.evaluate.runner import evaluate

FIGURES = "all"
SEEDS = "0-1"


_BURN = "x = 0\nfor i in range(20_000_000):\n    x += i\n"  # about 1 s of one core


def _load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def machine_parallelism(n: int = 2) -> float:
    """How much more a pure-Python loop gets done in ``n`` processes at once than in one, on
    this machine now (n on an idle machine with n cores): the ceiling of the workers' ratio,
    measured without Dask."""
    def wall(k: int) -> float:
        t0 = time.perf_counter()
        procs = [subprocess.Popen([sys.executable, "-c", _BURN]) for _ in range(k)]
        for p in procs:
            p.wait()
        return time.perf_counter() - t0

    return round(n * wall(1) / wall(n), 3)


def run_evaluate_bench(workers: tuple[int, ...] = (1, 2), repeat: int = 1,
                       figures: str = FIGURES, seeds: str = SEEDS,
                       perception: str | None = None, backend: str | None = None
                       ) -> dict[str, Any]:
    """Measure each worker count ``repeat`` times, alternating; the best rate of each counts
    (the least disturbed by other work on the machine). ``perception`` and ``backend``
    (default: the main job's) make a smaller bench for tests.

    A rate is counted from the first cell submitted to the last result, the workers warmed up
    (their imports done) beforehand, every cell counted, ok or not (each run says how many failed
    or left no ink); the start-up is reported beside it. The machine's load average is recorded
    before and after each measurement, and before each round the ratio that plain processes get
    without Dask (`machine_parallelism`): on a shared machine the workers' ratio cannot exceed it.
    (Linux with autogroup, as here, shares the cores fairly between sessions, not processes: while
    another session keeps one of two cores busy, a second worker adds nothing.)
    """
    grid = Grid.build(figures=figures, seeds_text=seeds, perception=perception,
                      backend=backend)
    runs: dict[str, list[dict[str, Any]]] = {str(n): [] for n in workers}
    parallelism = []
    for _ in range(repeat):
        parallelism.append(machine_parallelism(max(workers)))
        for n in workers:
            load_before = _load()
            with tempfile.TemporaryDirectory(prefix="robotlib-bench-evaluate-") as tmp:
                res = evaluate(grid, Path(tmp) / "eval", workers=n, dashboard_address=None,
                               stream=None, echo=lambda s: None)
            runs[str(n)].append({
                "cells": res.ran, "ok": res.ok, "failed": res.failed,
                "no_ink": res.summary["no_ink"], "run_s": round(res.run_seconds, 3),
                "startup_s": round(res.startup_seconds, 3),
                "cells_per_min": round(res.ran / res.run_seconds * 60, 3),
                "load_before": load_before, "load_after": _load()})
    best = {n: max(r["cells_per_min"] for r in rs) for n, rs in runs.items()}
    out: dict[str, Any] = {"grid": {"figures": figures, "seeds": seeds, "cells": len(grid.cells()),
                                    "perception": grid.perception[0],
                                    "backend": grid.backend[0]},
                           "cores": os.cpu_count(), "runs": runs, "cells_per_min": best,
                           "machine_parallelism": parallelism}
    if "1" in best and "2" in best:
        out["ratio_2_to_1"] = round(best["2"] / best["1"], 3)
    return out

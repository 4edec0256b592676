"""``summary.json``: the evaluation per group of parameters, and its table for the terminal.

A group is the cells that share every parameter but the demonstration and the seed (level,
perception, robot, inverse, backend, and the camera rate they ran at). For each group: how many
cells, how many finished ok and how many failed (by status); for each headline metric
(`SUMMARISED`) over the ok cells, the count, mean, median and 90th percentile; and where cells
have a label (a recorded motion of a known action, or a scripted figure), the recognition on
each side (``demo``: the demonstrator's drawing, ``robot``: the robot's): accuracy over the
cells whose label says what figure they should give, the same per action, and the confusion
table (actions x recognised figures, counts, every labelled cell).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robotlib.evaluate.grid import DIMENSIONS
from robotlib.evaluate.labels import SIDES
from robotlib.evaluate.results import write_atomically

#: The metrics summarised per group (columns of results.csv).
SUMMARISED = (
    "perception_overall_mean_deg", "perception_upper_mean_deg", "perception_lower_mean_deg",
    "reproduction_overall_mean_deg", "reproduction_upper_mean_deg",
    "reproduction_lower_mean_deg", "inverse_joint_rms_deg", "drawing_shape_error",
    "drawing_perceived_shape_error", "drawing_plan_shape_error", "drawing_loop_shape_error",
    "drawing_closure", "drawing_inked_fraction", "cell_s",
)
UNRECOGNISED = "(none)"


def stats(values: Iterable[Any]) -> dict[str, Any]:
    """Count, mean, median and p90 of the finite numbers among ``values`` (None when none).

    >>> stats([*range(11), None, float("nan")])
    {'n': 11, 'mean': 5.0, 'median': 5.0, 'p90': 9.0}
    """
    x = np.array([float(v) for v in values if isinstance(v, int | float)
                  and not isinstance(v, bool)], dtype=float)
    x = x[np.isfinite(x)]
    if not x.size:
        return {"n": 0, "mean": None, "median": None, "p90": None}
    return {"n": int(x.size), "mean": float(x.mean()), "median": float(np.median(x)),
            "p90": float(np.percentile(x, 90))}


def _action_key(action: str) -> list[Any]:
    digits = "".join(c for c in action if c.isdigit())
    return [action.rstrip("0123456789"), int(digits) if digits else -1, action]


def recognition(rows: Sequence[Mapping[str, Any]], side: str) -> dict[str, Any] | None:
    """Accuracy, accuracy per action and the confusion table of one side over labelled rows
    (None when no row has a label). Per action, ``demos`` counts the demonstrations judged and
    ``always_right`` those right in every judged cell: with several seeds or sampling phases
    per demonstration, how many are right whatever the luck of the run."""
    labelled = [r for r in rows if r.get("action") and r.get("status") == "ok"]
    if not labelled:
        return None
    actions = sorted({r["action"] for r in labelled}, key=_action_key)
    seen = sorted({r.get(f"recognised_{side}") or UNRECOGNISED for r in labelled})
    counts = np.zeros((len(actions), len(seen)), dtype=int)
    per_action: dict[str, dict[str, Any]] = {}
    for r in labelled:
        counts[actions.index(r["action"]), seen.index(r.get(f"recognised_{side}")
                                                       or UNRECOGNISED)] += 1
    for a in actions:
        rs = [r for r in labelled if r["action"] == a]
        judged = [r[f"correct_{side}"] for r in rs if r.get(f"correct_{side}") is not None]
        by_demo: dict[str, list[bool]] = {}
        for r in rs:
            if r.get(f"correct_{side}") is not None:
                by_demo.setdefault(str(r.get("demo")), []).append(bool(r[f"correct_{side}"]))
        # judged in the vocabulary of what was recognised: a class where that is all the run
        # reported (its recognised label is its class), else the figure
        by_class = any(r.get(f"recognised_{side}") == r.get(f"drawing_{side}_class")
                       for r in rs)
        expected = (rs[0].get("expected_class") if by_class else None) or rs[0].get(
            "expected_figure") or rs[0].get("expected_class")
        per_action[a] = {
            "cells": len(rs), "judged": len(judged), "correct": int(sum(judged)),
            "accuracy": float(np.mean(judged)) if judged else None, "expected": expected,
            "demos": len(by_demo), "always_right": sum(all(v) for v in by_demo.values())}
    judged = [r[f"correct_{side}"] for r in labelled if r.get(f"correct_{side}") is not None]
    return {"labelled": len(labelled), "judged": len(judged), "correct": int(sum(judged)),
            "accuracy": float(np.mean(judged)) if judged else None, "per_action": per_action,
            "confusion": {"actions": actions, "recognised": seen, "counts": counts.tolist()}}


def group_key(r: Mapping[str, Any]) -> tuple[str, ...]:
    return tuple(str(r.get(d)) for d in DIMENSIONS)


def summarise(rows: Sequence[Mapping[str, Any]], total_cells: int | None = None
              ) -> dict[str, Any]:
    """summary.json's content from results.csv's rows (typed, as `results.row` makes them)."""
    groups: dict[tuple[str, ...], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault(group_key(r), []).append(r)
    out_groups: list[dict[str, Any]] = []
    for key, rs in groups.items():
        ok = [r for r in rs if r.get("status") == "ok"]
        status: dict[str, int] = {}
        for r in rs:
            s = str(r.get("status") or "not run")
            status[s] = status.get(s, 0) + 1
        out_groups.append({
            **dict(zip(DIMENSIONS, key, strict=True)),
            "cells": len(rs), "ok": len(ok), "failed": len(rs) - len(ok), "status": status,
            "tries": sum(int(str(r.get("tries") or 0)) for r in rs),
            "metrics": {m: stats(r.get(m) for r in ok) for m in SUMMARISED},
            "recognition": {side: recognition(rs, side) for side in SIDES},
        })
    n_ok = sum(g["ok"] for g in out_groups)
    return {"cells": len(rows) if total_cells is None else total_cells, "finished": len(rows),
            "ok": n_ok, "failed": len(rows) - n_ok, "grouped_by": list(DIMENSIONS),
            "groups": out_groups}


def write(path: Path, summary: Mapping[str, Any]) -> None:
    write_atomically(path, json.dumps(summary, indent=2))


def _f(x: float | None, digits: int = 2) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def table(summary: Mapping[str, Any]) -> str:
    """The summary for the terminal: one line per group."""
    groups = summary["groups"]
    dims = [d for d in DIMENSIONS if len({g[d] for g in groups}) > 1] or ["level",
                                                                          "perception"]
    head = [*dims, "cells", "ok", "failed", "perception deg mean/med/p90",
            "reproduction deg mean/med/p90", "shape error med", "recognised demo/robot"]
    lines = []
    for g in groups:
        m = g["metrics"]

        def three(name: str, m: Mapping[str, Any] = m) -> str:
            s = m[name]
            return f"{_f(s['mean'])}/{_f(s['median'])}/{_f(s['p90'])}"

        rec = []
        for side in SIDES:
            r = g["recognition"][side]
            rec.append("-" if r is None or r["accuracy"] is None else
                       f"{r['correct']}/{r['judged']}")
        lines.append([*(str(g[d]) for d in dims), str(g["cells"]), str(g["ok"]),
                      str(g["failed"]), three("perception_overall_mean_deg"),
                      three("reproduction_overall_mean_deg"),
                      _f(m["drawing_shape_error"]["median"], 3), " ".join(rec)])
    widths = [max(len(h), *(len(li[i]) for li in lines)) if lines else len(h)
              for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    return "\n".join([fmt.format(*head), *(fmt.format(*li) for li in lines)])


def recognition_table(summary: Mapping[str, Any]) -> str:
    """Accuracy per action of each group with labelled cells, both sides (empty if none)."""
    groups = [g for g in summary["groups"] if any(g["recognition"][s] for s in SIDES)]
    dims = [d for d in DIMENSIONS if len({g[d] for g in summary["groups"]}) > 1] or [
        "level", "perception"]
    lines = []
    for g in groups:
        lines.append("recognised figures, " + ", ".join(str(g[d]) for d in dims)
                     + " (action, expected: demonstrator's drawing / robot's drawing)")
        demo, robot = g["recognition"]["demo"], g["recognition"]["robot"]
        ref = demo or robot
        # a demonstration run more than once (seeds, phases): also the ones right every time
        repeated = any(a["judged"] > a["demos"] for a in ref["per_action"].values())
        if repeated:
            lines[-1] += "; then the demonstrations right in every cell"
        for action, v in ref["per_action"].items():
            cells, always = [], []
            for rec in (demo, robot):
                a = None if rec is None else rec["per_action"].get(action)
                cells.append("-" if a is None or not a["judged"] else
                             f"{a['correct']}/{a['judged']}")
                always.append("-" if a is None or not a["judged"] else
                              f"{a['always_right']}/{a['demos']}")
            lines.append(f"  {action:<8} {str(v['expected'] or '-'):<12} {cells[0]:>7} / "
                         f"{cells[1]}" + (f"   every time {always[0]} / {always[1]}"
                                          if repeated else ""))
        totals = ["-" if r is None or r["accuracy"] is None else
                  f"{r['correct']}/{r['judged']} = {100 * r['accuracy']:.0f}%" for r in
                  (demo, robot)]
        lines.append(f"  {'all':<8} {'':<12} {totals[0]} / {totals[1]}")
    return "\n".join(lines)

"""``summary.json``: the evaluation per group of parameters, and its table for the terminal.

`summarise` turns results.csv's rows into summary.json's content (per group: cells, failures,
each metric's figures, the recognition on each side, the figures per subject), `write` writes
it and `table` prints it. Every headline is over all the cells of its group (`RULE`).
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
#: The largest shape error there is (`robotlib.pipeline.drawing.shape_error`): both paths are
#: centred and scaled to unit RMS radius, so the RMS distance between their points is at most
#: 1 + 1 = 2 (a path against its point reflection), whatever the data.
WORST_SHAPE_ERROR = 2.0
#: What a cell that failed or has no value counts as, for the metrics that have a worst value.
#: The loop shape error has none: it is null by design for an open reference.
WORST: dict[str, float] = {
    "drawing_shape_error": WORST_SHAPE_ERROR,
    "drawing_perceived_shape_error": WORST_SHAPE_ERROR,
    "drawing_plan_shape_error": WORST_SHAPE_ERROR,
    "drawing_inked_fraction": 0.0,  # no ink: none of the planned path inked
}
RULE = ("Every figure is over all cells of its group. Recognition: a cell whose label expects "
        "a figure and that failed, or recognised nothing on that side (the robot's: no ink), "
        "counts as not recognised. A metric with a worst value (worst: shape errors "
        f"{WORST_SHAPE_ERROR:g}, the most the metric can be; inked fraction 0) counts a failed "
        "cell or a cell without the value (no_ink, missing) as that value: n is every cell. A "
        "metric without one (worst null) is over the cells that measured it (n), with failed, "
        "no_ink and missing beside it.")
UNRECOGNISED = "(none)"
FAILED = "(failed)"
NO_INK = "(no ink)"


def stats(values: Iterable[Any]) -> dict[str, Any]:
    """Count, mean, median and p90 of the finite numbers among ``values`` (None when none).

    >>> stats([*range(11), None, float("nan")])
    {'n': 11, 'mean': 5.0, 'median': 5.0, 'p90': 9.0}
    """
    x = np.array([v for v in (_number(v) for v in values) if v is not None], dtype=float)
    if not x.size:
        return {"n": 0, "mean": None, "median": None, "p90": None}
    return {"n": int(x.size), "mean": float(x.mean()), "median": float(np.median(x)),
            "p90": float(np.percentile(x, 90))}


def _number(v: Any) -> float | None:
    if isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v):
        return float(v)
    return None


def _ok(r: Mapping[str, Any]) -> bool:
    return r.get("status") == "ok"


def no_ink(r: Mapping[str, Any]) -> bool:
    """A cell that finished and whose robot left no ink to read (`results.row`'s robot_ink)."""
    return _ok(r) and r.get("robot_ink") is False


def metric_values(rows: Sequence[Mapping[str, Any]], column: str
                  ) -> tuple[list[float], dict[str, Any]]:
    """The values a metric's figures are over (`RULE`): the measured ones, then for a metric
    with a worst value that value for each cell that failed or has none; and the counts
    (``failed``, ``no_ink``, ``missing``: of the group's cells, those without a value, by
    why; ``worst``: what they count as, or None when they are left out)."""
    worst = WORST.get(column)
    failed = sum(not _ok(r) for r in rows)
    measured, inkless, missing = [], 0, 0
    for r in rows:
        if not _ok(r):
            continue
        v = _number(r.get(column))
        if v is not None:
            measured.append(v)
        elif no_ink(r):
            inkless += 1
        else:
            missing += 1
    charged = failed + inkless + missing
    values = measured + ([worst] * charged if worst is not None else [])
    return values, {"failed": failed, "no_ink": inkless, "missing": missing, "worst": worst}


def metric_stats(rows: Sequence[Mapping[str, Any]], column: str) -> dict[str, Any]:
    """A metric's figures over a group's rows (`RULE`): ``n`` (the cells they are over),
    ``mean``, ``median``, ``p90``, and ``failed``, ``no_ink``, ``missing``, ``worst``.

    >>> rows = [{"status": "ok", "drawing_shape_error": e} for e in (0.1, 0.2, 0.3)]
    >>> rows += [{"status": "error"}, {"status": "ok", "robot_ink": False}]
    >>> s = metric_stats(rows, "drawing_shape_error")
    >>> s["n"], s["failed"], s["no_ink"], s["median"]
    (5, 1, 1, 0.3)
    >>> metric_stats(rows, "cell_s")["n"]
    0
    """
    values, counts = metric_values(rows, column)
    return {**stats(values), **counts}


def _action_key(action: str) -> list[Any]:
    digits = "".join(c for c in action if c.isdigit())
    return [action.rstrip("0123456789"), int(digits) if digits else -1, action]


def _expects(r: Mapping[str, Any]) -> bool:
    return bool(r.get("expected_figure") or r.get("expected_class"))


def outcome(r: Mapping[str, Any], side: str) -> tuple[str, bool | None]:
    """A labelled cell's column of the confusion table on one side and whether it counts as
    right (None: not judged, its label expects no figure). A cell that failed, left no ink
    (the robot's side) or recognised nothing is wrong (`RULE`)."""
    judged = _expects(r)
    if not _ok(r):
        return FAILED, False if judged else None
    if side == "robot" and no_ink(r):
        return NO_INK, False if judged else None
    seen = r.get(f"recognised_{side}")
    correct = r.get(f"correct_{side}")
    if not judged:
        return seen or UNRECOGNISED, None
    return seen or UNRECOGNISED, bool(correct) if seen else False


def recognition(rows: Sequence[Mapping[str, Any]], side: str) -> dict[str, Any] | None:
    """Accuracy, accuracy per action and the confusion table of one side over labelled rows
    (None when no row has a label), every cell counted (`RULE`): ``judged`` is the cells whose
    label expects a figure, ``failed``, ``no_ink`` and ``unread`` those of them that failed,
    left no ink (the robot's side) or recognised nothing. Per action, ``demos`` counts the
    demonstrations judged and ``always_right`` those right in every judged cell: with several
    seeds or sampling phases per demonstration, how many are right whatever the luck of the
    run."""
    labelled = [r for r in rows if r.get("action")]
    if not labelled:
        return None
    actions = sorted({r["action"] for r in labelled}, key=_action_key)
    outcomes = [outcome(r, side) for r in labelled]
    seen = sorted({o[0] for o in outcomes})
    counts = np.zeros((len(actions), len(seen)), dtype=int)
    for r, (column, _) in zip(labelled, outcomes, strict=True):
        counts[actions.index(r["action"]), seen.index(column)] += 1

    def tally(pairs: Sequence[tuple[Mapping[str, Any], tuple[str, bool | None]]]
              ) -> dict[str, Any]:
        judged = [(col, c) for _, (col, c) in pairs if c is not None]
        right = sum(c for _, c in judged)
        return {"judged": len(judged), "correct": int(right),
                "failed": sum(col == FAILED for col, _ in judged),
                "no_ink": sum(col == NO_INK for col, _ in judged),
                "unread": sum(col == UNRECOGNISED for col, _ in judged),
                "accuracy": right / len(judged) if judged else None}

    per_action: dict[str, dict[str, Any]] = {}
    pairs = list(zip(labelled, outcomes, strict=True))
    for a in actions:
        mine = [(r, o) for r, o in pairs if r["action"] == a]
        rs = [r for r, _ in mine]
        by_demo: dict[str, list[bool]] = {}
        for r, (_, c) in mine:
            if c is not None:
                by_demo.setdefault(str(r.get("demo")), []).append(c)
        # judged in the vocabulary of what was recognised: a class where that is all the run
        # reported (its recognised label is its class), else the figure
        by_class = any(r.get(f"recognised_{side}") == r.get(f"drawing_{side}_class")
                       for r in rs if r.get(f"recognised_{side}"))
        expected = (rs[0].get("expected_class") if by_class else None) or rs[0].get(
            "expected_figure") or rs[0].get("expected_class")
        per_action[a] = {"cells": len(rs), **tally(mine), "expected": expected,
                         "demos": len(by_demo),
                         "always_right": sum(all(v) for v in by_demo.values())}
    return {"labelled": len(labelled), **tally(pairs), "per_action": per_action,
            "confusion": {"actions": actions, "recognised": seen, "counts": counts.tolist()}}


#: The headline figures of a subject (`by_subject`), each with whether more is better.
SUBJECT_FIGURES: dict[str, bool] = {
    "demo_accuracy": True, "robot_accuracy": True, "robot_of_recognised": True,
    "shape_error_median": False, "shape_error_p90": False,
}


def robot_of_recognised(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Of the cells whose demonstrator's drawing was recognised right, how many had the
    robot's ink read as that figure (``judged``, ``correct``, ``accuracy``)."""
    right = [r for r in rows if outcome(r, "demo")[1]]
    n = sum(bool(outcome(r, "robot")[1]) for r in right)
    return {"judged": len(right), "correct": n, "accuracy": n / len(right) if right else None}


def _subject_figures(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    rec = {side: recognition(rows, side) for side in SIDES}
    shape = metric_stats(rows, "drawing_shape_error")
    ink = robot_of_recognised(rows)
    out: dict[str, Any] = {
        "cells": len(rows), "failed": sum(not _ok(r) for r in rows),
        "no_ink": sum(no_ink(r) for r in rows),
        "recognition": {side: None if r is None else {
            "judged": r["judged"], "correct": r["correct"], "accuracy": r["accuracy"],
            "per_action": {a: {k: v[k] for k in ("judged", "correct", "accuracy")}
                           for a, v in r["per_action"].items()}}
            for side, r in rec.items()},
        "robot_of_recognised": ink, "shape_error": shape}
    out["figures"] = {
        "demo_accuracy": rec["demo"]["accuracy"] if rec["demo"] else None,
        "robot_accuracy": rec["robot"]["accuracy"] if rec["robot"] else None,
        "robot_of_recognised": ink["accuracy"],
        "shape_error_median": shape["median"], "shape_error_p90": shape["p90"]}
    return out


def by_subject(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """A group's headline figures per subject (`SUBJECT_FIGURES`; None when no row names its
    subject): ``per_subject`` (subject -> figures, as `RULE` counts them), ``mean`` (each
    figure's mean over the subjects that have it) and ``worst`` (each figure's worst subject
    and its value: the least accuracy, the largest shape error)."""
    subjects = sorted({str(r["subject"]) for r in rows if r.get("subject")},
                      key=_action_key)
    if not subjects:
        return None
    per = {s: _subject_figures([r for r in rows if r.get("subject") == s]) for s in subjects}
    mean: dict[str, float | None] = {}
    worst: dict[str, dict[str, Any] | None] = {}
    for name, higher in SUBJECT_FIGURES.items():
        have = {s: v["figures"][name] for s, v in per.items() if v["figures"][name] is not None}
        mean[name] = float(np.mean(list(have.values()))) if have else None
        if not have:
            worst[name] = None
            continue
        pick = min(have, key=have.__getitem__) if higher else max(have, key=have.__getitem__)
        worst[name] = {"subject": pick, "value": have[pick]}
    return {"subjects": subjects, "per_subject": per, "mean": mean, "worst": worst}


def programs(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """Per composition kind (pair, triple, program: `labels.composition_kind`) of the cells
    that expect a program of several figures: how many, how many were read as the expected
    program (a failed cell is not), and of those how many the robot's ink reads as the same
    program; None when no cell expects one."""
    out: dict[str, Any] = {}
    for r in rows:
        if not r.get("expected_program") or r.get("composition") in (None, "", "single"):
            continue
        kind = out.setdefault(str(r["composition"]), {"cells": 0, "read_right": 0,
                                                      "robot_equal": 0})
        kind["cells"] += 1
        if _ok(r) and r.get("correct_program") in (True, "true"):
            kind["read_right"] += 1
            kind["robot_equal"] += r.get("robot_program_equal") in (True, "true")
    return out or None


def shown_dimensions(summary: Mapping[str, Any]) -> list[str]:
    """The dimensions that tell the summary's groups apart (level and perception when none
    does), in `DIMENSIONS` order: what the terminal's tables name each group by."""
    return [d for d in DIMENSIONS if len({g[d] for g in summary["groups"]}) > 1] or [
        "level", "perception"]


def program_table(summary: Mapping[str, Any]) -> str:
    """Per group (named by `shown_dimensions`) and composition kind: programs read right of
    the cells, and the robot's ink read as the same program of those read right; empty when
    no cell expects a program."""
    dims = shown_dimensions(summary)
    names = [", ".join(str(g[d]) for d in dims) for g in summary["groups"]]
    width = max(map(len, names), default=0)
    lines = []
    for g, name in zip(summary["groups"], names, strict=True):
        for kind, c in (g.get("programs") or {}).items():
            lines.append(f"{name:{width}s}  {kind:8s} read right "
                         f"{c['read_right']}/{c['cells']} = {_pct(c['read_right'] / c['cells'])}"
                         f", robot's program equal {c['robot_equal']}/{c['read_right']} = "
                         f"{_pct(c['robot_equal'] / c['read_right'] if c['read_right'] else None)}")
    return "\n".join(lines)


def group_key(r: Mapping[str, Any]) -> tuple[str, ...]:
    return tuple(str(r.get(d)) for d in DIMENSIONS)


def summarise(rows: Sequence[Mapping[str, Any]], total_cells: int | None = None
              ) -> dict[str, Any]:
    """summary.json's content from results.csv's rows (typed, as `results.row` makes them).

    A group is the cells that share every parameter but the demonstration and the seed (level,
    perception, robot, inverse, backend, and the camera rate they ran at). For each group: how
    many cells, how many finished ok, failed (by status) and left no ink; for each metric
    (`SUMMARISED`) the count, mean, median and 90th percentile (`metric_stats`); and where cells
    have a label (a recorded motion of a known action, or a scripted figure), the recognition on
    each side (``demo``: the demonstrator's drawing, ``robot``: the robot's): accuracy, the same
    per action, and the confusion table (actions x recognised figures, counts, every labelled
    cell).

    Where cells name their subject (who demonstrated: `labels`), each group also has
    ``subjects`` (`by_subject`): every headline figure per subject (cells, failed, no ink,
    recognition on each side overall and per action, the robot's ink read right of the demos
    recognised, the shape error's median and p90), the mean over the subjects, and the worst
    subject of each figure beside it: a method tuned on some people is judged on the next ones.

    Every headline is over all the cells of its group (`RULE`, which summary.json repeats):

    - recognition is over every cell whose label says what figure it should give; a cell that
      failed, or whose side recognised nothing (for the robot's drawing: no ink to read), counts
      as not recognised (the confusion table's columns ``(failed)``, ``(no ink)``, ``(none)``);
    - a metric with a worst value (`WORST`: the shape errors, the inked fraction) counts a cell
      that failed, or has no value (no ink, nothing read), as that worst value, so its ``n`` is
      every cell of the group; ``failed``, ``no_ink`` and ``missing`` say how many of them;
    - a metric without one (angles, closure, time) is over the cells that measured it, and says
      beside it how many cells failed or have no value (``worst`` null, ``n`` the cells
      measured).
    """
    groups: dict[tuple[str, ...], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault(group_key(r), []).append(r)
    out_groups: list[dict[str, Any]] = []
    for key, rs in groups.items():
        ok = [r for r in rs if _ok(r)]
        status: dict[str, int] = {}
        for r in rs:
            s = str(r.get("status") or "not run")
            status[s] = status.get(s, 0) + 1
        out_groups.append({
            **dict(zip(DIMENSIONS, key, strict=True)),
            "cells": len(rs), "ok": len(ok), "failed": len(rs) - len(ok),
            "no_ink": sum(no_ink(r) for r in rs), "status": status,
            "tries": sum(int(str(r.get("tries") or 0)) for r in rs),
            "metrics": {m: metric_stats(rs, m) for m in SUMMARISED},
            "recognition": {side: recognition(rs, side) for side in SIDES},
            "robot_of_recognised": robot_of_recognised(rs),
            "subjects": by_subject(rs),
            "programs": programs(rs),
        })
    n_ok = sum(g["ok"] for g in out_groups)
    return {"cells": len(rows) if total_cells is None else total_cells, "finished": len(rows),
            "ok": n_ok, "failed": len(rows) - n_ok,
            "no_ink": sum(g["no_ink"] for g in out_groups), "rule": RULE, "worst": WORST,
            "grouped_by": list(DIMENSIONS), "groups": out_groups}


def write(path: Path, summary: Mapping[str, Any]) -> None:
    write_atomically(path, json.dumps(summary, indent=2))


def _f(x: float | None, digits: int = 2) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def table(summary: Mapping[str, Any]) -> str:
    """The summary for the terminal: one line per group, every figure over all its cells
    (`RULE`: a failed or inkless cell is the worst shape error and not recognised)."""
    groups = summary["groups"]
    dims = shown_dimensions(summary)
    head = [*dims, "cells", "ok", "failed", "no ink", "perception deg mean/med/p90",
            "reproduction deg mean/med/p90", "shape error med/p90", "recognised demo/robot"]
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
        shape = m["drawing_shape_error"]
        lines.append([*(str(g[d]) for d in dims), str(g["cells"]), str(g["ok"]),
                      str(g["failed"]), str(g["no_ink"]), three("perception_overall_mean_deg"),
                      three("reproduction_overall_mean_deg"),
                      f"{_f(shape['median'], 3)}/{_f(shape['p90'], 3)}", " ".join(rec)])
    widths = [max(len(h), *(len(li[i]) for li in lines)) if lines else len(h)
              for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    return "\n".join([fmt.format(*head), *(fmt.format(*li) for li in lines)])


def _lost(rec: Mapping[str, Any]) -> str:
    """What of the judged cells counts as wrong for want of a reading, if any."""
    what = [f"{rec[k]} {k.replace('_', ' ')}" for k in ("failed", "no_ink", "unread")
            if rec[k]]
    return f" ({', '.join(what)})" if what else ""


def recognition_table(summary: Mapping[str, Any]) -> str:
    """Accuracy per action of each group with labelled cells, both sides (empty if none), over
    every judged cell (`RULE`)."""
    groups = [g for g in summary["groups"] if any(g["recognition"][s] for s in SIDES)]
    dims = shown_dimensions(summary)
    lines = []
    for g in groups:
        judged = {a for rec in (g["recognition"][s] for s in SIDES) if rec
                  for a, v in rec["per_action"].items() if v["judged"]}
        if not judged:  # programs only: judged in their own table (`program_table`)
            continue
        lines.append("recognised figures, " + ", ".join(str(g[d]) for d in dims)
                     + " (action, expected: demonstrator's drawing / robot's drawing)")
        demo, robot = g["recognition"]["demo"], g["recognition"]["robot"]
        ref = demo or robot
        # a demonstration run more than once (seeds, phases): also the ones right every time
        repeated = any(a["judged"] > a["demos"] for a in ref["per_action"].values())
        if repeated:
            lines[-1] += "; then the demonstrations right in every cell"
        for action, v in ref["per_action"].items():
            if action not in judged:
                continue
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
                  f"{r['correct']}/{r['judged']} = {100 * r['accuracy']:.0f}%{_lost(r)}"
                  for r in (demo, robot)]
        lines.append(f"  {'all':<8} {'':<12} {totals[0]} / {totals[1]}")
    return "\n".join(lines)


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.0f}%"


def _count(rec: Mapping[str, Any] | None) -> str:
    return "-" if rec is None or not rec["judged"] else f"{rec['correct']}/{rec['judged']}"


def subject_lines(g: Mapping[str, Any]) -> list[str]:
    """A group's per-subject table (`by_subject`), one line a subject, then the mean and the
    worst subject of each figure (empty when its cells name no subject)."""
    subj = g.get("subjects")
    if not subj:
        return []
    lines = [f"  {'subject':<8} {'cells':>5} {'failed':>6} {'recognised demo':>15} "
             f"{'robot':>7} {'ink of recognised':>17} {'shape med/p90':>13}"]
    for name, v in subj["per_subject"].items():
        rec, shape = v["recognition"], v["shape_error"]
        lines.append(f"  {name:<8} {v['cells']:>5} {v['failed']:>6} {_count(rec['demo']):>15} "
                     f"{_count(rec['robot']):>7} {_count(v['robot_of_recognised']):>17} "
                     f"{_f(shape['median'], 3) + '/' + _f(shape['p90'], 3):>13}")
    mean, worst = subj["mean"], subj["worst"]

    def w(name: str, pct: bool) -> str:
        x = worst[name]
        return "-" if x is None else f"{x['subject']} " + (
            _pct(x["value"]) if pct else _f(x["value"], 3))

    lines.append(f"  {'mean':<8} {'':>5} {'':>6} {_pct(mean['demo_accuracy']):>15} "
                 f"{_pct(mean['robot_accuracy']):>7} {_pct(mean['robot_of_recognised']):>17} "
                 f"{_f(mean['shape_error_median'], 3) + '/' + _f(mean['shape_error_p90'], 3):>13}")
    lines.append(f"  worst: demo {w('demo_accuracy', True)}, robot {w('robot_accuracy', True)},"
                 f" ink of recognised {w('robot_of_recognised', True)}, shape median "
                 f"{w('shape_error_median', False)}, p90 {w('shape_error_p90', False)}")
    return lines


def subject_table(summary: Mapping[str, Any]) -> str:
    """The per-subject table of each group whose cells name their subject (empty if none)."""
    dims = shown_dimensions(summary)
    lines = []
    for g in summary["groups"]:
        mine = subject_lines(g)
        if mine:
            lines += ["per subject, " + ", ".join(str(g[d]) for d in dims), *mine]
    return "\n".join(lines)

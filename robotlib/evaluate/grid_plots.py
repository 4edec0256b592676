"""The pictures of an evaluation: error distributions per group, the confusion tables and the
accuracy per action (matplotlib's Figure API, no global state)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robotlib.evaluate.grid import DIMENSIONS
from robotlib.evaluate.labels import SIDES
from robotlib.evaluate.summary import WORST_SHAPE_ERROR, group_key, metric_values

ERRORS = (("perception_overall_mean_deg", "perception\nstick figure error (deg)"),
          ("reproduction_overall_mean_deg", "reproduction\nrobot's stick figure error (deg)"),
          ("drawing_shape_error", "drawing\nshape error (0 = same shape, "
           f"{WORST_SHAPE_ERROR:g} = worst)"))
SIDE_TITLE = {"demo": "the demonstrator's drawing", "robot": "the robot's drawing"}


def _varying(groups: Sequence[Mapping[str, Any]]) -> list[str]:
    """The grouping parameters that differ between groups (level and perception at least)."""
    dims = [d for d in DIMENSIONS if len({str(g[d]) for g in groups}) > 1]
    return dims or ["level", "perception"]


def _group_label(g: Mapping[str, Any], dims: Sequence[str]) -> str:
    return "\n".join(str(g[d]) for d in dims)


def plot_errors(path: Path, rows: Sequence[Mapping[str, Any]],
                summary: Mapping[str, Any]) -> None:
    """One panel per error metric: its distribution over the cells of each group (box and every
    cell as a dot), over the same values as summary.json (`summary.metric_values`): a metric
    with a worst value shows every cell, those that failed or left no ink as red crosses at
    it; a metric without one, the cells that measured it, the others counted beside it."""
    from matplotlib.figure import Figure

    groups = summary["groups"]
    dims = _varying(groups)
    fig = Figure(figsize=(max(10.0, 1.6 * len(groups) * len(ERRORS)), 5.0))
    axes = np.atleast_1d(fig.subplots(1, len(ERRORS)))
    rng = np.random.default_rng(0)  # only the dots' horizontal jitter
    for ax, (column, title) in zip(axes, ERRORS, strict=True):
        data, charged, ticks = [], [], []
        for g in groups:
            key = tuple(str(g[d]) for d in DIMENSIONS)
            values, counts = metric_values([r for r in rows if group_key(r) == key], column)
            lost = counts["failed"] + counts["no_ink"] + counts["missing"]
            measured = len(values) - lost if counts["worst"] is not None else len(values)
            data.append(np.array(values, dtype=float))
            charged.append(lost if counts["worst"] is not None else 0)
            ticks.append(f"{_group_label(g, dims)}\nn={len(values)}" + (
                f"\n{lost} at worst" if counts["worst"] is not None and lost else
                f"\n{lost} without" if lost else "") + ("" if measured else "\n(none measured)"))
        positions = np.arange(1, len(groups) + 1)
        shown = [(p, d, c) for p, d, c in zip(positions, data, charged, strict=True) if d.size]
        if shown:
            ax.boxplot([d for _, d, _ in shown], positions=[p for p, _, _ in shown], widths=0.5,
                       showfliers=False)
            for p, d, c in shown:
                good, worst = d[:d.size - c], d[d.size - c:]
                ax.plot(p + rng.uniform(-0.12, 0.12, good.size), good, ".", color="C0",
                        alpha=0.5, ms=4)
                if worst.size:
                    ax.plot(p + rng.uniform(-0.12, 0.12, worst.size), worst, "x", color="C3",
                            ms=5)
        else:
            ax.text(0.5, 0.5, "no finished cells", ha="center", va="center",
                    transform=ax.transAxes)
        ax.set_xticks(positions, ticks, fontsize=8)
        ax.set_xlim(0.4, len(groups) + 0.6)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle(f"error distributions per {' / '.join(dims)} ({summary['finished']} cells "
                 f"finished: {summary['ok']} ok, {summary['failed']} failed, "
                 f"{summary['no_ink']} without ink)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def _labelled_groups(summary: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    return [g for g in summary["groups"]
            if any(g["recognition"][s] is not None for s in SIDES)]


def plot_confusion(path: Path, summary: Mapping[str, Any]) -> bool:
    """The confusion tables (actions x recognised figures, counts) of each group with labelled
    cells, the demonstrator's drawing beside the robot's. False (nothing written) without
    labelled cells."""
    from matplotlib.figure import Figure

    groups = _labelled_groups(summary)
    if not groups:
        return False
    dims = _varying(summary["groups"])
    n_actions = max(len(g["recognition"][s]["confusion"]["actions"]) for g in groups
                    for s in SIDES if g["recognition"][s] is not None)
    fig = Figure(figsize=(12, max(3.5, (0.45 * n_actions + 1.8)) * len(groups)))
    axes = np.array(fig.subplots(len(groups), len(SIDES), squeeze=False))
    for row_axes, g in zip(axes, groups, strict=True):
        for ax, side in zip(row_axes, SIDES, strict=True):
            rec = g["recognition"][side]
            if rec is None:
                ax.set_axis_off()
                continue
            c = rec["confusion"]
            counts = np.array(c["counts"], dtype=float)
            ax.imshow(counts, cmap="Blues", aspect="auto", vmin=0)
            for (i, j), n in np.ndenumerate(counts):
                if n:
                    ax.text(j, i, f"{int(n)}", ha="center", va="center", fontsize=9,
                            color="white" if n > counts.max() / 2 else "black")
            expected = [rec["per_action"][a]["expected"] for a in c["actions"]]
            ax.set_yticks(range(len(c["actions"])),
                          [f"{a} ({e})" if e else a for a, e in zip(c["actions"], expected,
                                                                     strict=True)], fontsize=8)
            ax.set_xticks(range(len(c["recognised"])), c["recognised"], fontsize=8,
                          rotation=30, ha="right")
            ax.set_xlabel("recognised")
            ax.set_ylabel("action (expected figure)")
            acc = "-" if rec["accuracy"] is None else (
                f"{rec['correct']}/{rec['judged']} = {100 * rec['accuracy']:.0f}%")
            ax.set_title(f"{SIDE_TITLE[side]}: {_group_label(g, dims).replace(chr(10), ', ')}"
                         f"\naccuracy {acc}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return True


def plot_accuracy(path: Path, summary: Mapping[str, Any]) -> bool:
    """Accuracy per action (the actions whose expected figure is known), one bar per group, for
    each side. False (nothing written) when no cell can be judged."""
    from matplotlib.figure import Figure

    groups = _labelled_groups(summary)
    actions: list[str] = []
    for g in groups:
        for s in SIDES:
            rec = g["recognition"][s]
            if rec is not None:
                actions += [a for a, v in rec["per_action"].items()
                            if v["judged"] and a not in actions]
    if not actions:
        return False
    dims = _varying(summary["groups"])
    fig = Figure(figsize=(max(9.0, 0.9 * len(actions) * max(1, len(groups)) + 2.5), 7.5))
    axes = fig.subplots(len(SIDES), 1, sharex=True)
    width = 0.8 / len(groups)
    x = np.arange(len(actions))
    for ax, side in zip(np.atleast_1d(axes), SIDES, strict=True):
        for k, g in enumerate(groups):
            rec = g["recognition"][side]
            acc = [np.nan if rec is None or rec["per_action"].get(a, {}).get("accuracy") is None
                   else 100 * rec["per_action"][a]["accuracy"] for a in actions]
            xs = x - 0.4 + width * (k + 0.5)
            ax.bar(xs, np.nan_to_num(acc, nan=0.0), width,
                   label=_group_label(g, dims).replace("\n", ", "))
            for xi, a in zip(xs, actions, strict=True):
                v = None if rec is None else rec["per_action"].get(a)
                if v is not None and v["judged"]:
                    ax.text(xi, 100 * (v["accuracy"] or 0.0) + 1.5,
                            f"{v['correct']}/{v['judged']}", ha="center", fontsize=7)
        ax.set_ylim(0, 112)
        ax.set_ylabel("accuracy (%)")
        ax.set_title(f"figure recognised on {SIDE_TITLE[side]}, per action", fontsize=10)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    expected: dict[str, str | None] = {}
    for g in groups:
        for s in SIDES:
            rec = g["recognition"][s]
            if rec is not None:
                for a in actions:
                    if a in rec["per_action"]:
                        expected.setdefault(a, rec["per_action"][a]["expected"])
    np.atleast_1d(axes)[-1].set_xticks(x, [f"{a}\n{expected.get(a) or ''}" for a in actions],
                                       fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return True


def plot_subjects(path: Path, summary: Mapping[str, Any]) -> bool:
    """Per subject (`summary.by_subject`), one bar per group: the figure recognised on each
    side, and the shape error's median and p90. False (nothing written) when no group's cells
    name more than one subject."""
    from matplotlib.figure import Figure

    groups = [g for g in summary["groups"] if g.get("subjects")
              and len(g["subjects"]["subjects"]) > 1]
    if not groups:
        return False
    subjects: list[str] = []
    for g in groups:
        subjects += [s for s in g["subjects"]["subjects"] if s not in subjects]
    dims = _varying(summary["groups"])
    panels = [("demo_accuracy", f"figure recognised on {SIDE_TITLE['demo']} (%)"),
              ("robot_accuracy", f"figure recognised on {SIDE_TITLE['robot']} (%)"),
              ("shape_error_median", "shape error, median"),
              ("shape_error_p90", "shape error, p90")]
    fig = Figure(figsize=(max(9.0, 0.7 * len(subjects) * len(groups) + 3.0), 10.0))
    axes = fig.subplots(len(panels), 1, sharex=True)
    width = 0.8 / len(groups)
    x = np.arange(len(subjects))
    for ax, (name, title) in zip(axes, panels, strict=True):
        pct = name.endswith("accuracy")
        for k, g in enumerate(groups):
            per = g["subjects"]["per_subject"]
            ys = [per[s]["figures"][name] if s in per else None for s in subjects]
            vals = np.array([np.nan if y is None else (100 * y if pct else y) for y in ys])
            ax.bar(x - 0.4 + width * (k + 0.5), np.nan_to_num(vals, nan=0.0), width,
                   label=_group_label(g, dims).replace("\n", ", "))
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3, axis="y")
        if pct:
            ax.set_ylim(0, 105)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    axes[-1].set_xticks(x, subjects, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return True


#: The pictures `plot_all` may write.
PLOTS = ("errors.png", "confusion.png", "accuracy.png", "subjects.png")


def plot_all(out: Path, rows: Sequence[Mapping[str, Any]], summary: Mapping[str, Any]
             ) -> list[str]:
    """Every picture of the evaluation into ``out``; returns the files written."""
    written = []
    if rows:
        plot_errors(out / "errors.png", rows, summary)
        written.append("errors.png")
    if plot_confusion(out / "confusion.png", summary):
        written.append("confusion.png")
    if plot_accuracy(out / "accuracy.png", summary):
        written.append("accuracy.png")
    if plot_subjects(out / "subjects.png", summary):
        written.append("subjects.png")
    return written

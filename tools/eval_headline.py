"""The headline figures of a `robotlib evaluate` run, from its summary.json, one line a group.

Usage: python tools/eval_headline.py OUT_DIR [OUT_DIR ...]

Per group (level, perception, ...): the cells (ok / failed / no ink), the demonstrated figure
and the robot's ink read as the labelled figure (correct / judged, per action where the grid
has actions), and the shape error's median and p90 with the number of cells they are over
(failed and inkless cells at the worst value: `robotlib.evaluate.summary`). Where the cells
name their subjects, then one line a subject (recognised on each side, the robot's ink read
right of the demonstrations recognised, the shape error) and the worst subject of each figure.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any


def _recognition(r: dict[str, Any]) -> str:
    line = f"{r['correct']}/{r['judged']}"
    actions = r.get("per_action") or {}
    if actions:
        line += " (" + ", ".join(f"{a} {v['correct']}/{v['judged']}"
                                 for a, v in actions.items()) + ")"
    return line


def headline(summary: dict[str, Any]) -> list[str]:
    """The summary's groups in words, one line each."""
    lines = [f"cells {summary['cells']} (ok {summary['ok']}, failed {summary['failed']}, "
             f"no ink {summary['no_ink']})"]
    for g in summary["groups"]:
        name = ".".join(str(g[k]) for k in ("level", "perception") if k in g)
        parts = [f"{name}: cells {g['cells']} (failed {g['failed']}, no ink {g['no_ink']})"]
        rec = g.get("recognition") or {}
        for side in ("demo", "robot"):
            if side in rec:
                parts.append(f"{side} {_recognition(rec[side])}")
        shape = (g.get("metrics") or {}).get("drawing_shape_error")
        if shape:
            parts.append(f"shape error median {shape['median']:.3f} p90 {shape['p90']:.3f} "
                         f"over {shape['n']}")
        lines.append("; ".join(parts))
        lines += _subjects(g.get("subjects"))
    return lines


def _count(r: dict[str, Any] | None) -> str:
    return "-" if not r or not r["judged"] else f"{r['correct']}/{r['judged']}"


def _subjects(subj: dict[str, Any] | None) -> list[str]:
    if not subj:
        return []
    lines = []
    for name, v in subj["per_subject"].items():
        rec, shape = v["recognition"], v["shape_error"]
        actions = (rec["demo"] or {}).get("per_action") or {}
        per = ", ".join(f"{a} {_count(x)}" for a, x in actions.items())
        med = "-" if shape["median"] is None else f"{shape['median']:.3f}"
        p90 = "-" if shape["p90"] is None else f"{shape['p90']:.3f}"
        lines.append(f"  {name}: cells {v['cells']} (failed {v['failed']}); demo "
                     f"{_count(rec['demo'])}" + (f" ({per})" if per else "")
                     + f"; robot {_count(rec['robot'])}; ink of recognised "
                     f"{_count(v['robot_of_recognised'])}; shape error median {med} p90 {p90}")
    worst = [f"{k} {w['subject']} {w['value']:.3f}" for k, w in subj["worst"].items() if w]
    lines.append("  worst subject: " + ", ".join(worst))
    return lines


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    for folder in argv:
        path = Path(folder) / "summary.json"
        try:
            summary = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            print(f"{path}: {exc}", file=sys.stderr)
            return 2
        print(f"# {folder}")
        print("\n".join(headline(summary)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

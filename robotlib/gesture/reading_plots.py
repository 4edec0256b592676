"""Pictures of the goal levels: a confusion table, demonstrations with what was read, and how
each clip reads across sampling phases.

matplotlib's non-interactive Agg backend is chosen inside each function (never at import).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.gesture.records import GestureReading

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from robotlib.gesture.evaluate import ClipResult, PhaseSweep


def _pyplot() -> Any:
    """matplotlib.pyplot on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt: Any, fig: Any, out: str | Path, dpi: int) -> Path:
    """Lay ``fig`` out, write it to ``out`` (parent folders made) at ``dpi`` and close it."""
    fig.tight_layout()
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _label(kind: str, direction: str | None) -> str:
    return kind if direction is None else f"{kind} {direction}"


def plot_confusion(rows: Sequence[ClipResult], out: str | Path, title: str | None = None
                   ) -> Path:
    """The expected figures (rows) against the recognised ones (columns), as counts."""
    plt = _pyplot()
    expected = sorted({_label(r.expected_kind, r.expected_direction) for r in rows})
    found = sorted({_label(r.kind, r.direction if r.expected_direction or r.kind != r.expected_kind
                           else None) for r in rows} | set(expected))
    table = np.zeros((len(expected), len(found)), dtype=int)
    for r in rows:
        shown = r.direction if r.expected_direction or r.kind != r.expected_kind else None
        table[expected.index(_label(r.expected_kind, r.expected_direction)),
              found.index(_label(r.kind, shown))] += 1
    fig, ax = plt.subplots(figsize=(1.0 + 0.75 * len(found), 1.2 + 0.55 * len(expected)))
    ax.imshow(table, cmap="Blues")
    for (i, j), n in np.ndenumerate(table):
        if n:
            ax.text(j, i, str(n), ha="center", va="center",
                    color="white" if n > table.max() / 2 else "black")
    ax.set_xticks(range(len(found)), found, rotation=45, ha="right")
    ax.set_yticks(range(len(expected)), expected)
    ax.set_xlabel("recognised")
    ax.set_ylabel("expected")
    correct = sum(r.correct for r in rows)
    ax.set_title(title or f"{correct}/{len(rows)} clips recognised")
    return _save(plt, fig, out, dpi=110)


def draw_reading(ax: Axes, path_m: NDArray[np.float64], reading: GestureReading,
                 title: str = "") -> None:
    """On ``ax``: the whole hand path on the drawing plane (grey), the drawing part (blue, its
    start a dot), and the clean figure (red, its start a triangle)."""
    part = reading.part
    uv = reading.plane.project(path_m)
    ax.plot(uv[:, 0], uv[:, 1], color="0.75", lw=1, label="approach and retreat")
    d = reading.path_uv_m
    ax.plot(d[:, 0], d[:, 1], ".-", color="tab:blue", lw=1, ms=4,
            label=f"drawing part {part.first}-{part.last}")
    ax.plot(*d[0], "o", color="tab:blue", ms=6)
    for k, s in enumerate(reading.figure.strokes):
        ax.plot(s[:, 0], s[:, 1], "-", color="tab:red", lw=2.2, alpha=0.8,
                label="clean figure" if k == 0 else None)
        ax.plot(*s[0], "^", color="tab:red", ms=7)
    f = reading.figure
    ax.set_title(f"{title}\n{_label(f.kind, f.direction)}"
                 f"{'' if f.corners is None else f', {f.corners} corners'}", fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlabel("u (m, demonstrator's right)", fontsize=8)
    ax.set_ylabel("v (m, up)", fontsize=8)


def plot_reading(path_m: NDArray[np.float64], reading: GestureReading, out: str | Path,
                 title: str = "") -> Path:
    """One demonstration and what was read from it (see `draw_reading`)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(4.5, 5))
    draw_reading(ax, path_m, reading, title)
    ax.legend(fontsize=7, loc="lower right")
    return _save(plt, fig, out, dpi=110)


def plot_actions(rows: Sequence[ClipResult], out: str | Path, per_action: int = 2) -> Path:
    """A grid: per action (rows) the first ``per_action`` clips read (columns)."""
    plt = _pyplot()
    actions = sorted({r.action for r in rows}, key=lambda a: int(a[1:]))
    fig, axes = plt.subplots(len(actions), per_action, squeeze=False,
                             figsize=(4.2 * per_action, 4.4 * len(actions)))
    for i, action in enumerate(actions):
        clips = [r for r in rows if r.action == action][:per_action]
        for j in range(per_action):
            ax = axes[i, j]
            if j >= len(clips):
                ax.axis("off")
                continue
            r = clips[j]
            draw_reading(ax, r.path_m, r.reading,
                         f"{r.clip}: expected {_label(r.expected_kind, r.expected_direction)}")
    axes[0, 0].legend(fontsize=7, loc="lower right")
    return _save(plt, fig, out, dpi=80)


def plot_phase_sweep(rows: Sequence[PhaseSweep], out: str | Path) -> Path:
    """Clips (rows, by action) against sampling phases (columns): green where the clip is read
    as expected, red with what it was read as where not."""
    if not rows:
        raise BadInput("plot_phase_sweep: no clips to draw")
    plt = _pyplot()
    from matplotlib.colors import ListedColormap

    n = len(rows[0].readings)
    right = np.array([[r.correct for r in s.readings] for s in rows], dtype=float)
    fig, ax = plt.subplots(figsize=(2.5 + 0.9 * n, 1.0 + 0.24 * len(rows)))
    ax.imshow(right, cmap=ListedColormap(["#f2b8b5", "#cde8c8"]), vmin=0, vmax=1,
              aspect="auto")
    for i, s in enumerate(rows):
        for k, r in enumerate(s.readings):
            if not r.correct:
                ax.text(k, i, _label(r.kind, r.direction), ha="center", va="center", fontsize=5)
    ax.set_xticks(range(n), [f"{k}/{n}" for k in range(n)], fontsize=7)
    ax.set_yticks(range(len(rows)), [f"{s.clip} ({s.n_correct}/{n})" for s in rows], fontsize=6)
    ax.set_xlabel("sampling phase (of a frame)")
    total = int(right.sum())
    ax.set_title(f"{total}/{right.size} readings as expected; "
                 f"{sum(s.n_correct == n for s in rows)}/{len(rows)} clips at every phase",
                 fontsize=9)
    return _save(plt, fig, out, dpi=100)

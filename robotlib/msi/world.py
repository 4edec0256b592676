"""The 2-D toy world of thesis §4.4 (Fig. 4.7): board, blue targets, actor and watcher; rendering.

Owns: `WorldLayout` (the fixed geometry), `Scene` (one trial's targets and postures, drawn from
a seeded generator), `watcher_view` (the scene as the watcher perceives it) and the drawing of
frames to PNG and to an animated GIF (matplotlib's PillowWriter). Colours follow Fig. 4.7: the
actor is green, the watcher red, the targets blue; the current inference is ringed in red.

World frame = board frame: origin at the board's lower-left corner, x along its width, y up,
metres. The actor stands below the board facing up; the watcher stands above it facing down,
so the watcher's view of the actor is rotated by 180 degrees.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from robotlib import scenes
from robotlib.common.errors import BadInput
from robotlib.msi.arm import ArmGeometry, Pose2D, forward, inverse
from robotlib.msi.watcher import WatcherView

if TYPE_CHECKING:
    from matplotlib.axes import Axes

FloatArray = NDArray[np.float64]
MAX_TARGETS = 100


@dataclass(frozen=True)
class WorldLayout:
    """Fixed geometry of the toy world (metres, radians); the default is the scene data
    `robotlib/scenes/msi.toml` (`default`)."""

    board_size_m: tuple[float, float]
    actor_base: Pose2D
    watcher_base: Pose2D
    target_region_m: tuple[float, float, float, float]  # x0, y0, x1, y1
    rest_hand_m: tuple[float, float]  # the actor's rest hand, body frame
    rest_jitter_m: float  # uniform jitter of the rest hand per trial
    min_separation_m: float  # between targets (shrunk for many targets)

    @classmethod
    def default(cls) -> WorldLayout:
        d = scenes.load("msi")

        def pose(p: dict[str, float]) -> Pose2D:
            return Pose2D(float(p["x_m"]), float(p["y_m"]), math.radians(p["heading_deg"]))

        x0, y0, x1, y1 = (float(v) for v in d["target_region_m"])
        bw, bh = (float(v) for v in d["board_size_m"])
        hx, hy = (float(v) for v in d["rest_hand_m"])
        return cls((bw, bh), pose(d["actor_base"]), pose(d["watcher_base"]), (x0, y0, x1, y1),
                   (hx, hy), float(d["rest_jitter_m"]), float(d["min_separation_m"]))


@dataclass(frozen=True, eq=False)
class Scene:
    """One trial's world: where the targets are and which one the actor goes for."""

    layout: WorldLayout
    targets_m: FloatArray  # (K, 2) world frame
    true_index: int
    rest_theta_rad: FloatArray  # (2,) the actor's starting posture

    @property
    def true_target_m(self) -> FloatArray:
        return self.targets_m[self.true_index]


def _place_targets(rng: np.random.Generator, n: int, layout: WorldLayout) -> FloatArray:
    x0, y0, x1, y1 = layout.target_region_m
    area = (x1 - x0) * (y1 - y0)
    separation = min(layout.min_separation_m, 0.6 * math.sqrt(area / n))
    for _attempt in range(50):
        points: list[FloatArray] = []
        for _ in range(200 * n):
            p = rng.uniform([x0, y0], [x1, y1])
            if all(np.hypot(*(p - q)) >= separation for q in points):
                points.append(p)
                if len(points) == n:
                    return np.array(points)
    raise BadInput(f"could not place {n} targets {separation:.3f} m apart; use fewer targets")


def make_scene(
    rng: np.random.Generator, n_targets: int, geom: ArmGeometry, layout: WorldLayout | None = None
) -> Scene:
    """Random targets on the board, a random true one, and a jittered rest posture."""
    layout = layout or WorldLayout.default()
    if not 1 <= n_targets <= MAX_TARGETS:
        raise BadInput(f"the number of targets must be 1..{MAX_TARGETS}, got {n_targets}")
    targets = _place_targets(rng, n_targets, layout)
    true_index = int(rng.integers(n_targets))
    rest = np.asarray(layout.rest_hand_m) + rng.uniform(-1, 1, size=2) * layout.rest_jitter_m
    return Scene(layout, targets, true_index, inverse(geom, rest))


def watcher_view(scene: Scene) -> WatcherView:
    """The scene in the watcher's own frame: the actor's pose, the board and the targets."""
    wb = scene.layout.watcher_base
    return WatcherView(
        actor_base=scene.layout.actor_base.relative_to(wb),
        board=Pose2D(0.0, 0.0, 0.0).relative_to(wb),
        board_size_m=scene.layout.board_size_m,
        targets_m=wb.to_local(scene.targets_m),
    )


@dataclass(frozen=True, eq=False)
class Frame:
    """What one animation frame shows (world frame, metres)."""

    actor_theta_rad: FloatArray  # (2,)
    trail_m: FloatArray  # (m, 2) the observed hand so far
    guess_m: FloatArray | None  # the watcher's current inference
    guess_index: int | None  # for the exhaustive search
    correct: bool
    caption: str
    guess_history_m: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))


def _arm_points(geom: ArmGeometry, base: Pose2D, theta: FloatArray) -> FloatArray:
    elbow, hand = forward(geom, theta)
    return base.to_parent(np.array([[0.0, 0.0], elbow, hand]))


def draw_frame(ax: Axes, scene: Scene, geom: ArmGeometry, frame: Frame) -> None:
    """Draw one frame of the world on a matplotlib Axes."""
    from matplotlib.patches import Rectangle

    lay = scene.layout
    w, h = lay.board_size_m
    ax.clear()
    ax.add_patch(Rectangle((0, 0), w, h, facecolor="#f4f1e8", edgecolor="0.4", lw=1.5))
    t = scene.targets_m
    ax.scatter(t[:, 0], t[:, 1], s=90, c="tab:blue", zorder=3, label="targets")
    for i, p in enumerate(t):
        ax.annotate(str(i), p, xytext=(6, 6), textcoords="offset points", color="tab:blue",
                    fontsize=9)
    ax.scatter(scene.true_target_m[0], scene.true_target_m[1], s=260, facecolors="none",
               edgecolors="tab:green", lw=1.5, zorder=3, label="actor's target")
    if len(frame.trail_m):
        ax.plot(frame.trail_m[:, 0], frame.trail_m[:, 1], ".", color="tab:green", ms=3,
                alpha=0.6)
    actor = _arm_points(geom, lay.actor_base, frame.actor_theta_rad)
    ax.plot(actor[:, 0], actor[:, 1], "-o", color="tab:green", lw=4, ms=6, zorder=4,
            label="actor")
    wb = np.array([lay.watcher_base.x_m, lay.watcher_base.y_m])
    if len(frame.guess_history_m):
        ax.plot(frame.guess_history_m[:, 0], frame.guess_history_m[:, 1], "-", color="tab:red",
                lw=0.8, alpha=0.4)
    if frame.guess_m is not None:
        # The watcher points its own arm half-way towards what it believes the target is.
        point_w = lay.watcher_base.to_local(wb + 0.5 * (frame.guess_m - wb))
        watcher = _arm_points(geom, lay.watcher_base, inverse(geom, point_w))
        ax.plot([watcher[-1, 0], frame.guess_m[0]], [watcher[-1, 1], frame.guess_m[1]], "--",
                color="tab:red", lw=1)
        marker = "o" if frame.guess_index is not None else "X"
        ax.scatter(frame.guess_m[0], frame.guess_m[1], s=420 if marker == "o" else 160,
                   marker=marker, facecolors="none" if marker == "o" else "tab:red",
                   edgecolors="tab:red", lw=2.5, zorder=5, label="watcher's inference")
    else:
        watcher = _arm_points(geom, lay.watcher_base, inverse(geom, lay.rest_hand_m))
    ax.plot(watcher[:, 0], watcher[:, 1], "-o", color="tab:red", lw=4, ms=6, zorder=4,
            label="watcher")
    for base, colour in ((lay.actor_base, "tab:green"), (lay.watcher_base, "tab:red")):
        ax.add_patch(Rectangle((base.x_m - 0.08, base.y_m - 0.05), 0.16, 0.1, color=colour,
                               alpha=0.35))
    ax.set_title(frame.caption, fontsize=10, color="tab:green" if frame.correct else "black")
    ax.set_xlim(-0.15, w + 0.15)
    ax.set_ylim(lay.actor_base.y_m - 0.12, lay.watcher_base.y_m + 0.12)
    ax.set_aspect("equal")
    ax.set_xlabel("board x (m)")
    ax.set_ylabel("board y (m)")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.85, bbox_to_anchor=(1.01, 1.0))


def save_png(path: Path, scene: Scene, geom: ArmGeometry, frames: Sequence[Frame]) -> Path:
    """A strip of frames (e.g. start, middle, end) side by side, as one PNG."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.2 * len(frames), 4.6))
    axes = fig.subplots(1, len(frames), squeeze=False)
    for ax, frame in zip(axes[0], frames, strict=True):
        draw_frame(ax, scene, geom, frame)
        if ax is not axes[0][-1]:
            ax.get_legend().remove()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    return path


def save_gif(
    path: Path, scene: Scene, geom: ArmGeometry, frames: Sequence[Frame], fps: int = 4
) -> Path:
    """All frames as an animated GIF (matplotlib's PillowWriter)."""
    from matplotlib.animation import PillowWriter
    from matplotlib.figure import Figure

    if not frames:
        raise BadInput("an animation needs at least one frame")
    fig = Figure(figsize=(7.0, 4.8))
    ax = fig.subplots()
    fig.subplots_adjust(left=0.09, right=0.74, bottom=0.1, top=0.92)

    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(path), dpi=80):
        for i, frame in enumerate(frames):
            if i == 0 or frame is not frames[i - 1]:  # a held frame needs no redraw
                draw_frame(ax, scene, geom, frame)
            writer.grab_frame()
    return path

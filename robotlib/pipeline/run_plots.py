"""The pictures of an imitation run: the two drawings side by side, the joints, and one frame
of what the robot's camera saw."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotlib.backends.ink import ink_image
from robotlib.backends.world import BoardPose, PenTrace, RenderedView
from robotlib.pipeline.drawing import Drawing
from robotlib.robots.description import PenSpec

PHOTO_PX_PER_M = 2000.0  # the drawing's photograph: half a millimetre per pixel

MARKER_RGB = {"green": (0.1, 0.8, 0.1), "red": (0.9, 0.1, 0.1), "yellow": (0.95, 0.85, 0.1)}


def figure_label(figure: dict[str, object] | None) -> str:
    """A recognised figure in words: "line left", "circle cw", "triangle ccw", "nothing".

    >>> figure_label({"kind": "circle", "direction": "cw"}), figure_label(None)
    ('circle cw', 'nothing')
    """
    if figure is None:
        return "nothing"
    direction = figure.get("direction")
    return f"{figure['kind']}" + ("" if direction is None else f" {direction}")


def program_of_several(program: list[dict[str, object]] | None) -> bool:
    """Whether a program (metrics.json's ``drawing.program``) holds more than one figure.

    >>> program_of_several([{"repeat": 2, "figure": {"kind": "circle"}}])
    True
    """
    return program is not None and sum(int(str(i.get("repeat", 1))) for i in program) > 1


def plot_drawing(path: Path, d: Drawing, title: str, trace: PenTrace | None = None,
                 pen: PenSpec | None = None) -> None:
    """The demonstrator's figure beside the robot's board as a photograph shows it: its ink,
    darker where the pen pressed harder (thesis Figs. 4.23-4.28). Without ink (a backend with no
    contact) the robot's side is its pen's forward-model path, said so."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.5, 5.0))
    left, right = fig.subplots(1, 2)
    if d.demo_uv is None:
        left.text(0.5, 0.5, "no ground truth in this log", ha="center", va="center",
                  transform=left.transAxes)
    else:
        uv = np.asarray(d.demo_uv) * 100.0
        left.plot(uv[:, 0], uv[:, 1], "-", color="C0", lw=2)
        left.plot(uv[0, 0], uv[0, 1], "o", color="k", ms=6, label="start")
        left.plot(uv[-1, 0], uv[-1, 1], "s", color="k", ms=6, mfc="none", label="end")
        left.set_aspect("equal", adjustable="datalim")
        left.legend(loc="best", fontsize=8)
        left.grid(alpha=0.3)
    left.set_xlabel("across the board, to the drawer's right of the shoulder (cm)")
    left.set_ylabel("up the board, above the shoulder (cm)")
    truth = "" if d.true_figure is None else f" (truth: {figure_label(d.true_figure)})"
    several = program_of_several(d.program)
    if several:  # the figures as drawn, side by side, and the program read
        true = "" if d.true_program is None else "\ntruth: " + ", ".join(
            figure_label(f) for f in d.true_program)
        left.set_title(f"demonstrator: read as {d.program_text}{true}", fontsize=9)
    else:
        left.set_title(f"demonstrator: read as {figure_label(d.demo_figure)}{truth}\n"
                       f"classified '{d.demo_class}'", fontsize=9)
    if trace is not None and pen is not None:
        w, h = (100.0 * v for v in trace.board.size_m)
        img = ink_image(trace, PHOTO_PX_PER_M, pen.rated_force_n[1], pen.ink_threshold_n)
        right.imshow(img, extent=(-w / 2, w / 2, -h / 2, h / 2))
        if len(d.planned_uv):
            pl = d.planned_uv * 100.0
            right.plot(pl[:, 0], pl[:, 1], ":", color="C3", lw=0.9, alpha=0.9, zorder=3,
                       label="planned pen path (the targets)")
            right.legend(loc="lower right", fontsize=7)
        stats = d.pen
        note = "" if stats is None else (
            f"{stats.strokes} stroke(s), force mean {stats.mean_force_n:.2f} N, max "
            f"{stats.max_force_n:.2f} N")
        read = f"{d.robot_program_text}\n" if several else (
            f"{figure_label(d.robot_figure)}\nclassified '{d.robot_class}'; ")
        right.set_title(f"robot's board (ink, drawn from the {d.drawn_from}): read as "
                        f"{read}{note}", fontsize=9)
        right.set_xlabel("across the robot's board, to its right (cm)")
        right.set_ylabel("up the board (cm)")
        if len(d.robot_uv):  # frame the ink, with the board's paper around it
            both = np.concatenate([d.robot_uv, d.planned_uv])  # planned: NaN between strokes
            lo, hi = np.nanmin(both, axis=0), np.nanmax(both, axis=0)
            mid, half = 50.0 * (lo + hi), 50.0 * float(np.max(hi - lo)) + 2.0
            right.set_xlim(mid[0] - half, mid[0] + half)
            right.set_ylim(mid[1] - half, mid[1] + half)
    else:
        uv = np.asarray(d.robot_uv) * 100.0
        right.plot(uv[:, 0], uv[:, 1], "-", color="C3", lw=2)
        right.set_aspect("equal", adjustable="datalim")
        right.grid(alpha=0.3)
        right.set_title(f"robot: {d.source}: read as {figure_label(d.robot_figure)}, "
                        f"classified '{d.robot_class}'", fontsize=9)
        right.set_xlabel("across the robot's board, to its right (cm)")
        right.set_ylabel("up the board (cm)")
    shape = "n/a" if d.shape_error is None else f"{d.shape_error:.3f}"
    close = "n/a" if d.closure is None else f"{d.closure:.3f}"
    nothing = "" if d.no_drawing_reason is None else f"; no drawing: {d.no_drawing_reason}"
    fig.suptitle(f"{title}, level {d.level}\nshape error {shape} (0 = same shape), closure "
                 f"{close}{nothing}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def collision_lines(summary: dict[str, Any] | None) -> list[str]:
    """An execution's collisions (`CollisionTrace.summary`) in words, for the scene view.

    >>> collision_lines({"count": 0, "contacts": []})
    ['collisions: none']
    >>> collision_lines({"count": 1, "max_force_n": 2.5, "contacts": [
    ...     {"link": "r_wrist", "other": "board", "start_s": 0.5, "steps": 24}]})
    ['collisions: 1, max 2.5 N (red balls)', 'r_wrist - board at 0.50 s, 24 steps']
    """
    if summary is None:
        return []
    if not summary["count"]:
        return ["collisions: none"]
    contacts = summary["contacts"]
    lines = [f"collisions: {summary['count']}, max {summary['max_force_n']:.1f} N (red balls)"]
    lines += [f"{c['link']} - {c['other']} at {c['start_s']:.2f} s, {c['steps']} steps"
              for c in contacts[:SCENE_LISTED]]
    if summary["count"] > SCENE_LISTED:
        lines.append(f"... and {summary['count'] - SCENE_LISTED} more")
    return lines


SCENE_LISTED = 6  # collisions listed on a scene view


def board_line(board: BoardPose) -> str:
    """The board as scene.png states it: size, where it stands, its tilt and keep-outs.

    >>> board_line(BoardPose((0.18, -0.17, 0.11), 0.0, (0.3, 0.3), np.pi / 2, ((0, 0, 1, 1),)))
    'board 30 x 30 cm at x 0.18, z 0.11 m, tilted 90 deg (a table), 1 keep-out (grey)'
    """
    w, h = board.size_m
    tilt = float(np.degrees(board.tilt_rad))
    what = "vertical" if tilt == 0 else f"tilted {tilt:g} deg" + (
        " (a table)" if abs(tilt - 90.0) < 1e-9 else " back")
    n = len(board.keep_out_m)
    keep = f", {n} keep-out{'s' if n > 1 else ''} (grey)" if n else ""
    x, _, z = board.centre_m
    return f"board {100 * w:g} x {100 * h:g} cm at x {x:.2f}, z {z:.2f} m, {what}{keep}"


def save_scene(path: Path, rgb: NDArray[np.uint8],
               collisions: dict[str, Any] | None = None, board: BoardPose | None = None
               ) -> None:
    """The robot at its board after drawing (like the thesis's Figs. 4.23-4.25), with its
    collisions listed (`collision_lines`; red where a backend marked them) and its board
    (`board_line`); encoded in memory, so that any path works
    (`robotlib.common.output_files.write_image`)."""
    import cv2

    from robotlib.common.output_files import write_image

    img = np.ascontiguousarray(rgb[:, :, ::-1])
    lines = collision_lines(collisions)
    for i, line in enumerate(lines):
        colour = (30, 30, 200) if collisions and collisions["count"] else (40, 120, 40)
        cv2.putText(img, line, (8, 20 + 18 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.5, colour, 1,
                    cv2.LINE_AA)
    if board is not None:
        cv2.putText(img, board_line(board), (8, img.shape[0] - 12), cv2.FONT_HERSHEY_SIMPLEX,
                    0.5, (60, 60, 60), 1, cv2.LINE_AA)
    write_image(path, img, overwrite=True)


def plot_joints(path: Path, joint_names: tuple[str, ...], raw: NDArray[np.float64],
                smoothed: NDArray[np.float64], targets: NDArray[np.float64],
                target_frames: NDArray[np.int64], closed_form: NDArray[np.float64],
                measured: NDArray[np.float64], step_frames: NDArray[np.int64],
                title: str, fps: float) -> None:
    """Per joint: the inverse model's output, the closed form, the moving average, the
    targets, and the joints the robot reached (placed at the frame of the target it pursued)."""
    from matplotlib.figure import Figure

    frames = np.arange(len(raw))
    fig = Figure(figsize=(10, 2.3 * len(joint_names)))
    axes = fig.subplots(len(joint_names), 1, sharex=True)
    for j, ax in enumerate(axes):
        ax.plot(frames, np.degrees(closed_form[:, j]), color="0.6", lw=3, alpha=0.6,
                label="closed form (limit)")
        ax.plot(frames, np.degrees(raw[:, j]), ".", color="C0", ms=3, label="inverse model")
        ax.plot(frames, np.degrees(smoothed[:, j]), "-", color="C1", lw=1.2,
                label="moving average (5)")
        ax.plot(target_frames, np.degrees(targets[:, j]), "o", color="C2", ms=4, mfc="none",
                label="targets")
        ax.plot(step_frames, np.degrees(measured[:, j]), "-", color="C3", lw=1,
                label="robot, measured")
        ax.set_ylabel(f"{joint_names[j]} (deg)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), fontsize=8, ncol=5,
                   frameon=False)
    axes[-1].set_xlabel(f"demonstration frame ({fps:g} fps); the robot's joints are shown at "
                        "the frame of the target it was reaching")
    fig.suptitle(title, y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.985))
    fig.savefig(path, dpi=100)


def plot_camera_view(path: Path, view: RenderedView, robot: str) -> str:
    """One camera image beside its segmentation labels; returns a one-line summary."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4.2))
    axes = fig.subplots(1, 2)
    h, w = view.rgb.shape[:2]
    axes[0].imshow(view.rgb)
    axes[0].set_title(f"{robot} top camera, {w}x{h}")
    labels = np.zeros((h, w, 3))
    counts = []
    for i, m in enumerate(view.markers):
        colour = MARKER_RGB[m.colour]
        labels[view.marker_index == i] = colour
        counts.append(f"{m.role} ({m.colour}) {int((view.marker_index == i).sum())} px")
    axes[1].imshow(labels)
    axes[1].set_title("segmentation labels: " + ", ".join(c.split(" (")[0] for c in counts))
    for ax in axes:
        ax.set_xlabel("u (px)")
        ax.set_ylabel("v (px)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100, format="png")
    return "; ".join(counts)

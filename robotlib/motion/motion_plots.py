"""Plots of an arm motion: the arm seen from behind (the robot's view), from above, and the
stick-figure angles (r1, q1, r2, q2; DESIGN.md §4) over time."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from robotlib.motion.records import ArmMotion


def plot_arm_motion(
    motion: ArmMotion,
    path: str | Path,
    upper_arm_m: float = 0.30,
    forearm_m: float = 0.27,
    n_poses: int = 6,
) -> Path:
    """Write a PNG of ``motion`` (puppet segment lengths in metres) and return its path."""
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    elbow, wrist = motion.joint_points(upper_arm_m, forearm_m)
    fig = Figure(figsize=(15, 4.8))
    axes = fig.subplots(1, 3, gridspec_kw={"width_ratios": [1, 1, 1.5]})
    poses = np.linspace(0, motion.n_frames - 1, min(n_poses, motion.n_frames)).astype(int)
    colours = colormaps["viridis"](np.linspace(0, 1, len(poses)))
    views = [
        (axes[0], 1, 2, "from behind (robot's view)", "right  (-y body)  [m]", "up  (z)  [m]"),
        (axes[1], 1, 0, "from above", "right  (-y body)  [m]", "forward  (x)  [m]"),
    ]
    for ax, a, b, title, xlabel, ylabel in views:
        sign_a = -1.0 if a == 1 else 1.0
        ax.plot(sign_a * wrist[:, a], wrist[:, b], color="tab:orange", lw=1.5, label="wrist path")
        ax.plot(sign_a * elbow[:, a], elbow[:, b], color="tab:red", lw=1, ls="--", label="elbow")
        for k, c in zip(poses, colours, strict=True):
            xs = sign_a * np.array([0.0, elbow[k, a], wrist[k, a]])
            ys = np.array([0.0, elbow[k, b], wrist[k, b]])
            ax.plot(xs, ys, "-o", color=c, ms=3, lw=1, alpha=0.8)
        ax.plot([0], [0], "s", color="tab:green", ms=8, label="right shoulder")
        ax.set_title(title)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    stick = np.degrees(motion.stick())
    stick[:, [0, 2]] = np.unwrap(stick[:, [0, 2]], period=360.0, axis=0)  # r wraps at +-180
    names = ["r1 (upper, unwrapped)", "q1 (upper)", "r2 (lower, unwrapped)", "q2 (lower)"]
    for col, name in enumerate(names):
        axes[2].plot(motion.times_s, stick[:, col], label=name, ls="-" if col % 2 == 0 else "--")
    axes[2].set_xlabel("time [s]")
    axes[2].set_ylabel("angle [deg]")
    axes[2].set_title(f"stick figure at {motion.fps:g} fps ({motion.n_frames} frames)")
    axes[2].legend(fontsize=8, ncol=2)
    axes[2].grid(alpha=0.3)
    label = motion.source if len(motion.source) < 110 else motion.source[:107] + "..."
    fig.suptitle(label, fontsize=9)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    return out

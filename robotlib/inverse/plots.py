"""Plots of the inverse models: learning curves (thesis Figs. 4.19–4.21) and the post-processing
steps (Fig. 4.22), written to PNG.

The figures are built on `matplotlib.figure.Figure` directly (no pyplot global state, no
backend selection at import).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from robotlib.inverse.nets import InverseModels

_TITLES = {"shoulder": "net 1: shoulder pitch + roll (Fig. 4.19)",
           "elbow_yaw": "net 2: elbow yaw (Fig. 4.20)",
           "elbow_roll": "net 3: elbow roll (Fig. 4.21)"}


def plot_learning_curves(models: InverseModels, path: str | os.PathLike[str]) -> Path:
    """Training and validation RMS error per LM iteration, one panel per net, to PNG."""
    curves = models.learning_curves
    fig = Figure(figsize=(13, 4.2), layout="constrained")
    axes = fig.subplots(1, len(curves))
    for ax, (name, (train, val, best)) in zip(np.atleast_1d(axes), curves.items(), strict=True):
        it = np.arange(len(train))
        ax.semilogy(it, train, label="training", color="tab:blue")
        if len(val):
            ax.semilogy(np.arange(len(val)), val, label="validation", color="tab:orange")
        ax.axvline(best, color="grey", linestyle="--", linewidth=1,
                   label=f"kept: iteration {best}")
        net = models.nets_[name]
        ax.set_title(f"{_TITLES.get(name, name)}\n{net.n_in_}-{int(net.n_hidden)}-{net.n_out_} "
                     f"tanh, val {val[best]:.3f}° at the kept iteration", fontsize=10)
        ax.set_xlabel("Levenberg–Marquardt iteration")
        ax.set_ylabel("RMS error (degrees)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=9)
    fig.suptitle(f"Inverse-model learning curves, {models.metadata()['robot']} "
                 f"{models.arm} arm (seed {models.seed})")
    out = Path(path)
    fig.savefig(out, dpi=110)
    return out


def plot_postprocess(raw: ArrayLike, smoothed: ArrayLike, targets: ArrayLike,
                     target_frames: ArrayLike, path: str | os.PathLike[str],
                     joint_names: Sequence[str] = ("RShoulderPitch", "RShoulderRoll",
                                                   "RElbowYaw", "RElbowRoll"),
                     fps: float | None = None, title: str = "Post-processing of the joints"
                     ) -> Path:
    """The three post-processing steps per joint (raw net output, moving average, targets),
    one panel per joint, to PNG. Joints are in radians and plotted in degrees; the x axis is the
    frame index, or seconds with ``fps``."""
    raw_a, sm_a, tg_a = (np.asarray(a, dtype=float) for a in (raw, smoothed, targets))
    idx = np.asarray(target_frames, dtype=int)
    n = len(raw_a)
    scale = 1.0 / fps if fps else 1.0
    t = np.arange(n) * scale
    fig = Figure(figsize=(11, 7), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    for k, ax in enumerate(axes[: raw_a.shape[1]]):
        ax.plot(t, np.degrees(raw_a[:, k]), color="0.6", linewidth=1, marker=".",
                markersize=3, label="(a) network output")
        ax.plot(t, np.degrees(sm_a[:, k]), color="tab:blue", linewidth=1.8,
                label="(b) moving average")
        ax.plot(idx * scale, np.degrees(tg_a[:, k]), "o", color="tab:red", markersize=5,
                label=f"(c) {len(idx)} targets")
        ax.set_title(joint_names[k] if k < len(joint_names) else f"joint {k}")
        ax.set_ylabel("angle (degrees)")
        ax.ticklabel_format(axis="y", useOffset=False)
        lo, hi = ax.get_ylim()
        if hi - lo < 2.0:  # a joint that barely moves: show it flat, not as noise
            mid = (hi + lo) / 2
            ax.set_ylim(mid - 1.0, mid + 1.0)
        ax.grid(True, alpha=0.3)
    for ax in axes[2:]:
        ax.set_xlabel("time (s)" if fps else "frame")
    axes[0].legend(fontsize=9)
    fig.suptitle(title)
    out = Path(path)
    fig.savefig(out, dpi=110)
    return out

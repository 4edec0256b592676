"""Plots of the inverse models: learning curves (thesis Figs. 4.19–4.21) and the post-processing
steps (Fig. 4.22), written to PNG.

The figures are built on `matplotlib.figure.Figure` directly (no pyplot global state, no
backend selection at import).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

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

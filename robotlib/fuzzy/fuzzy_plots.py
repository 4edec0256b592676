"""Figures of the fuzzy imitation: Fig. 4.11 (actor's and imitator's joints over time) and the
15 networks' learning curves, written straight to PNG files. Figures are `matplotlib.figure.Figure`
objects, not pyplot: no global backend or figure state is touched.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from robotlib.fuzzy.experiment import FuzzyResult
from robotlib.fuzzy.membership import SET_NAMES


def _pair_title(result: FuzzyResult) -> str:
    sc = result.scene
    extra = ""
    if sc.free_rad:
        extra = f" ({', '.join(sc.free_rad)} free: one-to-one mapping broken)"
    elif sc.fixed_rad.get("LElbowYaw") == 0.0:
        extra = " (LElbowYaw fixed at 0)"
    return f"{sc.actor} -> {sc.imitator}{extra}"


def plot_tracking(result: FuzzyResult, path: str | Path) -> None:
    """One panel per imitator joint: the actor's joint mapped onto the imitator's range (blue),
    the imitator's measured joint (red) and its commanded target (grey), in degrees."""
    sc = result.scene
    t = np.arange(len(result.measured_q_rad)) * result.dt_s
    n = len(sc.labels)
    fig = Figure(figsize=(10, 2.6 * n + 0.8))
    axes = fig.subplots(n, 1, sharex=True)
    rms = result.metrics["rms_fraction"]
    for k, ax in enumerate(np.atleast_1d(axes)):
        lo, hi = np.degrees(sc.imitator_limits_rad[k])
        ax.axhspan(lo, hi, color="0.95", zorder=0)
        ax.plot(t, np.degrees(result.target_q_rad[:, k]), color="0.6", lw=0.8,
                label="imitator's target (defuzzified)")
        ax.plot(t, np.degrees(result.expected_q_rad[:, k]), color="tab:blue", lw=1.8,
                label="actor, mapped onto the imitator's range")
        ax.plot(t, np.degrees(result.measured_q_rad[:, k]), color="tab:red", lw=1.2,
                label="imitator (measured)")
        rev = " (reversed)" if sc.reversed_[k] else ""
        ax.set_title(f"{sc.labels[k]} = {sc.imitator_joints[k]}  <-  actor {sc.actor_joints[k]}"
                     f"{rev}:  RMS error {rms[sc.labels[k]]:.3f} of the range", fontsize=10)
        ax.set_ylabel(f"{sc.labels[k]} (deg)")
        ax.set_ylim(lo - 0.08 * (hi - lo), hi + 0.08 * (hi - lo))
        ax.grid(alpha=0.3)
        if k == 0:
            ax.legend(loc="upper right", fontsize=8, ncol=3, framealpha=0.9)
    np.atleast_1d(axes)[-1].set_xlabel("time (s)")
    fig.suptitle(f"Fuzzy imitation on a fresh test motion: {_pair_title(result)}", fontsize=12)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def plot_learning_curves(result: FuzzyResult, path: str | Path) -> None:
    """A grid of the 15 networks (rows: joints, columns: fuzzy sets): training and validation
    mean squared membership error against L-BFGS iterations, log scale."""
    c = result.curves
    sc = result.scene
    n_joints, n_sets, _ = c.train_mse.shape
    fig = Figure(figsize=(3.0 * n_sets, 2.4 * n_joints + 1.0))
    axes = fig.subplots(n_joints, n_sets, sharex=True, sharey=True, squeeze=False)
    for j in range(n_joints):
        for s in range(n_sets):
            ax = axes[j, s]
            ax.semilogy(c.iterations, c.train_mse[j, s], color="tab:blue", label="training")
            ax.semilogy(c.iterations, c.validation_mse[j, s], color="tab:orange",
                        label="validation")
            ax.set_title(f"{sc.actor_joints[j]}: {SET_NAMES[s]}", fontsize=9)
            ax.grid(alpha=0.3, which="both")
            if s == 0:
                ax.set_ylabel("membership MSE")
            if j == n_joints - 1:
                ax.set_xlabel("L-BFGS iterations")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"Learning curves of the {n_joints * n_sets} membership networks "
                 f"(actor's fuzzy sets): {_pair_title(result)}", fontsize=12)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


__all__ = ["plot_learning_curves", "plot_tracking"]

"""Plots of vision's studies: the GRNN's sigma curve, the colour table's resolution study and
stick-figure direction errors. matplotlib's object API (`matplotlib.figure.Figure`): no pyplot,
no global backend switch.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from vision.grnn import SigmaCurve
from vision.studies import ResolutionPoint


def plot_sigma_curve(curve: SigmaCurve, path: str | Path, title: str = "") -> None:
    """Save a PNG of held-out balanced accuracy against sigma."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 3.2), dpi=120)
    ax = fig.subplots()
    ax.semilogx(curve.sigmas, curve.balanced_accuracy, "o-")
    ax.set_xticks(curve.sigmas, [f"{x:g}" for x in curve.sigmas])
    ax.minorticks_off()
    best = curve.best_sigma
    ax.axvline(best, color="grey", ls="--", lw=1)
    ax.annotate(f"chosen σ = {best:g}", (best, min(curve.balanced_accuracy)),
                xytext=(5, 5), textcoords="offset points", fontsize=8)
    ax.set_xlabel("σ (YUV code values)")
    ax.set_ylabel("held-out balanced accuracy")
    ax.set_title(title or f"GRNN σ on {curve.n_heldout} held-out pixels", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)


def plot_resolution_study(rows: Sequence[ResolutionPoint], path: str | Path,
                          title: str = "") -> None:
    """Save a PNG of held-out accuracy (and agreement with the exact GRNN) against table size."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 3.2), dpi=120)
    ax = fig.subplots()
    size_kib = [r.size_bytes / 1024 for r in rows]
    floor = 1e-5  # a perfect score is drawn at this floor of the log axis
    err = [max(1 - r.balanced_accuracy, floor) for r in rows]
    dis = [max(1 - r.agreement_with_exact, floor) for r in rows]
    ax.loglog(size_kib, err, "o-", label="error vs labels (1 - balanced accuracy)")
    ax.loglog(size_kib, dis, "s--", label="disagreement with the exact GRNN")
    for r, s, e in zip(rows, size_kib, err, strict=True):
        ax.annotate(f"{1 << r.bits}³", (s, e), xytext=(0, 6), textcoords="offset points",
                    ha="center", fontsize=8)
    ax.set_xlabel("table size (KiB)")
    ax.set_ylabel("fraction of held-out pixels")
    ax.set_title(title or "colour table: error against size", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path)


def plot_direction_errors(errors_deg: dict[str, NDArray[np.float64]], path: str,
                          title: str = "") -> None:
    """Save a PNG of per-frame direction errors (T, 2) in degrees, one line per method/segment."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 4.2), dpi=120)
    axes = fig.subplots(2, 1, sharex=True)
    for name, err in errors_deg.items():
        err = np.asarray(err, dtype=float)
        for k, ax in enumerate(axes):
            ax.plot(err[:, k], label=f"{name} (mean {np.nanmean(err[:, k]):.2f}°)")
    for ax, seg in zip(axes, ("upper arm", "lower arm"), strict=True):
        ax.set_ylabel(f"{seg} error (°)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best", framealpha=0.9)
    axes[1].set_xlabel("frame")
    axes[0].set_title(title or "stick-figure direction error against the true pose", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)

"""Training the default colour table from labelled rendered frames of the default scene.

The GRNN (vision.colour_table) learns from labelled pixels. Random pixels alone teach it little
about the hardest ones: with 4:2:2 chroma subsampling a background pixel beside a marker shares
its U and V with a marker pixel, so its colour is half marker, half background. Those pixels
are labelled "none" (the segmentation says so) and are rare, so they are sampled on purpose:
every class gets ``cap_per_class`` random pixels, and "none" gets as many again from the ring
``HARD_RING_PX`` pixels wide around the markers.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import cv2
import numpy as np

from robotlib.common.errors import BadInput
from robotlib.training.labelled_frames import LabelledFrame, labelled_frames
from vision import table_file
from vision.colour_table import DEFAULT_CLASSES, ColourTable
from vision.grnn import bake_lut, sigma_curve
from vision.studies import resolution_study
from vision.study_plots import plot_resolution_study, plot_sigma_curve

HARD_RING_PX = 2
CAP_PER_CLASS = 4000
TABLE_BITS = 6
HELDOUT_FRACTION = 0.25


def gather_with_hard_negatives(frames: list[LabelledFrame], n_classes: int, cap: int,
                               rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Labelled YUV pixels: ``cap`` random per class plus ``cap`` "none" pixels near markers."""
    xs, ys, hard = [], [], []
    for f in frames:
        yuv = f.frame.to_yuv444().reshape(-1, 3)
        mask = f.mask.reshape(-1)
        markers = np.isin(f.mask, [c for c in range(1, n_classes)]).astype(np.uint8)
        ring = cv2.dilate(markers, np.ones((2 * HARD_RING_PX + 1,) * 2, np.uint8)) > 0
        hard.append(ring.reshape(-1) & (mask == 0))
        xs.append(yuv)
        ys.append(mask)
    x, y, h = np.concatenate(xs), np.concatenate(ys), np.concatenate(hard)
    keep = []
    for c in range(n_classes):
        idx = np.flatnonzero(y == c)
        if idx.size > cap:
            idx = rng.choice(idx, size=cap, replace=False)
        keep.append(idx)
    idx = np.flatnonzero(h)
    if idx.size > cap:
        idx = rng.choice(idx, size=cap, replace=False)
    keep.append(idx)
    sel = np.unique(np.concatenate(keep))
    return x[sel], y[sel]


def marker_precision_recall(class_names: tuple[str, ...], predictions: list[np.ndarray],
                            labels: list[np.ndarray]) -> dict:
    """Per-pixel precision and recall of each marker colour: class images against labels."""
    out = {}
    for colour in ("green", "red", "yellow"):
        c = class_names.index(colour)
        tp = fp = fn = 0
        for p, lab in zip(predictions, labels, strict=True):
            tp += int(((p == c) & (lab == c)).sum())
            fp += int(((p == c) & (lab != c)).sum())
            fn += int(((p != c) & (lab == c)).sum())
        out[colour] = {"precision": tp / max(tp + fp, 1), "recall": tp / max(tp + fn, 1)}
    return out


def precision_recall(table: ColourTable, frames: list[LabelledFrame]) -> dict:
    """Per-pixel precision and recall of each marker colour against the frames' labels."""
    return marker_precision_recall(table.class_names, [table.classify(f.frame) for f in frames],
                                   [f.mask for f in frames])


#: The plots written to a --report folder.
REPORT_FILES = ("sigma_curve.png", "resolution.png")


def train_default_colour_table(out: Path, n_frames: int = 60, seed: int = 0,
                               report: Path | None = None, quiet: bool = False) -> ColourTable:
    """Render labelled frames from ``seed``, train, check on held-out frames, save to ``out``."""
    from tqdm import tqdm

    if n_frames < 4:
        raise BadInput(f"--frames must be at least 4, got {n_frames}")
    names = tuple(c.name for c in DEFAULT_CLASSES)
    t0 = time.perf_counter()
    frames = list(tqdm(labelled_frames(n_frames, seed, names), total=n_frames,
                       desc="rendering labelled frames", file=sys.stderr, disable=quiet or None,
                       leave=False))
    rng = np.random.default_rng(seed)
    x, y = gather_with_hard_negatives(frames, len(names), CAP_PER_CLASS, rng)
    perm = rng.permutation(len(y))
    n_held = int(round(len(y) * HELDOUT_FRACTION))
    ho, tr = perm[:n_held], perm[n_held:]
    curve = sigma_curve(x[tr], y[tr], x[ho], y[ho], len(names))
    sigma = curve.best_sigma
    lut = bake_lut(x, y, len(names), TABLE_BITS, sigma)
    table = ColourTable(lut, TABLE_BITS, DEFAULT_CLASSES, sigma, sigma_curve=curve, provenance={
        "source": "rendered frames of the default scene (robotlib.training.labelled_frames)",
        "n_frames": n_frames, "seed": seed, "cap_per_class": CAP_PER_CLASS,
        "hard_negative_ring_px": HARD_RING_PX, "pixels_per_class":
            np.bincount(y, minlength=len(names)).tolist(),
        "train_seconds": round(time.perf_counter() - t0, 2)})
    heldout_frames = list(labelled_frames(max(4, n_frames // 3), seed + 1000, names))
    scores = precision_recall(table, heldout_frames)
    table = ColourTable(table.lut, table.bits, table.classes, table.sigma, table.min_kernel_mass,
                        curve, {**table.provenance, "heldout_frames_seed": seed + 1000,
                                "heldout_precision_recall": scores})
    out.parent.mkdir(parents=True, exist_ok=True)
    table_file.save(table, out)
    if report is not None:  # checked by the command before training (its --force)
        from robotlib.common.output_files import staged_outputs

        with staged_outputs(report, REPORT_FILES, force=True, what="--report") as staging:
            plot_sigma_curve(curve, staging.path / "sigma_curve.png",
                             "colour table: sigma on held-out pixels")
            rows = resolution_study([f.frame for f in frames], [f.mask for f in frames],
                                    [f.frame for f in heldout_frames],
                                    [f.mask for f in heldout_frames], sigma, seed=seed)
            plot_resolution_study(rows, staging.path / "resolution.png",
                                  "colour table: held-out accuracy against table size")
    if not quiet:
        print(f"wrote {out}: sigma {sigma:g}, {table.size_bytes} bytes; held-out frames: "
              + ", ".join(f"{c} precision {s['precision']:.4f} recall {s['recall']:.4f}"
                          for c, s in scores.items()))
    return table

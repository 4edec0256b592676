"""Training a colour table: labelled pixels from (frame, mask) pairs, sigma chosen on a
held-out split, the GRNN baked into the table (thesis §4.3, DESIGN.md §6; `vision.grnn`).
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from vision.colour_table import DEFAULT_CLASSES, ColourClass, ColourTable, check_classes
from vision.frame import YUV422Frame
from vision.grnn import DEFAULT_SIGMAS, bake_lut, heldout_split, sigma_curve


def gather_pixels(
    pairs: Iterable[tuple[YUV422Frame, NDArray[np.uint8]]],
    n_classes: int,
    cap_per_class: int,
    rng: np.random.Generator,
) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """Labelled YUV pixels from (frame, mask) pairs, at most ``cap_per_class`` per class.

    Returns ``(yuv (N, 3) uint8, labels (N,) uint8)``. When a class has more pixels than the cap,
    a uniform random subset (drawn with ``rng``) is kept. A mask value >= ``n_classes`` is an
    error, not a silent "none".
    """
    if cap_per_class < 1:
        raise BadInput(f"cap_per_class must be >= 1, got {cap_per_class}")
    xs: list[NDArray[np.uint8]] = []
    ys: list[NDArray[np.uint8]] = []
    for k, (frame, mask) in enumerate(pairs):
        if not isinstance(frame, YUV422Frame):
            raise BadInput(f"training pair {k}: expected a YUV422Frame, got {type(frame).__name__}")
        mask = np.asarray(mask)
        if mask.dtype != np.uint8 or mask.shape != frame.shape:
            raise BadInput(
                f"training pair {k}: mask must be uint8 of shape {frame.shape}, "
                f"got {mask.dtype} {mask.shape}"
            )
        if mask.max(initial=0) >= n_classes:
            raise BadInput(f"training pair {k}: mask holds class {mask.max()} but there are only "
                           f"{n_classes} classes")
        xs.append(frame.to_yuv444().reshape(-1, 3))
        ys.append(mask.reshape(-1))
    if not xs:
        raise BadInput("no training frames were given")
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    keep: list[NDArray[np.intp]] = []
    for c in range(n_classes):
        idx = np.flatnonzero(y == c)
        if idx.size > cap_per_class:
            idx = rng.choice(idx, size=cap_per_class, replace=False)
        keep.append(idx)
    sel = np.sort(np.concatenate(keep))
    return x[sel], y[sel]


def train_colour_table(
    frames: Sequence[YUV422Frame],
    masks: Sequence[NDArray[np.uint8]],
    classes: Sequence[ColourClass] = DEFAULT_CLASSES,
    seed: int | np.random.Generator = 0,
    bits: int = 6,
    sigmas: Sequence[float] = DEFAULT_SIGMAS,
    cap_per_class: int = 2000,
    heldout_fraction: float = 0.25,
    min_kernel_mass: float = 1e-3,
    provenance: dict | None = None,
) -> ColourTable:
    """Gather labelled pixels, choose sigma on a held-out split, bake the table.

    ``masks[k]`` holds the class index of every pixel of ``frames[k]``. The final table is
    trained on all gathered pixels (train + held-out) with the chosen sigma.
    """
    classes = check_classes(classes)
    if len(frames) != len(masks):
        raise BadInput(f"got {len(frames)} frames but {len(masks)} masks")
    rng = np.random.default_rng(seed)
    x, y = gather_pixels(zip(frames, masks, strict=True), len(classes), cap_per_class, rng)
    tr, ho = heldout_split(len(y), heldout_fraction, rng)
    curve = sigma_curve(x[tr], y[tr], x[ho], y[ho], len(classes), sigmas, min_kernel_mass)
    sigma = curve.best_sigma
    t0 = time.perf_counter()
    lut = bake_lut(x, y, len(classes), bits, sigma, min_kernel_mass)
    prov = {
        "n_frames": len(frames),
        "frame_sizes": sorted({f"{f.width_px}x{f.height_px}" for f in frames}),
        "pixels_per_class": np.bincount(y, minlength=len(classes)).tolist(),
        "cap_per_class": cap_per_class,
        "seed": seed if isinstance(seed, int) else "generator",
        "bake_seconds": round(time.perf_counter() - t0, 3),
    }
    prov.update(provenance or {})
    return ColourTable(lut, bits, classes, sigma, min_kernel_mass, curve, prov)

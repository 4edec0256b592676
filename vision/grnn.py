"""The Generalized Regression Neural Network that colour tables are made from.

Reference: D. F. Specht, "A general regression neural network", IEEE Trans. Neural Networks
2(6), 1991. With one-hot class targets the GRNN output is the Gaussian-kernel (Parzen) estimate
of the class probabilities (`class_mass`); a pixel takes the most probable class, or "none"
where the kernel mass is below ``min_kernel_mass`` (`decide`; thesis §4.3). sigma is chosen on
held-out pixels by balanced accuracy (`sigma_curve`); the GRNN is then evaluated once at the bin
centres of a quantised YUV cube (`bake_lut`), exactly (the kernel is separable), which is the
colour table's lookup table (`vision.colour_table`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput

KERNEL_FLOOR = 1e-30  # kernel values below this count as 0 (see _kernel)
_KERNEL_ARG_MAX = 70.0  # exp(-70) = 4e-31 < KERNEL_FLOOR
DEFAULT_SIGMAS: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0)


@dataclass(frozen=True, eq=False)
class Prototypes:
    """Unique training colours and how many pixels of each class sit on each: the GRNN's layer."""

    yuv: NDArray[np.float64]  # (N, 3)
    counts: NDArray[np.float64]  # (N, C)


def prototypes(x: NDArray[np.uint8], y: NDArray[np.uint8], n_classes: int) -> Prototypes:
    key = (x[:, 0].astype(np.int64) << 16) | (x[:, 1].astype(np.int64) << 8) | x[:, 2]
    uniq, inv = np.unique(key, return_inverse=True)
    counts = np.zeros((uniq.size, n_classes))
    np.add.at(counts, (inv, y.astype(np.intp)), 1.0)
    yuv = np.stack([(uniq >> 16) & 255, (uniq >> 8) & 255, uniq & 255], axis=1).astype(float)
    return Prototypes(yuv, counts)


def class_mass(protos: Prototypes, x: NDArray[np.float64], sigma: float) -> NDArray[np.float64]:
    """Kernel mass per class at points x (M, 3) -> (M, C). Exact (no truncation), chunked.

    With one-hot class targets y, the GRNN's class probabilities are the masses over their sum::

        p_c(x) = sum_i y_ic exp(-|x - x_i|^2 / (2 sigma^2)) / sum_i exp(-|x - x_i|^2 / (2 sigma^2)),

    and a pixel takes the class of the highest probability (thesis §4.3). Where the total kernel
    mass (the denominator, in units of training pixels at distance 0) is below ``min_kernel_mass``
    the pixel is far from every training colour and is classified "none" rather than guessed.
    """
    out = np.empty((x.shape[0], protos.counts.shape[1]))
    inv2s2 = 1.0 / (2.0 * sigma * sigma)
    p = protos.yuv
    p2 = (p * p).sum(axis=1)
    for a in range(0, x.shape[0], 256):
        xa = x[a : a + 256]
        arg = xa @ (-2.0 * inv2s2 * p.T)
        arg += (xa * xa).sum(axis=1)[:, None] * inv2s2
        arg += p2[None, :] * inv2s2
        out[a : a + 256] = _kernel(arg) @ protos.counts
    return out


def _kernel(half_d2_over_s2: NDArray[np.float64]) -> NDArray[np.float64]:
    """exp(-x), with values below KERNEL_FLOOR set to 0.

    The floor avoids denormal arithmetic (which slows matrix products 30-fold) and cannot change
    a decision: a pixel whose mass is made of such terms is far below ``min_kernel_mass``.
    """
    g = np.minimum(half_d2_over_s2, _KERNEL_ARG_MAX)  # exp of very negative numbers is slow
    np.negative(g, out=g)
    np.exp(g, out=g)
    g[g < KERNEL_FLOOR] = 0.0
    return g


def decide(mass: NDArray[np.float64], min_kernel_mass: float) -> NDArray[np.uint8]:
    cls = np.argmax(mass, axis=-1).astype(np.uint8)
    cls[mass.sum(axis=-1) < min_kernel_mass] = 0
    return cls


def balanced_accuracy(pred: NDArray, truth: NDArray, n_classes: int) -> float:
    recalls = [np.mean(pred[truth == c] == c) for c in range(n_classes) if np.any(truth == c)]
    return float(np.mean(recalls))


def grid_class_mass(
    protos: Prototypes, bits: int, sigma: float
) -> NDArray[np.float64]:
    """The GRNN's class mass at every bin centre of a 2**bits cube -> (n, n, n, C), exact.

    The Gaussian kernel factorises over Y, U, V, so for each Y level and class the (U, V) slice
    is one matrix product ``(gY[a] * gU * w_c) @ gV.T`` (several Y levels per product).
    """
    n = 1 << bits
    step = 1 << (8 - bits)
    centres = np.arange(n) * step + (step - 1) / 2.0
    inv2s2 = 1.0 / (2.0 * sigma * sigma)
    g = [_kernel(((centres[:, None] - protos.yuv[None, :, k]) ** 2) * inv2s2) for k in range(3)]
    n_classes = protos.counts.shape[1]
    mass = np.zeros((n, n, n, n_classes))
    for c in range(n_classes):
        rows = np.flatnonzero(protos.counts[:, c] > 0)
        if rows.size == 0:
            continue
        gy, gu, gv = (gk[:, rows] for gk in g)
        gu = gu * protos.counts[rows, c]
        block = max(1, 4_000_000 // (n * rows.size))  # Y levels per matrix product (memory)
        for a in range(0, n, block):
            lhs = (gy[a : a + block, None, :] * gu[None, :, :]).reshape(-1, rows.size)
            mass[a : a + block, :, :, c] = (lhs @ gv.T).reshape(-1, n, n)
    return mass


@dataclass(frozen=True)
class SigmaCurve:
    """Held-out balanced accuracy (mean per-class recall) of the exact GRNN for each sigma."""

    sigmas: tuple[float, ...]
    balanced_accuracy: tuple[float, ...]
    n_train: int
    n_heldout: int

    @property
    def best_sigma(self) -> float:
        # ties go to the larger sigma: smoother, generalises better to unseen lighting
        best = max(self.balanced_accuracy)
        return max(s for s, a in zip(self.sigmas, self.balanced_accuracy, strict=True)
                   if a >= best - 1e-12)


def sigma_curve(
    x_train: NDArray[np.uint8],
    y_train: NDArray[np.uint8],
    x_heldout: NDArray[np.uint8],
    y_heldout: NDArray[np.uint8],
    n_classes: int,
    sigmas: Sequence[float] = DEFAULT_SIGMAS,
    min_kernel_mass: float = 1e-3,
) -> SigmaCurve:
    """Balanced accuracy of the exact GRNN on held-out pixels, for each candidate sigma."""
    if len(sigmas) == 0 or any(not np.isfinite(s) or s <= 0 for s in sigmas):
        raise BadInput(f"sigmas must be positive numbers, got {list(sigmas)}")
    protos = prototypes(x_train, y_train, n_classes)
    xh = x_heldout.astype(float)
    acc = []
    for s in sigmas:
        pred = decide(class_mass(protos, xh, float(s)), min_kernel_mass)
        acc.append(balanced_accuracy(pred, y_heldout, n_classes))
    return SigmaCurve(tuple(float(s) for s in sigmas), tuple(acc), len(y_train), len(y_heldout))


def heldout_split(n: int, heldout_fraction: float, rng: np.random.Generator
                  ) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """A random (train, held-out) split of n items with the given held-out fraction."""
    if not 0.0 < heldout_fraction < 1.0:
        raise BadInput(f"heldout_fraction must be in (0, 1), got {heldout_fraction}")
    perm = rng.permutation(n)
    n_held = max(1, int(round(n * heldout_fraction)))
    return perm[n_held:], perm[:n_held]



def bake_lut(
    x: NDArray[np.uint8],
    y: NDArray[np.uint8],
    n_classes: int,
    bits: int,
    sigma: float,
    min_kernel_mass: float = 1e-3,
) -> NDArray[np.uint8]:
    """Evaluate the GRNN of labelled pixels (x, y) at every cell centre -> flat uint8 table."""
    if not isinstance(bits, int) or not 1 <= bits <= 8:
        raise BadInput(f"bits per channel must be an int in 1..8, got {bits!r}")
    if len(y) == 0:
        raise BadInput("no labelled pixels to train on")
    mass = grid_class_mass(prototypes(x, y, n_classes), bits, sigma)
    return decide(mass, min_kernel_mass).reshape(-1)

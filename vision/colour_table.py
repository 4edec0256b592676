"""The colour table: a GRNN over labelled YUV pixels, baked into a quantised YUV lookup table.

Reference: D. F. Specht, "A general regression neural network", IEEE Trans. Neural Networks
2(6), 1991. With one-hot class targets the GRNN output is the Gaussian-kernel (Parzen) estimate
of the class probabilities,

    p_c(x) = sum_i y_ic exp(-|x - x_i|^2 / (2 sigma^2)) / sum_i exp(-|x - x_i|^2 / (2 sigma^2)),

and a pixel takes the class of the highest probability (thesis §4.3). Where the total kernel mass
(the denominator, in units of training pixels at distance 0) is below ``min_kernel_mass`` the
pixel is far from every training colour and is classified "none" rather than guessed.

sigma (in 8-bit YUV code values) is chosen on held-out pixels by balanced accuracy (the mean of
the per-class recalls). The GRNN is then evaluated ONCE at the bin centres of a quantised YUV
cube of ``2**bits`` levels per channel; at run time a pixel costs one lookup in that flat uint8
table, indexed ``(Y >> s) << 2b | (U >> s) << b | (V >> s)`` with ``s = 8 - b``. Because the
Gaussian kernel is separable, the cube is computed exactly as a sum of outer products (matrix
products), without truncating the kernel.

File format (version 1): a ``.npz`` holding ``lut`` (uint8, ``2**(3*bits)``) and ``meta`` (the
UTF-8 bytes of a JSON object: format, format_version, classes with display colours, bits, sigma,
min_kernel_mass, sigma_curve, provenance). It is read with ``allow_pickle=False``.
"""

from __future__ import annotations

import io
import json
import time
import zipfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from vision.errors import BadInput
from vision.frame import YUV422Frame

FORMAT = "colour-table"
FORMAT_VERSION = 1
KERNEL_FLOOR = 1e-30  # kernel values below this count as 0 (see _kernel)
_KERNEL_ARG_MAX = 70.0  # exp(-70) = 4e-31 < KERNEL_FLOOR


@dataclass(frozen=True)
class ColourClass:
    """A colour class: its name and the RGB colour used to display it."""

    name: str
    display_rgb: tuple[int, int, int]


#: The thesis's six colours plus "none" (class index 0), DESIGN.md §6.
DEFAULT_CLASSES: tuple[ColourClass, ...] = (
    ColourClass("none", (128, 128, 128)),
    ColourClass("green", (0, 200, 0)),
    ColourClass("red", (230, 0, 0)),
    ColourClass("yellow", (250, 220, 0)),
    ColourClass("blue", (0, 60, 255)),
    ColourClass("white", (255, 255, 255)),
    ColourClass("black", (0, 0, 0)),
)

DEFAULT_SIGMAS: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0)


def check_classes(classes: Sequence[ColourClass]) -> tuple[ColourClass, ...]:
    """Validate a class list: 2..255 unique names, class 0 is "none", RGB in 0..255."""
    classes = tuple(classes)
    if not 2 <= len(classes) <= 255:
        raise BadInput(f"a colour table needs 2..255 classes, got {len(classes)}")
    names = [c.name for c in classes]
    if names[0] != "none":
        raise BadInput(f'class 0 must be "none", got {names[0]!r}')
    if len(set(names)) != len(names):
        raise BadInput(f"colour class names must be unique, got {names}")
    for c in classes:
        if not isinstance(c.name, str) or not c.name:
            raise BadInput(f"a colour class needs a non-empty name, got {c.name!r}")
        rgb = tuple(c.display_rgb)
        if len(rgb) != 3 or not all(isinstance(x, int) and 0 <= x <= 255 for x in rgb):
            raise BadInput(f"class {c.name!r}: display_rgb must be 3 ints in 0..255, got {rgb}")
    return classes


# --- training data -------------------------------------------------------------------------------
def load_mask(path: str | Path) -> NDArray[np.uint8]:
    """A label mask PNG (one class index per pixel, 8-bit single channel) -> (H, W) uint8."""
    path = Path(path)
    if not path.is_file():
        raise BadInput(f"label mask not found: {path}")
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise BadInput(f"cannot read label mask {path}: not a readable image")
    if img.ndim != 2 or img.dtype != np.uint8:
        raise BadInput(f"label mask {path} must be 8-bit 1-channel, got {img.dtype} {img.shape}")
    return cast("NDArray[np.uint8]", img)  # the dtype was checked just above


def save_mask(path: str | Path, mask: NDArray[np.uint8]) -> None:
    """Write a (H, W) uint8 class-index mask as a PNG."""
    mask = np.asarray(mask)
    if mask.ndim != 2 or mask.dtype != np.uint8:
        raise BadInput(f"a label mask is (H, W) uint8, got {mask.dtype} {mask.shape}")
    if not cv2.imwrite(str(path), mask):
        raise BadInput(f"cannot write label mask {path}")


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


# --- the GRNN ------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class _Prototypes:
    """Unique training colours and how many pixels of each class sit on each: the GRNN's layer."""

    yuv: NDArray[np.float64]  # (N, 3)
    counts: NDArray[np.float64]  # (N, C)


def _prototypes(x: NDArray[np.uint8], y: NDArray[np.uint8], n_classes: int) -> _Prototypes:
    key = (x[:, 0].astype(np.int64) << 16) | (x[:, 1].astype(np.int64) << 8) | x[:, 2]
    uniq, inv = np.unique(key, return_inverse=True)
    counts = np.zeros((uniq.size, n_classes))
    np.add.at(counts, (inv, y.astype(np.intp)), 1.0)
    yuv = np.stack([(uniq >> 16) & 255, (uniq >> 8) & 255, uniq & 255], axis=1).astype(float)
    return _Prototypes(yuv, counts)


def _class_mass(protos: _Prototypes, x: NDArray[np.float64], sigma: float) -> NDArray[np.float64]:
    """Kernel mass per class at points x (M, 3) -> (M, C). Exact (no truncation), chunked."""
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


def _decide(mass: NDArray[np.float64], min_kernel_mass: float) -> NDArray[np.uint8]:
    cls = np.argmax(mass, axis=-1).astype(np.uint8)
    cls[mass.sum(axis=-1) < min_kernel_mass] = 0
    return cls


def _balanced_accuracy(pred: NDArray, truth: NDArray, n_classes: int) -> float:
    recalls = [np.mean(pred[truth == c] == c) for c in range(n_classes) if np.any(truth == c)]
    return float(np.mean(recalls))


def grid_class_mass(
    protos: _Prototypes, bits: int, sigma: float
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
    protos = _prototypes(x_train, y_train, n_classes)
    xh = x_heldout.astype(float)
    acc = []
    for s in sigmas:
        pred = _decide(_class_mass(protos, xh, float(s)), min_kernel_mass)
        acc.append(_balanced_accuracy(pred, y_heldout, n_classes))
    return SigmaCurve(tuple(float(s) for s in sigmas), tuple(acc), len(y_train), len(y_heldout))


def _split(n: int, heldout_fraction: float, rng: np.random.Generator) -> tuple[NDArray, NDArray]:
    if not 0.0 < heldout_fraction < 1.0:
        raise BadInput(f"heldout_fraction must be in (0, 1), got {heldout_fraction}")
    perm = rng.permutation(n)
    n_held = max(1, int(round(n * heldout_fraction)))
    return perm[n_held:], perm[:n_held]


# --- the table -----------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class ColourTable:
    """A quantised YUV -> class lookup table and its metadata.

    ``lut`` is flat uint8 of length ``2**(3*bits)``; use `classify` rather than indexing it.
    """

    lut: NDArray[np.uint8]
    bits: int
    classes: tuple[ColourClass, ...] = DEFAULT_CLASSES
    sigma: float = float("nan")
    min_kernel_mass: float = 1e-3
    sigma_curve: SigmaCurve | None = None
    provenance: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "classes", check_classes(self.classes))
        if not isinstance(self.bits, int) or not 1 <= self.bits <= 8:
            raise BadInput(f"bits per channel must be an int in 1..8, got {self.bits!r}")
        lut = np.asarray(self.lut)
        if lut.dtype != np.uint8 or lut.shape != (1 << (3 * self.bits),):
            raise BadInput(f"a {self.bits}-bit colour table has {1 << (3 * self.bits)} uint8 "
                           f"entries, got {lut.dtype} {lut.shape}")
        if lut.max(initial=0) >= len(self.classes):
            raise BadInput(f"colour table holds class {lut.max()} but names only "
                           f"{len(self.classes)} classes")
        object.__setattr__(self, "lut", np.ascontiguousarray(lut))

    # --- names -------------------------------------------------------------------------------
    @property
    def class_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.classes)

    def class_index(self, name: str) -> int:
        """Index of a class by name; an unknown name is a BadInput."""
        try:
            return self.class_names.index(name)
        except ValueError:
            raise BadInput(f"unknown colour class {name!r}; known: {', '.join(self.class_names)}"
                           ) from None

    @property
    def size_bytes(self) -> int:
        return int(self.lut.nbytes)

    # --- training ----------------------------------------------------------------------------
    @classmethod
    def train(
        cls,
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
        tr, ho = _split(len(y), heldout_fraction, rng)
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
        return cls(lut, bits, classes, sigma, min_kernel_mass, curve, prov)

    # --- run time ----------------------------------------------------------------------------
    def classify(self, frame: YUV422Frame) -> NDArray[np.uint8]:
        """YUV422 frame -> (H, W) uint8 class image: one table lookup per pixel."""
        if not isinstance(frame, YUV422Frame):
            raise BadInput(f"classify needs a YUV422Frame, got {type(frame).__name__}")
        h, w = frame.shape
        b = self.bits
        s = 8 - b
        m = np.uint32((1 << b) - 1)
        # little-endian word per pixel pair: Y0 | U << 8 | Y1 << 16 | V << 24
        word = frame.data.reshape(h, 2 * w).view("<u4")
        chroma = (((word >> np.uint32(8 + s)) & m) << np.uint32(b)) | (word >> np.uint32(24 + s))
        out = np.empty((h, w), dtype=np.uint8)
        y0 = ((word >> np.uint32(s)) & m) << np.uint32(2 * b)
        y1 = ((word >> np.uint32(16 + s)) & m) << np.uint32(2 * b)
        out[:, 0::2] = self.lut.take(y0 | chroma)
        out[:, 1::2] = self.lut.take(y1 | chroma)
        return out

    def classify_yuv(self, yuv: ArrayLike) -> NDArray[np.uint8]:
        """YUV values (..., 3) uint8 -> classes (...). For tests and tools, not the hot path."""
        a = np.asarray(yuv)
        if a.shape[-1:] != (3,) or a.dtype != np.uint8:
            raise BadInput(f"YUV values must be uint8 of shape (..., 3), got {a.dtype} {a.shape}")
        s = 8 - self.bits
        i = a.astype(np.intp) >> s
        return self.lut[(i[..., 0] << (2 * self.bits)) | (i[..., 1] << self.bits) | i[..., 2]]

    def colourise(self, classes: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """Class image (H, W) -> (H, W, 3) RGB of the classes' display colours."""
        palette = np.array([c.display_rgb for c in self.classes], dtype=np.uint8)
        return palette[np.asarray(classes)]

    # --- files -------------------------------------------------------------------------------
    def metadata(self) -> dict:
        curve = None
        if self.sigma_curve is not None:
            c = self.sigma_curve
            curve = {"sigmas": list(c.sigmas), "balanced_accuracy": list(c.balanced_accuracy),
                     "n_train": c.n_train, "n_heldout": c.n_heldout}
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "classes": [{"name": c.name, "display_rgb": list(c.display_rgb)} for c in self.classes],
            "bits": self.bits,
            "index": "(Y >> s) << 2b | (U >> s) << b | (V >> s), s = 8 - b, b = bits",
            "colour_space": "YUV BT.601 full range",
            "sigma": self.sigma,
            "min_kernel_mass": self.min_kernel_mass,
            "sigma_curve": curve,
            "provenance": self.provenance,
        }

    def save(self, path: str | Path) -> None:
        """Write the table as .npz (``lut`` + JSON ``meta``); loadable without pickle."""
        meta = np.frombuffer(json.dumps(self.metadata()).encode("utf-8"), dtype=np.uint8)
        with open(path, "wb") as fh:
            np.savez_compressed(fh, lut=self.lut, meta=meta)

    @classmethod
    def load(cls, path: str | Path) -> ColourTable:
        """Read a table written by `save`; any damaged or foreign file is a BadInput."""
        path = Path(path)
        if not path.is_file():
            raise BadInput(f"colour table not found: {path}")
        try:
            raw = path.read_bytes()
            with np.load(io.BytesIO(raw), allow_pickle=False) as z:
                if not {"lut", "meta"} <= set(z.files):
                    raise BadInput(f"{path} is not a colour table (arrays {sorted(z.files)})")
                lut = z["lut"]
                meta_bytes = z["meta"]
        except BadInput:
            raise
        except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as exc:
            raise BadInput(f"{path} is not a readable colour table (truncated or corrupt: {exc})"
                           ) from None
        try:
            meta = json.loads(meta_bytes.tobytes().decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise BadInput(f"{path}: colour table metadata is not valid JSON ({exc})") from None
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            raise BadInput(f"{path} is not a colour table file (format {meta.get('format')!r})"
                           if isinstance(meta, dict) else f"{path}: metadata is not an object")
        if meta.get("format_version") != FORMAT_VERSION:
            raise BadInput(f"{path}: colour table format version {meta.get('format_version')!r} "
                           f"is not supported (this code reads version {FORMAT_VERSION})")
        try:
            # the RGB length is checked by check_classes when the ColourTable is built below
            classes = tuple(
                ColourClass(str(c["name"]),
                            cast("tuple[int, int, int]", tuple(int(v) for v in c["display_rgb"])))
                for c in meta["classes"])
            curve_m = meta.get("sigma_curve")
            curve = None if curve_m is None else SigmaCurve(
                tuple(float(s) for s in curve_m["sigmas"]),
                tuple(float(a) for a in curve_m["balanced_accuracy"]),
                int(curve_m["n_train"]), int(curve_m["n_heldout"]))
            return cls(lut, int(meta["bits"]), classes, float(meta["sigma"]),
                       float(meta["min_kernel_mass"]), curve, dict(meta.get("provenance") or {}))
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, BadInput):
                raise BadInput(f"{path}: {exc}") from None
            raise BadInput(f"{path}: colour table metadata is incomplete ({exc!r})") from None


def load_cmvision_tm(path: str | Path, classes: Sequence[ColourClass]) -> ColourTable:
    """A CMVision/Tekkotsu threshold map (``.tm``) as a 6-bit `ColourTable`.

    Format (Tekkotsu ``project/ms/config/*.tm``): the ASCII header ``TMAP\nYUV'8\n<ny> <nu>
    <nv>\n``, then ``ny*nu*nv`` uint8 class indices indexed ``[Y][U][V]`` at those resolutions
    (powers of two up to 64, e.g. 16x64x64 for ``[Y>>4][U>>2][V>>2]``). Coarser axes are expanded
    by repetition, so the lookup is identical. A reference classifier, not a GRNN: ``sigma`` is
    NaN and the provenance names the file.
    """
    path = Path(path)
    if not path.is_file():
        raise BadInput(f"threshold map not found: {path}")
    raw = path.read_bytes()
    parts = raw.split(b"\n", 3)
    if len(parts) < 4 or parts[0] != b"TMAP" or not parts[1].startswith(b"YUV"):
        raise BadInput(f"{path} is not a CMVision threshold map (no TMAP/YUV header)")
    try:
        dims = tuple(int(x) for x in parts[2].split())
    except ValueError:
        raise BadInput(f"{path}: bad threshold-map size line {parts[2][:40]!r}") from None
    if len(dims) != 3 or any(d not in (1, 2, 4, 8, 16, 32, 64) for d in dims):
        raise BadInput(f"{path}: threshold-map sizes must be 3 powers of two <= 64, got {dims}")
    body = parts[3]
    n = dims[0] * dims[1] * dims[2]
    if len(body) != n:
        raise BadInput(f"{path}: threshold map should hold {n} bytes after the header, "
                       f"got {len(body)} (truncated?)")
    tm = np.frombuffer(body, dtype=np.uint8).reshape(dims)
    for axis, d in enumerate(dims):
        tm = np.repeat(tm, 64 // d, axis=axis)
    return ColourTable(np.ascontiguousarray(tm).reshape(-1), 6, tuple(classes),
                       provenance={"source": str(path), "kind": "CMVision threshold map",
                                   "dims": list(dims)})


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
    mass = grid_class_mass(_prototypes(x, y, n_classes), bits, sigma)
    return _decide(mass, min_kernel_mass).reshape(-1)


@dataclass(frozen=True)
class ResolutionPoint:
    """One row of the table-size study: accuracy of a ``bits``-bit table on held-out pixels."""

    bits: int
    size_bytes: int
    balanced_accuracy: float  # against the held-out labels
    agreement_with_exact: float  # fraction of held-out pixels where table == exact GRNN
    bake_seconds: float  # wall-clock, informative only


def resolution_study(
    train_frames: Sequence[YUV422Frame],
    train_masks: Sequence[NDArray[np.uint8]],
    test_frames: Sequence[YUV422Frame],
    test_masks: Sequence[NDArray[np.uint8]],
    sigma: float,
    bits_list: Sequence[int] = (4, 5, 6, 7),
    classes: Sequence[ColourClass] = DEFAULT_CLASSES,
    cap_per_class: int = 2000,
    seed: int = 0,
    min_kernel_mass: float = 1e-3,
) -> list[ResolutionPoint]:
    """Accuracy against table size: bake tables of several resolutions, test on held-out frames.

    Returns one `ResolutionPoint` per entry of ``bits_list``. The lead reruns this on rendered
    frames to choose the default-scene resolution.
    """
    classes = check_classes(classes)
    n = len(classes)
    rng = np.random.default_rng(seed)
    x, y = gather_pixels(zip(train_frames, train_masks, strict=True), n, cap_per_class, rng)
    xt, yt = gather_pixels(zip(test_frames, test_masks, strict=True), n, cap_per_class, rng)
    exact = _decide(_class_mass(_prototypes(x, y, n), xt.astype(float), sigma), min_kernel_mass)
    out = []
    for b in bits_list:
        t0 = time.perf_counter()
        table = ColourTable(bake_lut(x, y, n, int(b), sigma, min_kernel_mass), int(b), classes)
        dt = time.perf_counter() - t0
        pred = table.classify_yuv(xt)
        out.append(ResolutionPoint(int(b), table.size_bytes, _balanced_accuracy(pred, yt, n),
                                   float(np.mean(pred == exact)), dt))
    return out


def plot_sigma_curve(curve: SigmaCurve, path: str | Path, title: str = "") -> None:
    """Save a PNG of held-out balanced accuracy against sigma."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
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
    plt.close(fig)


def plot_resolution_study(rows: Sequence[ResolutionPoint], path: str | Path,
                          title: str = "") -> None:
    """Save a PNG of held-out accuracy (and agreement with the exact GRNN) against table size."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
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
    plt.close(fig)

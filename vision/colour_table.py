"""The colour table: a quantised YUV -> colour-class lookup table (thesis §4.3, DESIGN.md §6).

A table is the GRNN of labelled pixels (`vision.grnn`) evaluated once at the bin centres of a
YUV cube of ``2**bits`` levels per channel. At run time a pixel costs one lookup in that flat
uint8 table, indexed ``(Y >> s) << 2b | (U >> s) << b | (V >> s)`` with ``s = 8 - b``: no
online computation. Training is `vision.table_training`, the file format `vision.table_file`,
CMVision threshold maps `vision.cmvision`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from vision.frame import YUV422Frame
from vision.grnn import SigmaCurve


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
    provenance: dict[str, object] = field(default_factory=dict)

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

    # --- run time ----------------------------------------------------------------------------
    def classify(self, frame: YUV422Frame, out: NDArray[np.uint8] | None = None
                 ) -> NDArray[np.uint8]:
        """YUV422 frame -> (H, W) uint8 class image: one table lookup per pixel (compiled,
        `vision.lookup`), into ``out`` ((H, W) uint8) if given."""
        if not isinstance(frame, YUV422Frame):
            raise BadInput(f"classify needs a YUV422Frame, got {type(frame).__name__}")
        from vision.lookup import classify_full  # numba: loaded when first needed

        if out is not None and (out.shape != frame.shape or out.dtype != np.uint8
                                or not out.flags.c_contiguous):
            raise BadInput(f"out must be C-contiguous uint8 {frame.shape}, got {out.dtype} "
                           f"{out.shape}")
        return classify_full(frame.data, self.lut, self.bits, out)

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

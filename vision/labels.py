"""Labelled images: colour classes from JSON, images read as YUV422 frames, and training sets
of images with their label masks for `vision.table_training.train_colour_table`.

Label masks are PNGs holding one class index per pixel (`save_mask`); the
station's labeler makes them from seed clicks, the simulator from its segmentation buffer.
Colour classes come from a JSON file (`load_classes`): ``[{"name": "none", "display_rgb":
[128, 128, 128]}, {"name": "green", "display_rgb": [0, 200, 0]}, ...]`` (or ``{"classes":
[...]}``); class 0 must be "none". The default is the thesis's six plus none.

Images (`read_image`): a ``.yuv`` raw YUYV file needs its size; a PNG/JPEG is either ordinary
RGB (converted with `vision.frame.rgb_to_frame`) or, with ``yuv_png=True``, YUV stored in the
R, G, B channels, as the Aibo frames of the shared data are.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import cast

import cv2
import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.common.output_files import write_image
from vision.colour_table import DEFAULT_CLASSES, ColourClass, check_classes
from vision.frame import YUV422Frame, rgb_to_frame, yuv444_to_frame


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
    write_image(path, mask, overwrite=True)


def load_classes(path: str | Path | None) -> tuple[ColourClass, ...]:
    """Colour classes from a JSON file (see the module docstring); None -> DEFAULT_CLASSES."""
    if path is None:
        return DEFAULT_CLASSES
    p = Path(path)
    if not p.is_file():
        raise BadInput(f"classes file not found: {p}")
    try:
        raw = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise BadInput(f"{p}: not a JSON classes file ({exc})") from None
    return classes_from_json(raw, str(p))


def classes_from_json(raw: object, where: str = "classes") -> tuple[ColourClass, ...]:
    if isinstance(raw, dict):
        raw = raw.get("classes")
    if not isinstance(raw, list):
        raise BadInput(f"{where}: expected a list of {{name, display_rgb}} objects")
    out = []
    for i, c in enumerate(raw):
        if not isinstance(c, dict) or not isinstance(c.get("name"), str):
            raise BadInput(f"{where}: class {i} needs a name")
        rgb = c.get("display_rgb")
        if not isinstance(rgb, list) or len(rgb) != 3 or \
                not all(isinstance(v, int) and not isinstance(v, bool) for v in rgb):
            raise BadInput(f"{where}: class {c['name']!r} needs display_rgb: 3 ints 0..255")
        out.append(ColourClass(c["name"], (rgb[0], rgb[1], rgb[2])))
    return check_classes(out)


def classes_to_json(classes: Sequence[ColourClass]) -> list[dict]:
    return [{"name": c.name, "display_rgb": list(c.display_rgb)} for c in classes]


def read_image(path: str | Path, yuv_png: bool = False, size: tuple[int, int] | None = None
               ) -> YUV422Frame:
    """An image file -> YUV422 frame (see the module docstring). ``size`` = (w, h) for .yuv."""
    p = Path(path)
    if not p.is_file():
        raise BadInput(f"image not found: {p}")
    if p.suffix.lower() == ".yuv":
        if size is None:
            raise BadInput(f"{p}: a raw .yuv file needs its size (--size WxH)")
        return YUV422Frame.from_bytes(p.read_bytes(), *size)
    img = cv2.imread(str(p), cv2.IMREAD_COLOR)
    if img is None:
        raise BadInput(f"cannot read image {p}: not a PNG/JPEG/BMP image")
    # IMREAD_COLOR always decodes to 8-bit BGR; cv2's stubs only say "some numeric array"
    rgb = cast("NDArray[np.uint8]", np.ascontiguousarray(img[:, :, ::-1]))
    if rgb.shape[1] % 2:
        rgb = rgb[:, :-1]
    if yuv_png:
        return yuv444_to_frame(rgb)
    return rgb_to_frame(rgb)


def class_counts(masks: Sequence[NDArray[np.uint8]], classes: Sequence[ColourClass]
                 ) -> dict[str, int]:
    """Labelled pixels per class over all masks (class 0, "none", included)."""
    total = np.zeros(len(classes), np.int64)
    for m in masks:
        if m.max(initial=0) >= len(classes):
            raise BadInput(f"a mask holds class {m.max()} but there are {len(classes)} classes")
        total += np.bincount(m.ravel(), minlength=len(classes))
    return {c.name: int(n) for c, n in zip(classes, total, strict=True)}


def load_training_set(images: Sequence[str | Path], masks: Sequence[str | Path],
                      classes: str | Path | Sequence[ColourClass] | None = None,
                      yuv_png: bool = False
                      ) -> tuple[list[YUV422Frame], list[NDArray[np.uint8]],
                                 tuple[ColourClass, ...]]:
    """Images and their label masks -> ``(frames, masks, classes)`` for `train_colour_table`.

    ``classes``: a JSON file, a class sequence, or None for the default six plus none. Every
    mask must match its image's size and hold only known class indices (BadInput otherwise).
    """
    if len(images) != len(masks):
        raise BadInput(f"got {len(images)} images but {len(masks)} masks")
    if not images:
        raise BadInput("no training images were given")
    cls = load_classes(classes) if classes is None or isinstance(classes, str | Path) \
        else check_classes(classes)
    frames, ms = [], []
    for img_path, mask_path in zip(images, masks, strict=True):
        frame = read_image(img_path, yuv_png=yuv_png)
        mask = load_mask(mask_path)
        if mask.shape[1] == frame.width_px + 1:  # odd-width image: read_image dropped a column
            mask = mask[:, :-1]
        if mask.shape != frame.shape:
            raise BadInput(f"mask {mask_path} is {mask.shape[1]}x{mask.shape[0]} but image "
                           f"{img_path} is {frame.width_px}x{frame.height_px}")
        if mask.max(initial=0) >= len(cls):
            raise BadInput(f"mask {mask_path} holds class {mask.max()} but there are only "
                           f"{len(cls)} classes")
        frames.append(frame)
        ms.append(np.ascontiguousarray(mask))
    return frames, ms, cls


__all__ = ["class_counts", "classes_from_json", "classes_to_json", "load_classes",
           "load_training_set", "read_image"]

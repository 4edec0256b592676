"""The station's output files, written with `robotlib.common.output_files` (DESIGN.md §10), the
project's one place for safe writing: a file appears whole or not at all, nothing is written through
or in place of a symlink, device, FIFO, socket or folder, and an existing file is replaced only when
the caller says so (``overwrite``). This module only adds the PNG encoding of the station's images
and names the option in its messages."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.common.output_files import atomic_write, check_destination


def check_output_file(path: str | os.PathLike[str], what: str = "output", *,
                      overwrite: bool = True) -> Path:
    """``path`` if a regular file may be (re)placed there (an existing one only with
    ``overwrite``); BadInput, naming the option ``what``, otherwise."""
    try:
        return check_destination(path, "file", overwrite=overwrite)
    except BadInput as exc:
        hint = "" if overwrite or "exists" not in str(exc) else " (give --force to replace it)"
        raise BadInput(f"{what} {exc}{hint}") from None


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes, what: str = "output", *,
                       overwrite: bool = True) -> Path:
    """Write ``data`` to ``path`` through a temporary file beside it and a rename."""
    p = check_output_file(path, what, overwrite=overwrite)
    try:
        with atomic_write(p, overwrite=overwrite) as fh:
            fh.write(data)
    except PermissionError as exc:
        raise BadInput(f"cannot write {what} {p}: {exc.strerror or exc}") from None
    return p


def encode_png(image: NDArray[np.uint8], rgb: bool = True) -> bytes:
    """An RGB (H, W, 3) or single-channel (H, W) uint8 image -> PNG bytes."""
    img = cv2.cvtColor(image, cv2.COLOR_RGB2BGR) if rgb and image.ndim == 3 else image
    ok, buf = cv2.imencode(".png", img)
    if not ok:
        raise BadInput("PNG encoding failed")
    return bytes(buf.tobytes())


def write_png_atomic(path: str | os.PathLike[str], image: NDArray[np.uint8], rgb: bool = True,
                     what: str = "output", *, overwrite: bool = True) -> Path:
    return write_bytes_atomic(path, encode_png(image, rgb), what, overwrite=overwrite)


__all__ = ["check_output_file", "encode_png", "write_bytes_atomic", "write_png_atomic"]

"""The colour-table file format (version 1).

A ``.npz`` holding ``lut`` (uint8, ``2**(3*bits)``) and ``meta`` (the UTF-8 bytes of a JSON
object: format, format_version, classes with display colours, bits, sigma, min_kernel_mass,
sigma_curve, provenance). It is read without pickle and with every size checked first
(vision.artefact_io); any damaged, foreign or hostile file is a BadInput.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, cast

import numpy as np

from robotlib.common.errors import BadInput
from robotlib.common.output_files import atomic_write
from vision.artefact_io import finite_float, finite_int, load_npz, read_metadata
from vision.colour_table import ColourClass, ColourTable
from vision.grnn import SigmaCurve

FORMAT = "colour-table"
FORMAT_VERSION = 1


def metadata(table: ColourTable) -> dict[str, Any]:
    """The JSON object stored beside the table's entries."""
    curve = None
    if table.sigma_curve is not None:
        c = table.sigma_curve
        curve = {"sigmas": list(c.sigmas), "balanced_accuracy": list(c.balanced_accuracy),
                 "n_train": c.n_train, "n_heldout": c.n_heldout}
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "classes": [{"name": c.name, "display_rgb": list(c.display_rgb)} for c in table.classes],
        "bits": table.bits,
        "index": "(Y >> s) << 2b | (U >> s) << b | (V >> s), s = 8 - b, b = bits",
        "colour_space": "YUV BT.601 full range",
        "sigma": table.sigma,
        "min_kernel_mass": table.min_kernel_mass,
        "sigma_curve": curve,
        "provenance": table.provenance,
    }

def save(table: ColourTable, path: str | Path) -> None:
    """Write the table as .npz (``lut`` + JSON ``meta``); loadable without pickle.

    The file is written beside ``path`` and moved into place when complete
    (robotlib.common.output_files): an earlier table is replaced only by a whole one, and a
    symlink, device or FIFO at ``path`` is refused.
    """
    meta = np.frombuffer(json.dumps(metadata(table)).encode("utf-8"), dtype=np.uint8)
    with atomic_write(path, overwrite=True) as fh:
        np.savez_compressed(fh, lut=table.lut, meta=meta)


MAX_FILE_BYTES = 64 * 1024 * 1024  # an 8-bit table is 16 MiB before compression
MAX_ARRAY_BYTES = (1 << 24) + 4096  # the 8-bit table, plus its npy header
MAX_ARRAYS = 8


def load(path: str | Path) -> ColourTable:
    """Read a table written by `save`; any damaged, foreign or hostile file is a BadInput.

    Limits (vision.artefact_io): the file, each array, the metadata's size and nesting depth;
    an npy header that claims more than its data is refused before anything is allocated.
    """
    path = Path(path)
    arrays = load_npz(path, "colour table", max_file_bytes=MAX_FILE_BYTES,
                      max_array_bytes=MAX_ARRAY_BYTES, max_arrays=MAX_ARRAYS)
    if not {"lut", "meta"} <= set(arrays):
        raise BadInput(f"{path} is not a colour table (arrays {sorted(arrays)})")
    lut = arrays["lut"]
    meta = read_metadata(arrays, "meta", path, "colour table", file_format=FORMAT,
                         version=FORMAT_VERSION, remedy="retrain it (robotlib train colour-table)")
    try:
        bits = finite_int(meta["bits"], "bits", 1, 8)
        # the RGB length is checked by check_classes when the ColourTable is built below
        classes = tuple(
            ColourClass(str(c["name"]), cast("tuple[int, int, int]", tuple(
                finite_int(v, "display_rgb", 0, 255) for v in c["display_rgb"])))
            for c in meta["classes"])
        curve_m = meta.get("sigma_curve")
        curve = None if curve_m is None else SigmaCurve(
            tuple(finite_float(s, "sigma_curve") for s in curve_m["sigmas"]),
            tuple(finite_float(a, "sigma_curve") for a in curve_m["balanced_accuracy"]),
            finite_int(curve_m["n_train"], "n_train", 0, 2**62),
            finite_int(curve_m["n_heldout"], "n_heldout", 0, 2**62))
        provenance = meta.get("provenance") or {}
        if not isinstance(provenance, dict):
            raise BadInput("provenance is not an object")
        return ColourTable(lut, bits, classes, finite_float(meta["sigma"], "sigma"),
                           finite_float(meta["min_kernel_mass"], "min_kernel_mass"), curve,
                           dict(provenance))
    except BadInput as exc:
        raise BadInput(f"{path}: {exc}") from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise BadInput(f"{path}: colour table metadata is incomplete ({exc!r})") from None

"""Reading trained artefacts (``.npz`` of arrays plus JSON metadata) from untrusted files.

Used by the colour-table file (vision.table_file) and the inverse-model file
(robotlib.inverse.nets_file): `load_npz` reads the arrays, `parse_json` and `read_metadata`
the metadata, `finite_int` and `finite_float` its numbers. Every problem is a `BadInput`
naming the file, never another exception, and no claim in the file is trusted before it is
checked against a limit (`load_npz` and `parse_json` list them).
"""

from __future__ import annotations

import io
import json
import math
import os
import stat
import struct
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.common.input_files import read_regular, stat_path

MAX_JSON_BYTES = 4 * 1024 * 1024
MAX_JSON_DEPTH = 64

# what a damaged zip or npy member can raise inside zipfile and numpy's format reader
_READ_ERRORS = (zipfile.BadZipFile, zlib.error, OSError, EOFError, ValueError, KeyError,
                struct.error, NotImplementedError, RuntimeError, OverflowError,
                RecursionError, SyntaxError, TypeError, UnicodeDecodeError)


def read_limited(path: str | os.PathLike[str], what: str, max_bytes: int) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` (BadInput otherwise)."""
    p = Path(path)
    st = stat_path(p, f"{what} not found (no such file): {p}", f"{p}: cannot read the {what}")
    if not stat.S_ISREG(st.st_mode):
        raise BadInput(f"{p} is not a regular file (a {what} is a .npz file)")
    return read_regular(p, st, what, max_bytes)


def load_npz(path: str | os.PathLike[str], what: str, *, max_file_bytes: int,
             max_array_bytes: int, max_arrays: int) -> dict[str, NDArray[Any]]:
    """The arrays of an ``.npz`` file, every claim checked first (BadInput naming the file).

    Limits, each checked before anything is read or allocated:

    - the file is a regular file of at most ``max_file_bytes``;
    - the zip directory holds at most ``max_arrays`` members, each a ``.npy`` whose declared size
      is at most ``max_array_bytes`` (a zip member is never read past its declared size, so a
      deflate bomb cannot grow beyond it);
    - each ``.npy`` header (parsed by numpy's own, size-limited header reader) must describe a
      plain numeric array (no objects, so nothing can be unpickled) whose size is exactly the
      member's data: a header claiming a huge array is refused before anything is allocated.
    """
    p = Path(path)
    raw = read_limited(p, what, max_file_bytes)
    try:
        zf = zipfile.ZipFile(io.BytesIO(raw))
        members = zf.infolist()
        if len(members) > max_arrays:
            raise BadInput(f"{p}: {len(members)} arrays; a {what} has at most {max_arrays}")
        out: dict[str, NDArray[Any]] = {}
        for info in members:
            out[_array_name(info, p, what)] = _read_member(zf, info, p, max_array_bytes)
        return out
    except BadInput:
        raise
    except _READ_ERRORS as exc:
        raise BadInput(f"{p} is not a readable {what} (truncated or corrupt: "
                       f"{type(exc).__name__}: {exc})") from None


def _array_name(info: zipfile.ZipInfo, p: Path, what: str) -> str:
    if not info.filename.endswith(".npy") or info.is_dir():
        raise BadInput(f"{p}: member {info.filename!r} is not an array; not a {what}")
    return info.filename[:-4]


def _read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, p: Path,
                 max_array_bytes: int) -> NDArray[Any]:
    if info.file_size > max_array_bytes:
        raise BadInput(f"{p}: array {info.filename!r} declares {info.file_size} bytes "
                       f"(limit {max_array_bytes})")
    with zf.open(info) as fh:
        try:  # numpy's own header parser on untrusted bytes: whatever it raises is damage
            version = np.lib.format.read_magic(fh)
            if version == (1, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
            elif version in ((2, 0), (3, 0)):
                shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
            else:
                raise BadInput(f"{p}: array {info.filename!r} has npy version {version}")
        except BadInput:
            raise
        except Exception as exc:  # tokenize.TokenError, SyntaxError, ValueError, ...
            raise BadInput(f"{p}: array {info.filename!r} has a damaged npy header "
                           f"({type(exc).__name__}: {exc})") from None
        if dtype.hasobject or dtype.itemsize == 0 or dtype.kind not in "biufc":
            raise BadInput(f"{p}: array {info.filename!r} is not numeric ({dtype})")
        count = math.prod(int(n) for n in shape)
        header_bytes = fh.tell()
        if count * dtype.itemsize != info.file_size - header_bytes:
            raise BadInput(f"{p}: array {info.filename!r} claims shape {tuple(shape)} of "
                           f"{dtype}, but holds {info.file_size - header_bytes} bytes")
        data = fh.read(count * dtype.itemsize)
    if len(data) != count * dtype.itemsize:
        raise BadInput(f"{p}: array {info.filename!r} is truncated")
    a = np.frombuffer(data, dtype=dtype, count=count)
    return a.reshape(shape, order="F" if fortran else "C")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{text} is not a finite number")
    return value


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def _depth(obj: Any, limit: int) -> int:
    """The nesting depth of a parsed JSON value, stopping once past ``limit``."""
    best, stack = 0, [(obj, 1)]
    while stack:
        value, d = stack.pop()
        if d > limit:
            return d
        best = max(best, d)
        if isinstance(value, dict):
            stack.extend((v, d + 1) for v in value.values())
        elif isinstance(value, list):
            stack.extend((v, d + 1) for v in value)
    return best


def parse_json(data: bytes, where: str) -> Any:
    """Parse untrusted JSON metadata: size, depth and finiteness checked (BadInput).

    At most `MAX_JSON_BYTES`, nested at most `MAX_JSON_DEPTH` deep, and no NaN or Infinity
    (neither as a constant nor as an overflowing literal like ``1e400``).
    """
    if len(data) > MAX_JSON_BYTES:
        raise BadInput(f"{where}: metadata of {len(data)} bytes (limit {MAX_JSON_BYTES})")
    try:
        text = data.decode("utf-8")
        # json's C parser recurses once per level; the depth is checked on the text first so
        # that it never recurses far: any '[' or '{' run deeper than the limit is refused
        if _bracket_depth(text) > MAX_JSON_DEPTH:
            raise BadInput(f"{where}: metadata nested deeper than {MAX_JSON_DEPTH} levels")
        value = json.loads(text, parse_float=_finite_float, parse_constant=_reject_constant)
    except BadInput:
        raise
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise BadInput(f"{where}: metadata is not valid JSON ({exc})") from None
    if _depth(value, MAX_JSON_DEPTH) > MAX_JSON_DEPTH:
        raise BadInput(f"{where}: metadata nested deeper than {MAX_JSON_DEPTH} levels")
    return value


def _bracket_depth(text: str) -> int:
    """The nesting depth of JSON text (brackets inside strings skipped), up to the limit + 1."""
    depth = best = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            if depth > best:
                best = depth
                if best > MAX_JSON_DEPTH:
                    return best
        elif ch in "]}":
            depth -= 1
    return best


def read_metadata(arrays: dict[str, NDArray[Any]], key: str, path: Path, what: str, *,
                  file_format: str, version: int, remedy: str) -> dict[str, Any]:
    """The JSON object an artefact keeps as bytes in ``arrays[key]``, checked to be of
    ``file_format`` and ``version`` (BadInput naming ``path`` and ``what`` otherwise;
    ``remedy`` says what to do about another version)."""
    a_what = f"{'an' if what[:1] in 'aeiou' else 'a'} {what} file"
    if key not in arrays:
        raise BadInput(f"{path}: not {a_what} (no metadata)")
    raw = arrays[key]
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise BadInput(f"{path}: corrupt {what} metadata (not a byte string)")
    meta = parse_json(raw.tobytes(), str(path))
    if not isinstance(meta, dict):
        raise BadInput(f"{path}: corrupt {what} metadata (not an object)")
    if meta.get("format") != file_format:
        raise BadInput(f"{path}: not {a_what} (format {meta.get('format')!r})")
    if meta.get("format_version") != version:
        raise BadInput(f"{path}: {what} format version {meta.get('format_version')!r}, this "
                       f"program reads version {version}; {remedy}")
    return meta


def finite_int(value: Any, what: str, lo: int, hi: int) -> int:
    """``value`` as an int in [lo, hi]: a JSON integer (or integral float), never inf/NaN."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise BadInput(f"{what} must be an integer, got {value!r}")
    if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
        raise BadInput(f"{what} must be an integer, got {value!r}")
    n = int(value)
    if not lo <= n <= hi:
        raise BadInput(f"{what} must be in {lo}..{hi}, got {n}")
    return n


def finite_float(value: Any, what: str) -> float:
    """``value`` as a finite float (BadInput otherwise)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise BadInput(f"{what} must be a number, got {value!r}")
    try:
        x = float(value)
    except OverflowError:
        raise BadInput(f"{what} is too large, got {value!r}") from None
    if not math.isfinite(x):
        raise BadInput(f"{what} must be finite, got {value!r}")
    return x


__all__ = ["MAX_JSON_BYTES", "MAX_JSON_DEPTH", "finite_float", "finite_int", "load_npz",
           "parse_json", "read_limited", "read_metadata"]

"""Reader and writer for C3D, the biomechanics binary marker format (3-D point data only).

Layout (c3d.org, "The C3D File Format User Guide"): the file is 512-byte blocks. Block 1 is
the header (byte 0: the first parameter block, byte 1: 0x50; 16-bit words: 2 points, 3 analog
measurements per frame, 4-5 first and last frame, 7-8 the float POINT:SCALE, 9 DATA_START,
11-12 the frame rate). The parameter section starts with 4 bytes (-, 0x50, block count,
processor type: 84 Intel, 85 DEC, 86 MIPS), then records: a signed name length, a group id
(negative for a group, the owning group's id for a parameter), the name, a 16-bit offset to the
next record, and for a parameter its type (-1 char, 1 byte, 2 int16, 4 float), dimensions and
column-major data. The data section holds, per frame, X, Y, Z and a residual word per point,
as int16 scaled by POINT:SCALE (> 0) or as float32 already in POINT:UNITS (< 0); a negative
residual marks an invalid point, returned as NaN. Analog samples after the points are skipped.

Only Intel (little-endian) files are read; DEC and MIPS files are rejected with a message.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from robotlib.motion._io import read_bytes, unit_scale
from robotlib.motion.records import PointTrajectories
from vision.errors import BadInput

BLOCK = 512
KEY = 0x50
INTEL = 84
_PROCESSORS = {84: "Intel", 85: "DEC", 86: "MIPS"}
_TYPE_SIZES = {-1: 1, 1: 1, 2: 2, 4: 4}


@dataclass(frozen=True)
class _Param:
    type: int
    dims: tuple[int, ...]
    raw: bytes

    def scalar(self) -> float:
        return float(self.numbers().reshape(-1)[0])

    def numbers(self) -> np.ndarray:
        dtype = {1: "<i1", 2: "<i2", 4: "<f4"}.get(self.type)
        if dtype is None:
            raise BadInput("a numeric C3D parameter holds characters")
        a = np.frombuffer(self.raw, dtype=dtype)
        if a.size == 0:
            raise BadInput("an empty C3D parameter where a number is needed")
        return a

    def strings(self) -> list[str]:
        text = self.raw.decode("latin-1")
        if not self.dims:
            return [text.strip()]
        width = self.dims[0]
        return [text[i : i + width].strip() for i in range(0, len(text), max(width, 1))]


def _parse_parameters(data: bytes, start: int, source: str) -> tuple[int, dict[str, _Param]]:
    if len(data) < start + 4:
        raise BadInput(f"{source}: truncated before the parameter section")
    n_blocks, processor = data[start + 2], data[start + 3]
    if processor != INTEL:
        name = _PROCESSORS.get(processor)
        if name is None:
            raise BadInput(f"{source}: unknown C3D processor type {processor}")
        raise BadInput(
            f"{source}: a {name}-format C3D file; only Intel (PC) byte order is supported, "
            "convert it first (e.g. with the C3Deditor or ezc3d)"
        )
    end = min(len(data), start + max(n_blocks, 1) * BLOCK)
    groups: dict[int, str] = {}
    pending: list[tuple[int, str, _Param]] = []
    pos = start + 4
    while pos + 2 <= end:
        n_char, gid = struct.unpack_from("<bb", data, pos)
        if n_char == 0:
            break
        name_end = pos + 2 + abs(n_char)
        if name_end + 2 > end:
            raise BadInput(f"{source}: the parameter section is truncated")
        name = data[pos + 2 : name_end].decode("latin-1").upper()
        (offset,) = struct.unpack_from("<h", data, name_end)
        if gid < 0:
            groups[-gid] = name
        elif gid > 0:
            p = name_end + 2
            if p + 2 > end:
                raise BadInput(f"{source}: parameter {name} is truncated")
            ptype, ndim = struct.unpack_from("<bB", data, p)
            if ptype not in _TYPE_SIZES:
                raise BadInput(f"{source}: parameter {name} has unknown type {ptype}")
            dims = tuple(data[p + 2 : p + 2 + ndim])
            size = _TYPE_SIZES[ptype] * int(np.prod(dims, dtype=np.int64))
            d0 = p + 2 + ndim
            if d0 + size > end:
                raise BadInput(f"{source}: parameter {name} is truncated")
            pending.append((gid, name, _Param(ptype, dims, bytes(data[d0 : d0 + size]))))
        if offset == 0:
            break
        if offset < 0:
            raise BadInput(f"{source}: a parameter record points backwards (corrupt)")
        pos = name_end + offset
    params = {f"{groups.get(g, f'GROUP{g}')}:{n}": p for g, n, p in pending}
    return n_blocks, params


def read_c3d(path: str | Path) -> PointTrajectories:
    """Read the 3-D points of a C3D file; positions in metres, NaN where invalid."""
    return parse_c3d(read_bytes(path), source=str(path))


def parse_c3d(data: bytes, source: str = "C3D") -> PointTrajectories:
    """Parse the bytes of a C3D file (see the module docstring)."""
    if len(data) < BLOCK or data[1] != KEY or data[0] < 2:
        raise BadInput(f"{source}: not a C3D file (no 0x50 key in a 512-byte header)")
    _, params = _parse_parameters(data, (data[0] - 1) * BLOCK, source)
    n_points_h, n_analog, first, last = struct.unpack_from("<HHHH", data, 2)
    (scale_h,) = struct.unpack_from("<f", data, 12)
    (data_start_h,) = struct.unpack_from("<H", data, 16)
    (rate_h,) = struct.unpack_from("<f", data, 20)

    def get(name: str) -> _Param | None:
        return params.get(name)

    used = get("POINT:USED")
    n_points = int(used.numbers()[0]) & 0xFFFF if used is not None else n_points_h
    if used is not None and n_points != n_points_h:
        raise BadInput(f"{source}: POINT:USED is {n_points} but the header says {n_points_h}")
    scale = p.scalar() if (p := get("POINT:SCALE")) is not None else scale_h
    rate = p.scalar() if (p := get("POINT:RATE")) is not None else rate_h
    data_start = int(p.numbers()[0]) if (p := get("POINT:DATA_START")) is not None else 0
    data_start = (data_start & 0xFFFF) or data_start_h
    units = p.strings()[0] if (p := get("POINT:UNITS")) is not None else "mm"
    if not (np.isfinite(rate) and rate > 0):
        raise BadInput(f"{source}: the point rate must be positive, got {rate}")
    if not np.isfinite(scale) or scale == 0:
        raise BadInput(f"{source}: POINT:SCALE must be non-zero, got {scale}")
    if last < first:
        raise BadInput(f"{source}: the last frame {last} is before the first {first}")
    n_frames = last - first + 1
    labels: list[str] = []
    for key in ["POINT:LABELS"] + [f"POINT:LABELS{i}" for i in range(2, 100)]:
        p = get(key)
        if p is None:
            break
        labels += p.strings()
    labels = labels[:n_points]
    if len(labels) < n_points:
        labels += [f"POINT{i + 1}" for i in range(len(labels), n_points)]
    labels = [lab or f"POINT{i + 1}" for i, lab in enumerate(labels)]

    is_float = scale < 0
    dtype = np.dtype("<f4" if is_float else "<i2")
    per_frame = 4 * n_points + n_analog
    start = (data_start - 1) * BLOCK
    need = n_frames * per_frame * dtype.itemsize
    if data_start < 2 or start + need > len(data):
        raise BadInput(
            f"{source}: truncated: {n_frames} frames need {need} bytes from byte {start}, "
            f"the file has {max(len(data) - start, 0)}"
        )
    raw = np.frombuffer(data, dtype=dtype, count=n_frames * per_frame, offset=start)
    raw = raw.reshape(n_frames, per_frame)[:, : 4 * n_points].reshape(n_frames, n_points, 4)
    xyz = raw[..., :3].astype(float)
    if not is_float:
        xyz *= abs(scale)
    invalid = raw[..., 3].astype(float) < 0
    xyz[invalid] = np.nan
    xyz[~np.isfinite(xyz).all(axis=-1)] = np.nan
    xyz *= unit_scale(units, source)
    times = np.arange(n_frames) / rate
    return PointTrajectories(times, tuple(labels), xyz, float(rate), source)


def _record(name: str, gid: int, body: bytes) -> bytes:
    enc = name.upper().encode("ascii")
    return struct.pack("<bb", len(enc), gid) + enc + struct.pack("<h", 2 + len(body)) + body


def _param(name: str, gid: int, ptype: int, dims: tuple[int, ...], raw: bytes) -> bytes:
    body = struct.pack("<bB", ptype, len(dims)) + bytes(dims) + raw + b"\x00"  # empty description
    return _record(name, gid, body)


def write_c3d(
    path: str | Path,
    names: list[str] | tuple[str, ...],
    points_m: ArrayLike,
    rate_hz: float,
    *,
    fmt: str = "float",
    units: str = "mm",
    scale: float | None = None,
) -> None:
    """Write 3-D points (N, M, 3) in metres to an Intel C3D file; NaN points become invalid.

    Parameters
    ----------
    fmt : ``"float"`` (float32 in ``units``) or ``"int"`` (int16 times ``scale``).
    units : POINT:UNITS, the unit stored in the file (``"mm"`` or ``"m"``).
    scale : for ``"int"``, ``units`` per integer step; by default max |coordinate| / 32000.
        For ``"float"`` its magnitude only sets the residual unit (default 1/32000 of the range).
    """
    pts = np.asarray(points_m, dtype=float)
    names = [str(n) for n in names]
    if pts.ndim != 3 or pts.shape[2] != 3 or pts.shape[1] != len(names) or pts.shape[0] < 1:
        raise BadInput(f"points must be (N, M, 3) with M = {len(names)} names, got {pts.shape}")
    if fmt not in ("float", "int"):
        raise BadInput(f"unknown C3D format {fmt!r}; use 'float' or 'int'")
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise BadInput(f"the rate must be positive, got {rate_hz}")
    n_frames, n_points = pts.shape[:2]
    if n_frames > 65535 or n_points > 255:
        raise BadInput("this writer handles at most 65535 frames and 255 points")
    if any(len(n.encode("latin-1", "replace")) > 32 for n in names):
        raise BadInput("C3D labels are at most 32 characters here")
    in_units = pts / unit_scale(units, "write_c3d")
    valid = np.all(np.isfinite(in_units), axis=-1)
    span = float(np.max(np.abs(in_units[valid]))) if valid.any() else 1.0
    step = scale if scale is not None else max(span, 1e-9) / 32000.0
    if not (np.isfinite(step) and step > 0):
        raise BadInput(f"the scale must be positive, got {step}")
    if fmt == "int":
        q = np.where(valid[..., None], np.round(in_units / step), 0.0)
        if np.any(np.abs(q) > 32767):
            raise BadInput("coordinates overflow int16 at this scale; choose a larger scale")
        rec = np.zeros((n_frames, n_points, 4), dtype="<i2")
        rec[..., :3] = q.astype("<i2")
        rec[..., 3] = np.where(valid, 0, -1)
        point_scale = step
    else:
        rec = np.zeros((n_frames, n_points, 4), dtype="<f4")
        rec[..., :3] = np.where(valid[..., None], in_units, 0.0)
        rec[..., 3] = np.where(valid, 0.0, -1.0)
        point_scale = -step

    width = max(4, max((len(n) for n in names), default=4))
    labels = b"".join(n.encode("latin-1", "replace").ljust(width) for n in names)

    def section(data_start: int) -> bytes:
        body = _record("POINT", -1, b"\x00")
        body += _param("USED", 1, 2, (), struct.pack("<h", n_points))
        body += _param("SCALE", 1, 4, (), struct.pack("<f", point_scale))
        body += _param("RATE", 1, 4, (), struct.pack("<f", rate_hz))
        body += _param("DATA_START", 1, 2, (), struct.pack("<h", data_start))
        body += _param("FRAMES", 1, 2, (), struct.pack("<H", n_frames))
        body += _param("UNITS", 1, -1, (len(units),), units.encode("ascii"))
        body += _param("LABELS", 1, -1, (width, n_points), labels)
        body += _param("DESCRIPTIONS", 1, -1, (1, n_points), b" " * n_points)
        body += _record("ANALOG", -2, b"\x00")
        body += _param("USED", 2, 2, (), struct.pack("<h", 0))
        body += _param("RATE", 2, 4, (), struct.pack("<f", 0.0))  # no analog channels
        return body + b"\x00\x00"

    n_blocks = -(-(4 + len(section(0))) // BLOCK)
    data_start = 2 + n_blocks
    params = bytes([1, KEY, n_blocks, INTEL]) + section(data_start)
    params = params.ljust(n_blocks * BLOCK, b"\x00")
    header = bytearray(BLOCK)
    header[0], header[1] = 2, KEY
    struct.pack_into("<HHHHH", header, 2, n_points, 0, 1, n_frames, 0)
    struct.pack_into("<fHHf", header, 12, point_scale, data_start, 0, rate_hz)
    payload = rec.tobytes()
    payload += b"\x00" * (-len(payload) % BLOCK)
    Path(path).write_bytes(bytes(header) + params + payload)

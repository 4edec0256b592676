"""Reader for C3D, the biomechanics binary marker format (3-D point data only).

The file is parsed by the maintained `c3d` package (py-c3d), which reads all three processor
layouts (Intel, DEC, MIPS/SGI); around it this module keeps its own one-line BadInput messages
and resource limits, checked on the file's claims before the library reads any frame
(`parse_c3d` lists them). Any exception the library raises on a damaged file becomes a
BadInput. Points come back in metres (from POINT:UNITS, mm by default); an invalid sample is
NaN; analog samples are skipped. Why py-c3d and not ezc3d (it crashed on mutated files) is in
the README's measured figures.

    read_c3d("clip.c3d")  # -> PointTrajectories
"""

from __future__ import annotations

import io
import math
import warnings
from pathlib import Path

import numpy as np

from robotlib.common.errors import BadInput
from robotlib.motion.recording_files import MAX_SAMPLES, check_recording, read_bytes, unit_scale
from robotlib.motion.records import PointTrajectories

BLOCK = 512
KEY = 0x50
PROCESSORS = {84: "Intel", 85: "DEC", 86: "MIPS"}

def read_c3d(path: str | Path) -> PointTrajectories:
    """Read the 3-D points of a C3D file; positions in metres, NaN where invalid."""
    return parse_c3d(read_bytes(path), source=str(path))


def parse_c3d(data: bytes, source: str = "C3D") -> PointTrajectories:
    """Parse the bytes of a C3D file of any processor layout .

    Checked before the library reads a frame:

    - a regular file of at most `robotlib.motion.recording_files.MAX_FILE_BYTES`;
    - the 512-byte header (the 0x50 key, the parameter block inside the file) and a known processor
      type (84 Intel, 85 DEC, 86 MIPS);
    - at least one point, at most `MAX_POINTS`; frames x points at most `MAX_SAMPLES`, and frames /
      rate at most `MAX_DURATION_S`; the data section the header and parameters describe (frames x
      (4 x points + analog) words) must fit in the file, so the library's frame loop is bounded by
      the file's size;
    - a positive finite POINT:RATE and a non-zero finite POINT:SCALE.

    Any exception the library raises on a damaged file (struct.error, AssertionError, ValueError,
    IndexError, OverflowError, ... as fuzzing found) becomes a BadInput, and its warnings are kept
    off the console. Points are in POINT:UNITS (mm by default) and come back in metres; an invalid
    sample (negative residual, or non-finite coordinates) is NaN. Analog samples are skipped.
    """
    if len(data) < BLOCK or data[1] != KEY or data[0] < 2:
        raise BadInput(f"{source}: not a C3D file (no 0x50 key in a 512-byte header)")
    param_start = (data[0] - 1) * BLOCK
    if param_start + 4 > len(data):
        raise BadInput(f"{source}: truncated before the parameter section")
    processor = data[param_start + 3]
    if processor not in PROCESSORS:
        raise BadInput(f"{source}: unknown C3D processor type {processor} "
                       "(84 Intel, 85 DEC, 86 MIPS)")
    import c3d

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the library warns on the console; errors are ours
        try:
            reader = c3d.Reader(io.BytesIO(data))
            return _points(reader, len(data), source)
        except BadInput:
            raise
        except Exception as exc:  # the library on untrusted bytes: whatever it raises is damage
            raise BadInput(f"{source}: a damaged C3D file ({PROCESSORS[processor]} layout: "
                           f"{type(exc).__name__}: {exc})") from None


def _points(reader: object, n_bytes: int, source: str) -> PointTrajectories:
    r = reader  # a c3d.Reader; its attributes are read defensively (a damaged file)
    n_points = int(r.point_used)  # type: ignore[attr-defined]
    first, last = int(r.first_frame), int(r.last_frame)  # type: ignore[attr-defined]
    rate = float(r.point_rate)  # type: ignore[attr-defined]
    scale = float(r.point_scale)  # type: ignore[attr-defined]
    if n_points < 1:
        raise BadInput(f"{source}: the C3D file holds no 3-D points (POINT:USED is {n_points})")
    if not (math.isfinite(rate) and rate > 0):
        raise BadInput(f"{source}: the point rate must be positive, got {rate}")
    if not math.isfinite(scale) or scale == 0:
        raise BadInput(f"{source}: POINT:SCALE must be non-zero, got {scale}")
    if last < first:
        raise BadInput(f"{source}: the last frame {last} is before the first {first}")
    n_frames = last - first + 1
    check_recording(n_frames, n_points, n_frames / rate, source)
    word = 4 if scale < 0 else 2
    analog = max(int(r.analog_used), 0) * max(int(r.analog_per_frame), 0)  # type: ignore[attr-defined]
    start = (int(r.header.data_block) - 1) * BLOCK  # type: ignore[attr-defined]
    need = n_frames * (4 * n_points + analog) * word
    if start < BLOCK or start + need > n_bytes:
        raise BadInput(f"{source}: truncated: {n_frames} frames need {need} bytes from byte "
                       f"{start}, the file has {max(n_bytes - start, 0)}")
    units = "mm"
    if (p := r.get("POINT:UNITS")) is not None:  # type: ignore[attr-defined]
        units = p.string_value.strip() or "mm"
    to_m = unit_scale(units, source)
    labels = [str(s).strip() for s in r.point_labels][:n_points]  # type: ignore[attr-defined]
    labels += [""] * (n_points - len(labels))
    labels = [lab or f"POINT{i + 1}" for i, lab in enumerate(labels)]

    xyz = np.empty((n_frames, n_points, 3))
    k = 0
    for _, points, _ in r.read_frames(copy=False, analog_transform=False):  # type: ignore[attr-defined]
        if k == n_frames:
            break
        xyz[k] = points[:, :3]
        xyz[k][points[:, 3] < 0] = np.nan
        k += 1
    if k != n_frames:
        raise BadInput(f"{source}: truncated: {k} of {n_frames} frames could be read")
    xyz[~np.isfinite(xyz).all(axis=-1)] = np.nan
    xyz *= to_m
    times = np.arange(n_frames) / rate
    return PointTrajectories(times, tuple(labels), xyz, rate, source)


__all__ = ["MAX_SAMPLES", "PROCESSORS", "parse_c3d", "read_c3d"]

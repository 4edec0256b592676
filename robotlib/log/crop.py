"""Cropping a perception log to a time or frame range (the thesis cropped its logs by hand, §4.6).

Times are seconds from the log start (its first message); frames index the camera topic from 0.
Both ranges are half-open: ``[start, end)`` and ``A:B`` like a Python slice, where a frame range
keeps every message from frame A's log time up to (not including) frame B's. The crop is a new,
complete log with the original log times, the source's metadata plus ``cropped_from`` and
``crop``. It is written as ``OUT.partial`` beside the output and renamed into place only when
complete (robotlib.common.output_files), so a failed crop leaves nothing behind and an
earlier OUT as it was; it never overwrites its input, and never replaces a symlink, device or FIFO.
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass
from pathlib import Path

from robotlib.common.errors import BadInput
from robotlib.common.output_files import check_destination
from robotlib.log import topics
from robotlib.log.reader import LogReader
from robotlib.log.writer import LogWriter, partial_path


@dataclass(frozen=True)
class CropResult:
    path: Path
    n_messages: int
    n_frames: int
    start_ns: int  # absolute log times of the first and last message kept
    end_ns: int


def parse_frames(text: str) -> tuple[int, int | None]:
    """``"A:B"`` or ``"A:"`` -> (A, B or None), with 0 <= A < B."""
    a_text, sep, b_text = text.partition(":")
    try:
        a = int(a_text) if a_text.strip() else 0
        b = int(b_text) if b_text.strip() else None
    except ValueError:
        raise BadInput(f"a frame range is A:B with integers, got {text!r}") from None
    if not sep or a < 0 or (b is not None and b <= a):
        raise BadInput(f"a frame range is A:B with 0 <= A < B, got {text!r}")
    return a, b


def same_file(a: Path, b: Path) -> bool:
    if a.resolve() == b.resolve():
        return True
    try:
        return b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def crop_log(src: str | os.PathLike[str], dst: str | os.PathLike[str], *,
             start_s: float | None = None, end_s: float | None = None,
             frames: tuple[int, int | None] | None = None, overwrite: bool = False) -> CropResult:
    """Write the messages of ``src`` in the range to the new log ``dst``.

    Give either ``start_s``/``end_s`` (seconds from the log start; either may be None for an
    open end) or ``frames`` (A, B or None). An empty range is BadInput.
    """
    src, dst = Path(src), Path(dst)
    if frames is not None and (start_s is not None or end_s is not None):
        raise BadInput("crop by time or by frames, not both")
    if frames is None and start_s is None and end_s is None:
        raise BadInput("a crop needs --start/--end or --frames")
    if same_file(src, dst) or same_file(src, partial_path(dst)):
        raise BadInput(f"a crop never overwrites its input ({src})")
    check_destination(dst, "file", overwrite=overwrite)
    for t in (start_s, end_s):
        if t is not None and not math.isfinite(t):
            raise BadInput(f"crop times must be finite seconds, got {t}")
    with LogReader(src) as reader:
        info = reader.info
        if info.start_ns is None:
            raise BadInput(f"{src} has no messages to crop")
        lo: int | None
        hi: int | None
        if frames is not None:
            a, b = frames
            times = info.frame_times_ns
            if a >= len(times):
                raise BadInput(f"frame range {a}:{'' if b is None else b} is empty: "
                               f"{src} has {len(times)} frames")
            lo, hi = times[a], (times[b] if b is not None and b < len(times) else None)
            label = f"frames {a}:{'' if b is None else b}"
        else:
            if start_s is not None and end_s is not None and end_s <= start_s:
                raise BadInput(f"empty time range: --end {end_s} is not after --start {start_s}")
            lo = reader.relative_ns(start_s) if start_s is not None else None
            hi = reader.relative_ns(end_s) if end_s is not None else None
            label = f"time {start_s if start_s is not None else ''}:" \
                    f"{end_s if end_s is not None else ''} s"
        selected = reader.messages(start_ns=lo, end_ns=hi)
        first = next(selected, None)
        if first is None:
            raise BadInput(f"the crop range ({label}) holds no messages of {src} "
                           f"(duration {info.duration_s:.3f} s, {len(info.frame_times_ns)} "
                           "frames)")
        meta = dict(info.metadata)
        meta.update({"cropped_from": src.name, "crop": label})
        if info.recovery is not None:
            meta["source_recovered"] = info.recovery.describe()
        meta.pop("created_utc", None)
        n = n_frames = 0
        last = first.log_time_ns
        out = LogWriter(dst, metadata=meta, overwrite=overwrite)
        try:
            for m in itertools.chain([first], selected):
                out.write(m.topic, m.data, m.log_time_ns)
                n += 1
                n_frames += m.topic == topics.FRAME
                last = m.log_time_ns
            out.close()
        except BaseException:
            out.discard()  # a crop can be redone: nothing of a failed one is kept
            raise
    return CropResult(dst, n, n_frames, first.log_time_ns, last)

"""`recover_log`: a clean perception log from what a damaged or cut-off one still holds.

Every message the reader can read (robotlib.log.reader: every intact chunk, the damaged ones
stepped over) is written to a new, complete log with the original log times and metadata,
plus ``recovered_from`` (the source's file name) and ``recovery`` (what was lost, in one
line, or ``complete``). The output is written like every log (robotlib.log.writer): as
``OUT.partial`` until complete (under a fresh hidden name if the input is ``OUT.partial``
itself), never over the input, never over a symlink, device or FIFO.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from robotlib.common.errors import BadInput
from robotlib.common.output_files import check_destination, temporary_name
from robotlib.log.crop import same_file
from robotlib.log.losses import Recovery
from robotlib.log.reader import LogReader
from robotlib.log.writer import LogWriter, partial_path


@dataclass(frozen=True)
class RecoverResult:
    path: Path
    n_messages: int
    recovery: Recovery | None  # what the source lost; None if it was whole


def recover_log(src: str | os.PathLike[str], dst: str | os.PathLike[str], *,
                overwrite: bool = False) -> RecoverResult:
    """Copy every readable message of ``src`` to the new complete log ``dst``.

    ``src`` may be ``dst``'s own partial file (``recover OUT.partial OUT``, the command the
    writer names after a kill): the output is then staged under a fresh hidden name beside
    ``dst`` instead, and ``src`` is kept as it is.
    """
    src, dst = Path(src), Path(dst)
    if same_file(src, dst):
        raise BadInput(f"recover writes a new log, never over its input ({src})")
    check_destination(dst, "file", overwrite=overwrite)
    staging = temporary_name(dst, "recover") if same_file(src, partial_path(dst)) else None
    with LogReader(src) as reader:
        info = reader.info
        meta = dict(info.metadata)
        meta.pop("created_utc", None)
        meta["recovered_from"] = display_name(src.name)
        meta["recovery"] = "complete" if info.recovery is None else info.recovery.describe()
        out = LogWriter(dst, metadata=meta, overwrite=overwrite, staging=staging)
        n = 0
        try:
            for m in reader.messages():
                out.write(m.topic, m.data, m.log_time_ns)
                n += 1
            out.close()
        except BaseException:
            out.discard()
            raise
    return RecoverResult(dst, n, info.recovery)


def display_name(text: str | os.PathLike[str]) -> str:
    """A path as printable UTF-8 text: bytes that are not UTF-8 become ``\\xNN`` escapes."""
    raw = os.fsencode(text)
    return raw.decode("utf-8", "backslashreplace")

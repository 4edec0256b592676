"""Input files from untrusted paths: one `BadInput` per problem, never another exception.

`stat_path` is `os.stat` with the caller's messages for a missing and an unreachable path;
`read_regular` reads a regular file whose stat is known, refusing one larger than a limit
(before anything is allocated) or one that grew while it was read. Used by the motion readers
(robotlib.motion._io), the artefact reader (vision.artefact_io) and the output checks
(vision.outputs).
"""

from __future__ import annotations

import os
from pathlib import Path

from vision.errors import BadInput


def stat_path(p: Path, missing: str, unreachable: str) -> os.stat_result:
    """``os.stat(p)``: BadInput(``missing``) if nothing is there, BadInput(``unreachable``
    followed by the system's reason in brackets) on any other OSError."""
    try:
        return os.stat(p)
    except FileNotFoundError:
        raise BadInput(missing) from None
    except OSError as exc:
        raise BadInput(f"{unreachable} ({exc.strerror})") from None


def read_regular(p: Path, st: os.stat_result, what: str, max_bytes: int) -> bytes:
    """The bytes of the regular file ``p`` (``st`` its stat) of at most ``max_bytes``;
    BadInput, naming the file as a ``what``, if it is larger, unreadable or grew meanwhile."""
    if st.st_size > max_bytes:
        raise BadInput(f"{p}: {st.st_size} bytes is too large for a {what} "
                       f"(limit {max_bytes})")
    try:
        with open(p, "rb") as fh:
            data = fh.read(st.st_size + 1)  # read(n) allocates n bytes: the stat size
    except OSError as exc:
        raise BadInput(f"{p}: cannot read the {what} ({exc.strerror})") from None
    if len(data) > st.st_size:
        raise BadInput(f"{p}: the {what} grew while it was read")
    return data


__all__ = ["read_regular", "stat_path"]

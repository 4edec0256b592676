"""Input files from untrusted paths: one `BadInput` per problem, never another exception.

`stat_path` is `os.stat` with the caller's messages for a missing and an unreachable path;
`check_input_file` is the check of every input file a command names (a regular file, or one
line that says what is there instead: a folder, a FIFO, nothing, no permission);
`read_regular` reads a regular file whose stat is known, refusing one larger than a limit
(before anything is allocated) or one that grew while it was read. Used by the motion readers
(robotlib.motion.recording_files), the artefact reader (vision.artefact_io) and the output checks
(robotlib.common.output_files).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from robotlib.common.errors import BadInput


def stat_path(p: Path, missing: str, unreachable: str) -> os.stat_result:
    """``os.stat(p)``: BadInput(``missing``) if nothing is there, BadInput(``unreachable``
    followed by the system's reason in brackets) on any other OSError."""
    try:
        return os.stat(p)
    except FileNotFoundError:
        raise BadInput(missing) from None
    except OSError as exc:
        raise BadInput(f"{unreachable} ({exc.strerror})") from None


_KINDS = {
    stat.S_IFDIR: "a directory",
    stat.S_IFLNK: "a symbolic link",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFSOCK: "a socket",
}


def describe_kind(mode: int) -> str:
    """What a file of this ``st_mode`` is, for a message: "a directory", "a FIFO (named
    pipe)", ... ("a regular file" for one)."""
    return "a regular file" if stat.S_ISREG(mode) else _KINDS.get(
        stat.S_IFMT(mode), "not a regular file")


def check_input_file(path: str | os.PathLike[str], what: str) -> os.stat_result:
    """The stat of the input file ``path`` (a ``what``, e.g. "--motion"), if it is a regular
    file this user may read; BadInput in one line otherwise: "no such file", "is a
    directory", "is a FIFO (named pipe), not a regular file", "permission denied". Nothing is
    opened (a FIFO would block)."""
    p = Path(path)
    st = stat_path(p, f"{what} {p}: no such file", f"{what} {p}: cannot reach it")
    if stat.S_ISDIR(st.st_mode):
        raise BadInput(f"{what} {p} is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise BadInput(f"{what} {p} is {describe_kind(st.st_mode)}, not a regular file")
    if not os.access(p, os.R_OK):
        raise BadInput(f"{what} {p}: permission denied")
    return st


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


__all__ = ["check_input_file", "describe_kind", "read_regular", "stat_path"]

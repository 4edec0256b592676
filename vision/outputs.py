"""Outputs that never destroy anything: the primitives every command writes its results with.

DESIGN.md §10: "outputs are moved into place only when complete, so a failed run never destroys
an earlier result". Three rules, one function or context manager each:

1. **Only regular files and directories are replaced.** `check_destination` refuses (BadInput,
   one line) a destination that is a symbolic link, a device node, a FIFO or a socket, and one
   of the wrong kind (a folder where a file is wanted, or the other way round). Nothing is ever
   written *through* such a path: a FIFO is not opened, a symlink is not followed.
2. **A file appears whole or not at all.** `staged_file` (a path to hand to any writer) and
   `atomic_write` (an open binary file) create a temporary file beside the destination
   (``.NAME.tmp-PID-RANDOM``, same folder so the rename is atomic), and move it into place with
   one rename only when the with-block succeeds. On an error, or a kill, the previous file is
   untouched; the temporary file is removed (after a kill it stays, as a dot-file).
3. **A folder of results is swapped in only on success.** `staged_dir` yields a new temporary
   folder beside the destination; the job writes everything there. On success the folder is
   renamed into place (a previous folder, with ``overwrite``, is renamed aside first and
   deleted after the swap). On an error the staging folder is deleted: the previous results
   are as they were, and no empty folder is left behind.

Without ``overwrite`` an existing destination is refused before any work is done (check early
with `check_destination(path, overwrite=False)`), and again at the final move, without
replacing it, if it appeared meanwhile.

API
---
``check_destination(path, kind="file" | "dir", *, overwrite=True) -> Path``
    The checks of rule 1 (and, with ``overwrite=False``, "exists"); also that the parent folder
    exists and is a folder. Returns the path. Call it for every output before reading inputs.
``staged_file(path, *, overwrite=False, fsync=False) -> ContextManager[Path]``
    A temporary path beside ``path``; committed on success (see rule 2).
``atomic_write(path, *, overwrite=False, fsync=False) -> ContextManager[BinaryIO]``
    `staged_file` with the file opened for binary writing.
``commit_file(tmp, path, *, overwrite=False) -> Path``
    The final move of a finished temporary file (used by the two above and by `LogWriter`).
``staged_dir(path, *, overwrite=False) -> ContextManager[Path]``
    A temporary folder beside ``path``; swapped in on success (see rule 3).

>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> with atomic_write(folder / "a.txt") as fh:
...     _ = fh.write(b"done")
>>> (folder / "a.txt").read_bytes()
b'done'
>>> with staged_dir(folder / "run") as run:
...     _ = (run / "metrics.json").write_text("{}")
>>> sorted(p.name for p in folder.iterdir())
['a.txt', 'run']

It lives in `vision`, the lowest layer (DESIGN.md §2), like `vision.errors`, so that every
package can use it (vision's colour-table file too).

Limits: a kill between the two renames of a folder swap leaves the old results under
``.NAME.old-PID`` beside the destination (nothing is lost, but the destination is missing
until it is renamed back). Files are fsynced only with ``fsync=True`` (a crash of the process
never leaves a partial file in place; a power cut may, without it).
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO, Literal

from vision.errors import BadInput
from vision.files import stat_path

Kind = Literal["file", "dir"]

_KINDS = {
    stat.S_IFLNK: "a symbolic link",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFSOCK: "a socket",
}


def _describe(mode: int) -> str:
    return _KINDS.get(stat.S_IFMT(mode), "not a regular file or folder")


def check_destination(path: str | os.PathLike[str], kind: Kind = "file", *,
                      overwrite: bool = True) -> Path:
    """Refuse an output path that must not be replaced or written through (BadInput).

    Refused: a symbolic link, a device node, a FIFO or a socket at ``path``; a folder where a
    file is wanted (``kind="file"``) or a file where a folder is wanted (``kind="dir"``); an
    existing destination when ``overwrite`` is False; a parent that is missing or not a
    folder. Nothing is created.
    """
    p = Path(path)
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise BadInput(f"{p}: cannot check the output path ({exc.strerror})") from None
    if st is not None:
        mode = st.st_mode
        if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
            raise BadInput(f"{p} is {_describe(mode)}; refusing to replace or write through it")
        if kind == "file" and stat.S_ISDIR(mode):
            raise BadInput(f"{p} is a folder; the output is a file")
        if kind == "dir" and not stat.S_ISDIR(mode):
            raise BadInput(f"{p} is a file; the output is a folder")
        if not overwrite:
            raise BadInput(f"{p} exists; refusing to overwrite it")
    parent = p.parent
    pst = stat_path(parent, f"{p}: the folder {parent} does not exist",
                    f"{p}: cannot reach the folder {parent}")
    if not stat.S_ISDIR(pst.st_mode):
        raise BadInput(f"{p}: {parent} is not a folder")
    return p


def temporary_name(path: Path, tag: str = "tmp") -> Path:
    """A fresh hidden name beside ``path``: ``.NAME.TAG-PID-RANDOM``."""
    return path.with_name(f".{path.name}.{tag}-{os.getpid()}-{secrets.token_hex(4)}")


def commit_file(tmp: str | os.PathLike[str], path: str | os.PathLike[str], *,
                overwrite: bool = False) -> Path:
    """Move the finished file ``tmp`` to ``path`` in one rename (same folder).

    The destination is checked again first (rule 1). Without ``overwrite`` an existing
    destination is never replaced, even one that appeared while the job ran: the move is a
    hard link that fails if the name is taken (then ``tmp`` is left as it is and BadInput is
    raised).
    """
    tmp, dst = Path(tmp), Path(path)
    check_destination(dst, "file")  # the kind; an existing file is refused by the link below
    if overwrite:
        os.replace(tmp, dst)
        return dst
    try:
        os.link(tmp, dst)
    except FileExistsError:
        raise BadInput(f"{dst} appeared while it was being written; refusing to overwrite "
                       "it") from None
    except OSError:  # a file system without hard links: check, then rename
        if os.path.lexists(dst):
            raise BadInput(f"{dst} exists; refusing to overwrite it") from None
        os.rename(tmp, dst)
        return dst
    os.unlink(tmp)
    return dst


def _new_file(path: Path) -> int:
    """Create ``path`` exclusively with the usual permissions (0666 less the umask)."""
    return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0),
                   0o666)


@contextlib.contextmanager
def staged_file(path: str | os.PathLike[str], *, overwrite: bool = False,
                fsync: bool = False) -> Iterator[Path]:
    """A temporary path beside ``path`` for any writer; moved into place on success.

    The yielded path exists (empty) so that no one else takes the name; the writer may replace
    it. On an exception it is removed and ``path`` is untouched.
    """
    dst = check_destination(path, "file", overwrite=overwrite)
    tmp = temporary_name(dst)
    os.close(_new_file(tmp))
    try:
        yield tmp
        if fsync:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        commit_file(tmp, dst, overwrite=overwrite)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], *, overwrite: bool = False,
                 fsync: bool = False) -> Iterator[BinaryIO]:
    """An open binary file beside ``path``; moved into place when the block succeeds."""
    with staged_file(path, overwrite=overwrite) as tmp, open(tmp, "wb") as fh:
        yield fh
        fh.flush()
        if fsync:
            os.fsync(fh.fileno())


@contextlib.contextmanager
def staged_dir(path: str | os.PathLike[str], *, overwrite: bool = False) -> Iterator[Path]:
    """A new temporary folder beside ``path``; swapped in for ``path`` on success.

    On success: without ``overwrite`` the staging folder is renamed to ``path`` (refused if
    ``path`` appeared meanwhile); with it, a previous folder at ``path`` is renamed aside,
    the staging folder renamed into place and the previous one deleted. On an exception the
    staging folder is deleted and ``path`` is untouched.
    """
    dst = check_destination(path, "dir", overwrite=overwrite)
    tmp = temporary_name(dst)
    tmp.mkdir()
    try:
        yield tmp
        check_destination(dst, "dir", overwrite=overwrite)
        old = temporary_name(dst, "old")
        moved_aside = False
        if os.path.lexists(dst):
            os.rename(dst, old)
            moved_aside = True
        try:
            os.rename(tmp, dst)
        except OSError:
            if moved_aside:
                os.rename(old, dst)
            raise
        if moved_aside:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        if os.path.lexists(tmp):
            shutil.rmtree(tmp, ignore_errors=True)


__all__ = ["atomic_write", "check_destination", "commit_file", "staged_dir", "staged_file",
           "temporary_name"]

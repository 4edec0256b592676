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

4. **An existing output folder is never emptied.** A command that writes a folder names its
   outputs (``names``: file names or glob patterns, e.g. ``metrics.json``, ``trial*.png``).
   `check_output_folder` refuses, before any work, a folder that already holds one of them
   (a previous run's files) unless ``force``, and even with ``force`` one that is an input of
   the run (``inputs``, e.g. the log a replay reads); a folder that is read-only (no write
   bit in its mode, or not writable by this user) is refused too, root or not. `staged_outputs`
   then yields a hidden staging folder *inside* the output folder (``.staged-PID-RANDOM``, so
   the moves are renames on one file system); on success every file in it is moved into place
   with one rename each, replacing only a file of the same name; every other file in the
   folder is left alone. A folder that does not exist yet is staged beside it and renamed into
   place whole (rule 3). On an error the staging folder is removed; one left by a run that
   was killed (its process id no longer alive) is removed by the next run into that folder.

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
``check_output_folder(path, names, *, force=False, inputs=()) -> Path``
    The up-front check of a command's output folder (rule 4).
``staged_outputs(path, names, *, force=False, inputs=()) -> ContextManager[Staging]``
    A staging folder for a command's outputs, moved into ``path`` one file at a time (rule 4).
``write_image(path, bgr, *, overwrite=False)``
    An image file encoded in memory (`cv2.imencode`) and written with `atomic_write`: OpenCV
    never sees the path, which may hold bytes that are not UTF-8.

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

It lives in the base layer `robotlib.common`, like the errors, so that every package can use
it (vision's colour-table file too).

Limits: a kill between the two renames of a folder swap leaves the old results under
``.NAME.old-PID`` beside the destination (nothing is lost, but the destination is missing
until it is renamed back). Files are fsynced only with ``fsync=True`` (a crash of the process
never leaves a partial file in place; a power cut may, without it).
"""

from __future__ import annotations

import contextlib
import fnmatch
import os
import secrets
import shutil
import stat
from collections.abc import Collection, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO, Literal

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.common.input_files import stat_path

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


# --- rule 4: a command's output folder ---------------------------------------------------------

#: The staging folder's prefix inside an existing output folder (hidden, like every temporary).
STAGING_PREFIX = ".staged-"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # someone else's process: alive
        return True
    return True


def remove_dead_staging(folder: Path, prefix: str) -> list[str]:
    """Remove the staging folders ``PREFIXPID-RANDOM`` in ``folder`` whose process is gone (a
    run that was killed); a live run's are left alone. Returns the names removed."""
    removed: list[str] = []
    try:
        entries = os.listdir(folder)
    except OSError:
        return removed
    for name in entries:
        if not name.startswith(prefix):
            continue
        pid_text = name[len(prefix):].split("-", 1)[0]
        if pid_text.isdigit() and not _pid_alive(int(pid_text)):
            shutil.rmtree(folder / name, ignore_errors=True)
            removed.append(name)
    return removed


def _matches(name: str, names: Collection[str]) -> bool:
    return any(fnmatch.fnmatchcase(name, n) for n in names)


def previous_outputs(path: str | os.PathLike[str], names: Collection[str]) -> list[str]:
    """The entries of the folder ``path`` that are outputs of a command with these ``names``
    (file names or glob patterns), sorted; empty if the folder does not exist."""
    try:
        entries = os.listdir(path)
    except (FileNotFoundError, NotADirectoryError):
        return []
    except OSError as exc:
        raise BadInput(f"{path}: cannot list the output folder ({exc.strerror})") from None
    return sorted(e for e in entries if _matches(e, names))


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _read_only(path: Path, st: os.stat_result) -> bool:
    """No write bit at all in the folder's mode (refused for root too, who could write), or
    not writable and searchable by this user."""
    return not st.st_mode & 0o222 or not os.access(path, os.W_OK | os.X_OK)


def check_output_folder(path: str | os.PathLike[str], names: Collection[str], *,
                        force: bool = False, inputs: Iterable[str | os.PathLike[str]] = (),
                        what: str = "--out",
                        remedy: str = "give --force to replace them (no other file is touched)"
                        ) -> Path:
    """Check a command's output folder before any work (rule 4); BadInput, one line, if it
    must not be written (``remedy``: what the message offers for a previous run's files).
    Missing parent folders are fine (they are made when the outputs are moved into place) if
    the nearest existing one is a folder. Returns the path."""
    p = Path(path)
    if not os.path.lexists(p.parent) and p.parent != p:
        ancestor = p.parent
        while not os.path.lexists(ancestor) and ancestor.parent != ancestor:
            ancestor = ancestor.parent
        if ancestor.is_symlink() or not ancestor.is_dir():
            raise BadInput(f"{what} {p}: {ancestor} is not a folder")
        return p
    try:
        check_destination(p, "dir")
    except BadInput as exc:
        raise BadInput(f"{what} {exc}") from None
    try:
        st = os.stat(p)
    except FileNotFoundError:
        return p
    except OSError as exc:
        raise BadInput(f"{what} {p}: cannot reach the folder ({exc.strerror})") from None
    if _read_only(p, st):
        raise BadInput(f"{what} {p}: the folder is read-only (mode {stat.S_IMODE(st.st_mode):o})")
    previous = previous_outputs(p, names)
    for name in previous:
        for source in inputs:
            if _same_file(Path(source), p / name):
                raise BadInput(f"{what} {p}: {name} is this run's input; refusing to replace "
                               "it, even with --force")
    if previous and not force:
        listed = ", ".join(previous[:4]) + (", ..." if len(previous) > 4 else "")
        raise BadInput(f"{what} {p} holds a previous run's files ({listed}); {remedy}")
    return p


@dataclass
class Staging:
    """Where a command writes its outputs (``path``), and, after the block, what was moved
    into the output folder (``written``: names, sorted)."""

    path: Path
    written: list[str] = field(default_factory=list)


def _move_in(src: Path, dst: Path, force: bool, inputs: list[Path]) -> None:
    """One staged entry into place: a file by one rename, a folder by its entries."""
    if os.path.lexists(dst):
        if any(_same_file(i, dst) for i in inputs):
            raise BadInput(f"{dst} is this run's input; refusing to replace it")
        if not force and not src.is_dir():
            raise BadInput(f"{dst} appeared while the job ran; refusing to replace it")
    if src.is_dir() and not src.is_symlink():
        if not os.path.lexists(dst):
            check_destination(dst, "dir")
            os.rename(src, dst)
            return
        check_destination(dst, "dir")
        for entry in sorted(os.listdir(src)):
            _move_in(src / entry, dst / entry, force, inputs)
        return
    check_destination(dst, "file")
    os.replace(src, dst)


@contextlib.contextmanager
def staged_outputs(path: str | os.PathLike[str], names: Collection[str], *,
                   force: bool = False, inputs: Iterable[str | os.PathLike[str]] = (),
                   what: str = "--out") -> Iterator[Staging]:
    """A staging folder for a command's outputs; moved into the folder ``path`` on success,
    one entry at a time, leaving every other file there alone (rule 4). The checks of
    `check_output_folder` are made again first."""
    sources = [Path(i) for i in inputs]
    dst = check_output_folder(path, names, force=force, inputs=sources, what=what)
    if not os.path.lexists(dst):
        dst.parent.mkdir(parents=True, exist_ok=True)
        remove_dead_staging(dst.parent, f".{dst.name}.tmp-")
        with staged_dir(dst) as tmp:
            staging = Staging(tmp)
            yield staging
            staging.written = sorted(os.listdir(tmp))
        return
    remove_dead_staging(dst, STAGING_PREFIX)
    tmp = dst / f"{STAGING_PREFIX}{os.getpid()}-{secrets.token_hex(4)}"
    try:
        tmp.mkdir()
    except OSError as exc:
        raise BadInput(f"{what} {dst}: cannot write in the folder ({exc.strerror})") from None
    try:
        staging = Staging(tmp)
        yield staging
        check_output_folder(dst, names, force=True, inputs=sources, what=what)
        entries = sorted(os.listdir(tmp))
        for name in entries:
            _move_in(tmp / name, dst / name, force, sources)
        staging.written = entries
    finally:
        if os.path.lexists(tmp):
            shutil.rmtree(tmp, ignore_errors=True)


def write_image(path: str | os.PathLike[str], image: NDArray[Any], *,
                overwrite: bool = False) -> Path:
    """Write an image (BGR or grey, uint8) to ``path``, its format by the suffix, encoded in
    memory: OpenCV's own file writing is handed the path as UTF-8 and fails, or crashes the
    process, on a name that is not."""
    import cv2

    p = Path(path)
    ok, buf = cv2.imencode(p.suffix or ".png", np.ascontiguousarray(image))
    if not ok:
        raise BadInput(f"{p}: cannot encode the image as {p.suffix or '.png'}")
    with atomic_write(p, overwrite=overwrite) as fh:
        fh.write(buf.tobytes())
    return p


__all__ = ["STAGING_PREFIX", "Staging", "atomic_write", "check_destination",
           "check_output_folder", "commit_file", "previous_outputs", "remove_dead_staging",
           "staged_dir", "staged_file", "staged_outputs", "temporary_name", "write_image"]

"""Outputs that never destroy anything: the primitives every command writes its results with.

DESIGN.md §10: outputs are moved into place only when complete. Four rules, one function each:
(1) only regular files and folders are replaced, never written through (`check_destination`);
(2) a file appears whole or not at all (`staged_file`, `atomic_write`, `commit_file`); (3) a
folder of results is swapped in only on success (`staged_dir`); (4) an existing output folder
is never emptied: a run replaces only its own files (`check_output_folder`, `staged_outputs`).
Without ``overwrite`` an existing destination is refused before any work and again at the final
move. `write_image` encodes in memory, so a path need not be UTF-8. It is the base layer
(`robotlib.common`): every package may use it, vision too.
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

    The temporary path is ``.NAME.tmp-PID-RANDOM`` in the same folder, so that the move is one
    atomic rename; it exists (empty) so that no one else takes the name, and the writer may
    replace it. On an exception it is removed and ``path`` is untouched (after a kill it stays,
    as a dot-file). The file is fsynced only with ``fsync``: a crash of the process never leaves
    a partial file in place, a power cut may without it.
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
    """An open binary file beside ``path``; moved into place when the block succeeds.

    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_write(folder / "a.txt") as fh:
    ...     _ = fh.write(b"done")
    >>> (folder / "a.txt").read_bytes()
    b'done'
    """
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
    staging folder is deleted and ``path`` is untouched, and no empty folder is left behind.
    A kill between the two renames of a swap leaves the old results under ``.NAME.old-PID``
    beside ``path`` (nothing is lost, but ``path`` is missing until it is renamed back).

    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with staged_dir(folder / "run") as run:
    ...     _ = (run / "metrics.json").write_text("{}")
    >>> sorted(p.name for p in folder.iterdir())
    ['run']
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

    Refused: a folder that holds one of the command's outputs (``names``: file names or glob
    patterns, e.g. ``metrics.json``, ``trial*.png``) unless ``force``; even with ``force``, one
    whose output would replace an input of the run (``inputs``, e.g. the log a replay reads);
    a read-only folder (no write bit in its mode, or not writable by this user), root or not.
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
    `check_output_folder` are made again first.

    The staging folder is hidden inside ``path`` (``.staged-PID-RANDOM``: the moves are renames
    on one file system), and each file replaces only a file of its name. A folder that does not
    exist yet is staged beside it and renamed into place whole (`staged_dir`). On an error the
    staging folder is removed; one left by a killed run (its process gone) is removed by the
    next run into that folder."""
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

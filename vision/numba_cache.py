"""Where numba caches the compiled vision kernels, for a user who cannot write the package.

The kernels of `vision.lookup`, `vision.perspective` and `vision.depth_branch` are compiled
with ``cache=True`` so that a run loads them in milliseconds instead of compiling them for
seconds. numba writes that cache beside the sources or in the user's cache folder, and raises at
import when neither can be written (every command, even ``--help``, would fail).
`choose_cache_dir` picks a folder that can be written, or none; `CACHE` is the decision, made
once when this module is imported (before any kernel is decorated); the kernels pass it as
``njit(cache=CACHE)``.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path

#: The folder below a user's cache folder where the kernels are cached.
APP_DIR = Path("monocular-imitation") / "numba"


def writable_folder(path: Path) -> bool:
    """Whether a file can be made in the folder ``path`` (created if needed): the test numba
    itself makes (a real file, so that it holds for root and read-only file systems too)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError:
        return False
    return True


def choose_cache_dir(package_dir: Path, env: Mapping[str, str], *,
                     writable: Callable[[Path], bool] = writable_folder,
                     home: Path | None = None, tmp: Path | None = None,
                     uid: int | None = None) -> tuple[bool, Path | None]:
    """(cache at all, the folder to point numba's ``CACHE_DIR`` at or None for numba's own
    choice), by the rules below. ``home``, ``tmp`` and ``uid`` default to
    this process's.

    `choose_cache_dir` decides, in this order:

    1. ``NUMBA_CACHE_DIR`` set: the user's choice, numba reads it (nothing to do); 2. the package
    folder writable: numba's own cache beside the sources (nothing to do); 3. the first of
    ``$XDG_CACHE_HOME/monocular-imitation/numba``, ``~/.cache/monocular-imitation/numba`` and
    ``TMPDIR/monocular-imitation-numba-UID`` that can be created and written: numba's ``CACHE_DIR``
    is set to it (`numba.config`, the setting behind ``NUMBA_CACHE_DIR``); 4. none: the kernels are
    compiled on every run, not cached (`CACHE` is False).
    """
    if env.get("NUMBA_CACHE_DIR"):
        return True, None
    if writable(package_dir / "__pycache__"):
        return True, None
    candidates = []
    if env.get("XDG_CACHE_HOME"):
        candidates.append(Path(env["XDG_CACHE_HOME"]) / APP_DIR)
    home = home if home is not None else Path(os.path.expanduser("~"))
    candidates.append(home / ".cache" / APP_DIR)
    tmp = tmp if tmp is not None else Path(tempfile.gettempdir())
    uid = uid if uid is not None else (os.getuid() if hasattr(os, "getuid") else 0)
    candidates.append(tmp / f"monocular-imitation-numba-{uid}")
    for folder in candidates:
        if writable(folder):
            return True, folder
    return False, None


def configure() -> bool:
    """Apply `choose_cache_dir` for this package to numba's configuration; whether to cache."""
    from numba.core import config

    cache, folder = choose_cache_dir(Path(__file__).resolve().parent, os.environ)
    if folder is not None:
        config.CACHE_DIR = str(folder)  # type: ignore[attr-defined]  # set by numba at import
    return cache


#: Whether the kernels are cached (`choose_cache_dir`).
CACHE = configure()

__all__ = ["APP_DIR", "CACHE", "choose_cache_dir", "configure", "writable_folder"]

"""The default trained artefacts (colour table, inverse models), kept as package data, and
their loaders, with a clear message when one is missing.

They are rebuilt from a seed by `make models` (`robotlib train all`); each file carries its
metadata (seed, provenance, training figures).

A process loads each file once: the loaders keep what they read, keyed by the file's resolved
path, modification time and size, so a process that runs many jobs (a `robotlib evaluate`
worker) reads an artefact on its first job only, and a file rebuilt in the meantime is read
again. What they return is shared: treat it as read-only.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from robotlib.common.errors import BadInput
from robotlib.inverse import nets_file
from vision import table_file
from vision.colour_table import ColourTable

if TYPE_CHECKING:
    from robotlib.inverse.nets import InverseModels
    from robotlib.robots import Arm

MODELS_DIR = Path(__file__).resolve().parent
DEFAULT_COLOUR_TABLE = MODELS_DIR / "colour-table-default.npz"


def inverse_model_path(robot: str, arm: str = "right", workspace: str = "drawing") -> Path:
    """The default inverse models of a robot's arm, by canonical robot name; ``workspace`` is
    "drawing" (the thesis's, for the scripted figures) or "wide" (for recorded motion)."""
    suffix = "" if workspace == "drawing" else f"-{workspace}"
    return MODELS_DIR / f"inverse-{robot}-{arm}{suffix}.npz"


T = TypeVar("T")
_LOADED: dict[tuple[str, Path], tuple[tuple[int, int], Any]] = {}
_LOADS: dict[str, int] = {}  # file -> times read from disk by this process
_LOCK = threading.Lock()


def _cached(kind: str, path: Path, load: Callable[[Path], T]) -> T:
    """``load(path)``, or what it returned for the same file unchanged since (see the module
    doc)."""
    path = path.resolve()
    st = path.stat()
    stamp = (st.st_mtime_ns, st.st_size)
    with _LOCK:
        hit = _LOADED.get((kind, path))
        if hit is not None and hit[0] == stamp:
            value: T = hit[1]
            return value
        value = load(path)
        _LOADED[(kind, path)] = (stamp, value)
        _LOADS[str(path)] = _LOADS.get(str(path), 0) + 1
        return value


def load_counts() -> dict[str, int]:
    """How many times this process read each artefact file from disk (once, unless it changed)."""
    with _LOCK:
        return dict(_LOADS)


def load_colour_table(path: Path | None = None) -> ColourTable:
    path = DEFAULT_COLOUR_TABLE if path is None else Path(path)
    if not path.is_file():
        raise BadInput(f"colour table {path} not found: build the default one with `make models`"
                       " (robotlib train colour-table)")
    return _cached("colour table", path, table_file.load)


def load_inverse_models(path: Path | None, arm: Arm, workspace: str = "drawing"
                        ) -> InverseModels:
    """The given model file, or the default one of the arm for the workspace."""
    if path is None:
        path = inverse_model_path(arm.robot.name, arm.name, workspace)
    path = Path(path)
    if not path.is_file():
        raise BadInput(f"inverse models {path} not found: build the default ones with "
                       f"`make models` (robotlib train inverse --workspace {workspace})")
    return _cached("inverse models", path, nets_file.load)

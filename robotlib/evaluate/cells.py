"""One cell of an evaluation = one run of the main job (`robotlib.pipeline.job.imitate`), in
the calling process: a Dask worker, or the caller itself in tests.

`run_cell` never raises for a cell that fails: bad input (an unreadable motion file, a
demonstration with too few perceived frames, a permission: `robotlib.common.errors.exit_code`) is
status ``bad-input``, anything else status ``error``, each with its reason in one line. It
writes the run's files to a temporary folder and returns them as bytes with the record, so the
workers need no file system in common with the caller, and the caller writes them
(`robotlib.evaluate.results.store`). The trained artefacts come through `robotlib.models`,
which keeps what it loaded: a worker reads each one on its first cell only.
"""

from __future__ import annotations

import os
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

from robotlib.common.errors import EXIT_BAD_INPUT, ImitationError, exit_code
from robotlib.evaluate.grid import Cell

#: The Dask event topic on which a worker says it starts a cell (how tries are counted).
START_TOPIC = "robotlib-evaluate-start"
STATUSES = ("ok", "bad-input", "error")
MAX_ERROR_CHARS = 300


def one_line(exc: BaseException) -> str:
    """An error's message in one line; for an unexpected exception, its type and where it was
    raised (file:line), never a traceback."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if not isinstance(exc, ImitationError):
        frames = traceback.extract_tb(exc.__traceback__)
        where = ""
        if frames:
            f = frames[-1]
            where = f" (at {Path(f.filename).name}:{f.lineno})"
        text = f"{type(exc).__name__}: {text}{where}"
    return text if len(text) <= MAX_ERROR_CHARS else text[: MAX_ERROR_CHARS - 3] + "..."


def _announce_start() -> str | None:
    """Tell the scheduler that this worker starts the current task (its key) and return the
    worker's address; None outside a Dask worker."""
    try:
        from distributed import get_worker

        worker = get_worker()
    except (ImportError, ValueError):
        return None
    key = worker.get_current_task()
    worker.log_event(START_TOPIC, {"key": str(key), "worker": worker.address})
    return str(worker.address)


def run_cell(params: dict[str, Any]) -> dict[str, Any]:
    """Run one cell (``params``: `Cell.to_json`) -> ``{"record": ..., "files": {name: bytes}}``.

    The record holds the cell's ``params``, its ``status`` (ok, bad-input, error), ``error``
    (one line, or None), ``seconds`` (wall), ``worker``, ``pid`` and ``artefact_loads`` (how
    many times this process has read each trained artefact: once, on its first cell). The
    files are what the run wrote (metrics.json, drawing.png, joints.png, perception.mcap if
    the cell keeps its log); none for a cell that failed.
    """
    from robotlib.models import load_counts
    from robotlib.pipeline.job import imitate

    worker = _announce_start()
    t0 = time.perf_counter()
    status, error = "ok", None
    files: dict[str, bytes] = {}
    try:
        cell = Cell.from_json(params)
        with tempfile.TemporaryDirectory(prefix="robotlib-cell-") as tmp:
            imitate(cell.config(), Path(tmp), write_log=cell.write_log)
            files = {p.name: p.read_bytes() for p in sorted(Path(tmp).iterdir()) if p.is_file()}
    except Exception as exc:  # noqa: BLE001 - a cell's failure is recorded, never raised
        # bad input (a permission too) as a command would exit 2 on it:
        # robotlib.common.errors.exit_code
        status = "bad-input" if exit_code(exc) == EXIT_BAD_INPUT else "error"
        error = one_line(exc)
    record = {"params": params, "status": status, "error": error,
              "seconds": time.perf_counter() - t0, "worker": worker, "pid": os.getpid(),
              "artefact_loads": load_counts()}
    return {"record": record, "files": files}

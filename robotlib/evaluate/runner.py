"""`evaluate`: run a grid's cells on Dask (`dask.distributed`) and collect their results.

On a local cluster of ``workers`` processes (the machine's cores by default) or an existing
cluster by its scheduler's address (``tcp://HOST:PORT``); the same function
(`robotlib.evaluate.cells.run_cell`) is submitted either way. Nothing is lost: each cell's
result is stored as it arrives, a failed cell is recorded with its one-line reason, ``resume``
continues a killed run, a worker that dies hands its cell to another (``tries`` counts the
starts). `evaluate`'s docstring has the rules in full.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import logging
import os
import signal
import sys
import time
import uuid
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TextIO

from distributed import WorkerPlugin

from robotlib.common.errors import BadInput, RuntimeFailure
from robotlib.common.output_files import check_output_folder, staged_outputs
from robotlib.evaluate import grid_plots, summary
from robotlib.evaluate.cells import START_TOPIC, one_line, run_cell
from robotlib.evaluate.grid import Cell, Grid
from robotlib.evaluate.labels import Labels, of_cell
from robotlib.evaluate.progress import Progress
from robotlib.evaluate.results import (
    CELLS,
    RECORD,
    RESULTS,
    clean_partial,
    load_metrics,
    load_record,
    row,
    store,
    write_atomically,
    write_csv,
)

GRID_FILE = "grid.json"
SUMMARY_FILE = "summary.json"
LOCK_FILE = ".lock"
#: A cell that finished this way is not run again by --resume.
FINISHED = ("ok", "bad-input")
#: What an evaluation writes to its folder (a previous run's, without --resume or --force, is
#: refused: `robotlib.common.output_files.check_output_folder`).
OUTPUTS = (GRID_FILE, RESULTS, SUMMARY_FILE, CELLS, *grid_plots.PLOTS)
DEFAULT_DASHBOARD = ":8787"


@dataclass(frozen=True)
class Outcome:
    """What an evaluation did."""

    cells: int
    skipped: int  # finished before (--resume)
    ran: int
    ok: int  # over the whole grid
    failed: int
    retried: int  # cells of this run started more than once
    seconds: float  # wall time of this run
    startup_seconds: float  # the cluster started or reached, its workers warmed up
    run_seconds: float  # from the first cell submitted to the last result (0 if none ran)
    summary: dict[str, Any]
    written: tuple[str, ...]


def workers_default() -> int:
    """The machine's cores (those this process may use)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def _lock(out: Path) -> Iterator[None]:
    """One evaluation at a time per folder (the lock goes with the process, even killed)."""
    fd = os.open(out / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise BadInput(f"--out {out} is in use by another evaluation") from None
        yield
    finally:
        os.close(fd)


def _warm_up() -> float:
    """Run once on each worker before the first cell: import the main job (seconds taken),
    which also proves that the worker can run this project."""
    t0 = time.perf_counter()
    import matplotlib.backends.backend_agg  # noqa: F401 - the cells' pictures

    import robotlib.evaluate.cells  # noqa: F401
    import robotlib.pipeline.job  # noqa: F401

    return time.perf_counter() - t0


@contextlib.contextmanager
def _dask_logs_quiet() -> Iterator[None]:
    """Dask's own log lines (reconnection attempts, with their tracebacks) kept off the
    terminal while an evaluation runs: what matters reaches the user as one line of ours."""
    handlers = [h for h in logging.getLogger("distributed").handlers
                if isinstance(h, logging.StreamHandler)]
    levels = [h.level for h in handlers]
    for h in handlers:
        h.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for h, level in zip(handlers, levels, strict=True):
            h.setLevel(level)


@contextlib.contextmanager
def connect(workers: int | None, scheduler: str | None, timeout_s: float,
            echo: Callable[[str], None], processes: bool = True,
            dashboard_address: str | None = DEFAULT_DASHBOARD) -> Iterator[Any]:
    """A Dask client: of a local cluster started here (closed afterwards), or of the existing
    cluster at ``scheduler``; an unreachable scheduler or one without workers is a BadInput."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=timeout_s, set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise BadInput(f"cannot reach the Dask scheduler at {scheduler}: "
                           f"{one_line(exc)}") from None
        try:
            try:
                client.wait_for_workers(1, timeout=timeout_s)
            except (OSError, TimeoutError) as exc:
                raise BadInput(f"the Dask scheduler at {scheduler} has no workers "
                               f"({one_line(exc)})") from None
            try:
                client.run(_warm_up)
            except Exception as exc:  # noqa: BLE001 - whatever the workers raise, one line
                raise RuntimeFailure(f"the workers of {scheduler} cannot run this project "
                                     f"({one_line(exc)}): install it in their environment"
                                     ) from None
            info = client.scheduler_info(n_workers=-1)
            board = (f"dashboard {client.dashboard_link}" if "dashboard" in info.get(
                "services", {}) else "it serves no dashboard")
            echo(f"submitting to the Dask scheduler at {scheduler} ({len(info['workers'])} "
                 f"workers); {board}")
            yield client
        finally:
            client.close()
        return
    n = workers_default() if workers is None else workers
    if n < 1:
        raise BadInput(f"--workers must be at least 1, got {n}")
    # one cell per worker thread at a time: a queued cell never waits behind another on a
    # worker (and a worker that dies takes only the cell it runs)
    quiet_children = _sigint_ignored_by_children() if processes else contextlib.nullcontext()
    with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}), quiet_children:
        # threads (tests) talk in-process; processes over TCP on the loopback only
        where_kw = {"host": "127.0.0.1"} if processes else {}
        try:
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                                   scheduler_port=0, dashboard_address=dashboard_address,
                                   silence_logs=logging.CRITICAL, **where_kw)
        except Exception as exc:  # noqa: BLE001 - Dask's reasons, in one line
            raise RuntimeFailure(f"could not start a local Dask cluster of {n} workers: "
                                 f"{one_line(exc)}") from None
    try:
        client = Client(cluster, set_as_default=False)
        try:
            if processes:
                client.register_plugin(LocalWorkerSetup(), name="robotlib-local-worker")
            client.run(_warm_up)
            where = f"; dashboard {client.dashboard_link}" if dashboard_address else ""
            kind = "process" if processes else "thread"
            plural = ("es" if processes else "s") if n > 1 else ""
            echo(f"local Dask cluster: {n} worker {kind}{plural}{where}")
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


class LocalWorkerSetup(WorkerPlugin):
    """For the worker processes of a local cluster started here (each one, restarted ones
    too): Ctrl-C is the command's to handle (it stops the cluster in order), and standard
    output goes to /dev/null (a cell prints nothing, and a C library's banner would garble
    the progress line)."""

    idempotent = True

    def setup(self, worker: Any) -> None:
        with contextlib.suppress(ValueError):  # only in a process's main thread
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.close(devnull)


@contextlib.contextmanager
def _sigint_ignored_by_children() -> Iterator[None]:
    """Processes started meanwhile inherit an ignored SIGINT (Python keeps it so), until
    `LocalWorkerSetup` takes over."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: nothing to do
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _record_of_failure(cell: Cell, exc: BaseException) -> dict[str, Any]:
    """A cell Dask could not finish (its workers kept dying, or it could not be sent)."""
    name = type(exc).__name__
    if name == "KilledWorker":
        why = "the workers running it died every time (Dask gave up on it)"
    else:
        why = one_line(exc)
    return {"params": cell.to_json(), "status": "error", "error": why, "seconds": None,
            "worker": None}


class _Table:
    """The rows of results.csv, kept in grid order, rewritten whenever one changes."""

    def __init__(self, out: Path, cells: list[Cell], labels: Labels) -> None:
        self.out = out
        self.cells = cells
        self.labels = labels
        self.rows: dict[str, dict[str, Any]] = {}

    def add(self, cell: Cell, record: dict[str, Any]) -> None:
        metrics = load_metrics(self.out, cell.id) if record.get("status") == "ok" else None
        self.rows[cell.id] = row(cell, record, metrics, of_cell(cell.source, cell.demo,
                                                                 self.labels))

    def ordered(self) -> list[dict[str, Any]]:
        return [self.rows[c.id] for c in self.cells if c.id in self.rows]

    def write(self) -> None:
        write_csv(self.out / RESULTS, self.ordered())


def _finished_before(out: Path, cells: list[Cell], resume: bool, force: bool = False
                     ) -> dict[str, dict[str, Any]]:
    """The records of the cells already in ``out`` (BadInput if there are some and neither
    ``resume`` nor ``force``, or, resuming, if one was run with other options). With
    ``force`` none: every cell runs again. A cell recorded "ok" whose metrics.json is missing
    or damaged is not finished: it runs again, and its record is not counted."""
    existing = [p for p in (out / CELLS).glob(f"*/{RECORD}")] if (out / CELLS).is_dir() else []
    if existing and not (resume or force):
        raise BadInput(f"--out {out} holds the results of an evaluation already: --resume "
                       "continues it, --force runs it again, or choose another folder")
    records: dict[str, dict[str, Any]] = {}
    if force:
        return records
    for cell in cells:
        rec = load_record(out, cell.id)
        if rec is None:
            continue
        if rec.get("status") == "ok" and load_metrics(out, cell.id) is None:
            continue
        try:
            before = Cell.from_json(rec["params"])
        except TypeError:
            continue
        if not cell.same_run(before):
            diff = [k for k, v in cell.to_json().items()
                    if k != "write_log" and before.to_json().get(k) != v]
            raise BadInput(f"--out {out}: cell {cell.id} was run with other options "
                           f"({', '.join(diff)}); use another folder")
        records[cell.id] = rec
    return records


def evaluate(grid: Grid, out: Path, *, workers: int | None = None,
             scheduler: str | None = None, resume: bool = False, force: bool = False,
             labels: Labels | None = None, connect_timeout_s: float = 10.0,
             processes: bool = True, dashboard_address: str | None = DEFAULT_DASHBOARD,
             stream: TextIO | None = sys.stderr, echo: Callable[[str], None] = print
             ) -> Outcome:
    """Run the grid's cells into ``out``; returns what was done.
    results.csv and summary.json are written even when the run is interrupted (the plots only
    at the end).

    - **Where**: a local cluster of ``workers`` processes (one thread each; the machine's cores by
      default), whose dashboard address is printed, or an existing cluster by its scheduler's
      address (``tcp://HOST:PORT``). The same function (`robotlib.evaluate.cells.run_cell`) is
      submitted either way; an existing cluster's workers need this project installed, and the
      motion files at the same paths.
    - **Nothing lost**: each cell's result is stored atomically as soon as it arrives
      (`robotlib.evaluate.results.store`) and ``results.csv`` is rewritten; a cell that fails is
      recorded with its one-line reason and the run goes on. ``resume`` skips the cells already
      finished (ok, or failed on their input), so a run killed at any point continues where it
      stopped; cells that failed otherwise (status ``error``) run again. Without ``resume``, a
      folder that holds results already is refused rather than overwritten.
    - **Retries**: a worker that dies takes its cell with it; Dask's scheduler gives the cell to
      another worker (up to ``distributed.scheduler.allowed-failures`` deaths, then the cell is
      recorded as an error). Every worker announces each start of a cell on a Dask event topic, so
      ``tries`` counts how many times the cell was started.
    - **Progress** on stderr (`robotlib.evaluate.progress`); ``summary.json``, the plots and the
      summary table at the end.
    """
    from distributed import as_completed

    t_start = time.perf_counter()
    if resume and force:
        raise BadInput("give --resume (continue) or --force (run again), not both")
    out = check_output_folder(Path(out), OUTPUTS, force=resume or force,
                              remedy="--resume continues it, --force runs it again")
    out.mkdir(parents=True, exist_ok=True)
    labels = labels or Labels()
    cells = grid.cells()
    with _lock(out):
        before = _finished_before(out, cells, resume, force)
        clean_partial(out)
        token = uuid.uuid4().hex[:12]
        write_atomically(out / GRID_FILE, json.dumps(
            {"grid": grid.to_json(), "cells": len(cells), "run": token,
             "started": datetime.now(UTC).isoformat(timespec="seconds")}, indent=2))
        table = _Table(out, cells, labels)
        done_ids = {i for i, rec in before.items() if rec.get("status") in FINISHED}
        skipped = [c for c in cells if c.id in done_ids]
        for c in cells:
            if c.id in before:
                table.add(c, before[c.id])
        todo = [c for c in cells if c.id not in done_ids]
        progress = Progress(len(cells), len(skipped), stream)
        if skipped:
            echo(f"{len(skipped)} of {len(cells)} cells finished before: skipped")
        retried = 0
        run_s = startup_s = 0.0
        try:
            if todo:
                t_connect = time.perf_counter()
                with _dask_logs_quiet(), connect(workers, scheduler, connect_timeout_s, echo,
                                                 processes, dashboard_address) as client:
                    t_run = time.perf_counter()
                    startup_s = t_run - t_connect
                    retried = _run(client, todo, out, token, table, progress, as_completed)
                    run_s = time.perf_counter() - t_run
        finally:
            progress.close()
            rows = table.ordered()
            table.write()
            summ = summary.summarise(rows, len(cells))
            summary.write(out / SUMMARY_FILE, summ)
        with staged_outputs(out, OUTPUTS, force=True) as staging:  # checked above
            written = (RESULTS, SUMMARY_FILE, *grid_plots.plot_all(staging.path, rows, summ))
    return Outcome(len(cells), len(skipped), len(todo), summ["ok"], summ["failed"], retried,
                   time.perf_counter() - t_start, startup_s, run_s, summ, written)


def _run(client: Any, todo: list[Cell], out: Path, token: str, table: _Table,
         progress: Progress, as_completed: Any) -> int:
    """Submit the cells, store each result as it arrives; returns how many were retried."""
    starts: Counter[str] = Counter()

    def started(event: Any) -> None:
        _, msg = event
        if isinstance(msg, dict) and "key" in msg:
            starts[str(msg["key"])] += 1

    client.subscribe_topic(START_TOPIC, started)
    progress.start()
    by_key: dict[str, Cell] = {}
    futures = []
    for i, cell in enumerate(todo):
        key = f"cell-{token}-{cell.id}"
        by_key[key] = cell
        futures.append(client.submit(run_cell, cell.to_json(), key=key, pure=False,
                                     priority=len(todo) - i))
    retried = 0
    try:
        for fut in as_completed(futures, loop=client.loop):
            cell = by_key[str(fut.key)]
            if fut.status == "finished":
                try:
                    result = fut.result()
                except Exception as exc:  # noqa: BLE001 - lost between finishing and gathering
                    result = {"record": _record_of_failure(cell, exc), "files": {}}
            elif fut.status == "error":
                result = {"record": _record_of_failure(cell, fut.exception()), "files": {}}
            else:  # cancelled: the scheduler is gone
                raise RuntimeFailure(f"lost the Dask scheduler ({fut.status} cell {cell.id}); "
                                     "--resume continues the evaluation")
            record = dict(result["record"])
            tries = max(starts.get(str(fut.key), 0), 1)
            retried += tries > 1
            record.update(cell=cell.id, tries=tries, run=token,
                          finished=datetime.now(UTC).isoformat(timespec="seconds"))
            store(out, cell.id, record, result["files"])
            table.add(cell, record)
            table.write()
            progress.finished(cell.id, record["status"], tries, record.get("error"))
            fut.release()
    finally:
        with contextlib.suppress(Exception):
            client.unsubscribe_topic(START_TOPIC)
    return retried

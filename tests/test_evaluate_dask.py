"""`robotlib evaluate` on real Dask processes (slow): an existing cluster started as separate
processes (`dask scheduler`, `dask worker`) on 127.0.0.1 gives the same table as a local
cluster; a worker killed mid-run has its cell retried and counted; an evaluation killed as a
whole continues with --resume and runs no cell twice. Everything waits on conditions it polls,
never on fixed times; every port is chosen by the system."""

from __future__ import annotations

import os
import subprocess
import time

import pytest
from evaluate_support import (
    FAST,
    DaskCluster,
    comparable,
    evaluate_cmd,
    finished_cells,
    kill_group,
    wait_for,
)

from robotlib.evaluate.cells import START_TOPIC

pytestmark = pytest.mark.slow

GRID = ["--figures", "hline,vline,circle", "--seeds", "0-2", *FAST]  # 9 cells
N_CELLS = 9


def run(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(evaluate_cmd(*args), capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def cluster(tmp_path):
    c = DaskCluster(tmp_path, workers=2, nanny=True)
    yield c
    c.stop()


@pytest.fixture
def bare_cluster(tmp_path):
    c = DaskCluster(tmp_path, workers=2, nanny=False)  # a killed worker stays dead
    yield c
    c.stop()


def evaluate_on(cluster, out) -> subprocess.Popen[str]:
    """`robotlib evaluate` of the test grid on an existing cluster into ``out``, running."""
    return subprocess.Popen(evaluate_cmd(*GRID, "--scheduler", str(cluster.address), "--out",
                                         str(out)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_an_existing_cluster_gives_the_same_table_as_a_local_one(tmp_path, cluster):
    remote = run(*GRID, "--scheduler", str(cluster.address), "--out", str(tmp_path / "remote"))
    assert remote.returncode == 0, remote.stderr
    assert f"Dask scheduler at {cluster.address} (2 workers)" in remote.stdout
    local = run(*GRID, "--workers", "2", "--out", str(tmp_path / "local"))
    assert local.returncode == 0, local.stderr
    assert "local Dask cluster: 2 worker processes; dashboard http://" in local.stdout
    a, b = comparable(tmp_path / "remote" / "results.csv"), comparable(
        tmp_path / "local" / "results.csv")
    assert len(a) == N_CELLS and all(r["status"] == "ok" and r["tries"] == "1" for r in a)
    assert a == b
    workers = {rec["worker"] for rec in finished_cells(tmp_path / "remote").values()}
    assert len(workers) == 2  # both workers of the cluster took cells
    assert "Traceback" not in remote.stderr + local.stderr


def test_a_worker_killed_mid_run_has_its_cell_retried(tmp_path, bare_cluster):
    out = tmp_path / "eval"
    proc = evaluate_on(bare_cluster, out)
    try:
        names = {}
        with bare_cluster.client() as client:
            for addr, w in client.scheduler_info(n_workers=-1)["workers"].items():
                names[addr] = w["name"]

            def running_now():
                """A cell a worker started within the last 0.3 s and has not finished: the
                worker is running it."""
                done = set(finished_cells(out))
                for ts, msg in reversed(client.get_events(START_TOPIC)):
                    cell = msg["key"].split("-", 2)[2]
                    if cell not in done and time.time() - ts < 0.3:
                        return cell, msg["worker"]
                return None

            wait_for(lambda: finished_cells(out), 300, "the first finished cell")
            victim_cell, victim = wait_for(running_now, 300, "a cell being run", poll_s=0.02)
            bare_cluster.workers[names[victim]].kill()
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    records = finished_cells(out)
    assert len(records) == N_CELLS and all(r["status"] == "ok" for r in records.values())
    assert records[victim_cell]["tries"] == 2
    assert records[victim_cell]["worker"] != victim  # finished by the other worker
    assert sum(r["tries"] for r in records.values()) >= N_CELLS + 1
    assert "retried after a worker died" in stdout
    rows = {r["cell"]: r for r in comparable(out / "results.csv")}
    assert rows[victim_cell]["tries"] == "2"


def test_a_killed_evaluation_resumes_and_runs_no_cell_twice(tmp_path):
    out = tmp_path / "eval"
    proc = subprocess.Popen(evaluate_cmd(*GRID, "--workers", "2", "--out", str(out)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        wait_for(lambda: len(finished_cells(out)) >= 2, 300, "two finished cells")
    finally:
        kill_group(proc)  # the command, its scheduler and its worker processes, at once

    def group_gone() -> bool:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            return True
        return False

    wait_for(group_gone, 60, "every process of the killed evaluation to end")
    before = finished_cells(out)
    assert 2 <= len(before) < N_CELLS
    resumed = run(*GRID, "--workers", "2", "--out", str(out), "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert f"{len(before)} of {N_CELLS} cells finished before: skipped" in resumed.stdout
    assert f"{N_CELLS - len(before)} run in" in resumed.stdout
    after = finished_cells(out)
    assert len(after) == N_CELLS and all(r["status"] == "ok" for r in after.values())
    assert all(after[c] == before[c] for c in before)  # untouched: not run again
    runs = {r["run"] for c, r in after.items() if c not in before}
    assert len(runs) == 1 and runs.isdisjoint({r["run"] for r in before.values()})
    assert len(comparable(out / "results.csv")) == N_CELLS
    assert not list((out / "cells").glob(".tmp-*"))


def test_a_lost_scheduler_ends_the_run_in_one_line_and_resume_continues(tmp_path, cluster):
    out = tmp_path / "eval"
    proc = evaluate_on(cluster, out)
    try:
        wait_for(lambda: finished_cells(out), 300, "the first finished cell")
        cluster.procs[0].kill()  # the scheduler
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1
    assert stderr.strip().splitlines()[-1].startswith("robotlib: failed: lost the Dask "
                                                      "scheduler")
    assert "Traceback" not in stdout + stderr
    before = finished_cells(out)
    assert before and len(comparable(out / "results.csv")) == len(before)
    resumed = run(*GRID, "--workers", "2", "--out", str(out), "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert len(finished_cells(out)) == N_CELLS

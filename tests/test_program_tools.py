"""tools/program_table.py and tools/reread_ink.py: an evaluation's programs counted, failed
cells in the denominator, and past ink read again."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from robotlib.pipeline.ink_file import INK_FILE, write_ink

TOOLS = Path(__file__).resolve().parents[1] / "tools"
COLUMNS = ("cell", "status", "board", "composition", "correct_program", "robot_program_equal")


def run(tool: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(TOOLS / tool), *args], capture_output=True,
                          text=True, timeout=120)


def test_the_program_table_counts_every_cell_and_judges_the_robot_on_the_read_ones(tmp_path):
    rows = [("a1_s1_t1+a2_s1_t1.figure.x", "ok", "default", "pair", "true", "true"),
            ("a1_s1_t1+a9_s1_t1.figure.x", "ok", "half", "pair", "true", "false"),
            ("a2_s1_t1+a9_s1_t1.figure.x", "ok", "half", "pair", "false", "true"),
            ("a1_s2_t1+a2_s2_t1.figure.x", "error", "default", "pair", "", ""),
            ("a1_s1_t1+a1_s1_t1+a1_s1_t1.figure.x", "ok", "half", "triple", "true", "true")]
    with (tmp_path / "results.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        w.writerows(rows)
    (tmp_path / "grid.json").write_text(json.dumps({"cells": 9}))
    proc = run("program_table.py", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[1].split() == ["pair", "s1_t1", "3", "0", "2/3", "1/2"]
    assert lines[2].split() == ["pair", "s2_t1", "1", "1", "0/1", "0/0"]
    assert lines[4].split()[:6] == ["pair", "all", "4", "1", "2/4", "1/2"]
    assert lines[-1] == "5 of the grid's 9 cells done"
    by_pair = run("program_table.py", str(tmp_path), "--by", "pair").stdout.splitlines()
    assert by_pair[1].split() == ["pair", "a1+a2", "2", "1", "1/2", "1/1"]
    by_board = run("program_table.py", str(tmp_path), "--by", "board").stdout.splitlines()
    assert by_board[1].split() == ["pair", "default", "2", "1", "1/2", "1/1"]
    assert by_board[2].split() == ["pair", "half", "2", "0", "1/2", "0/1"]
    assert by_board[3].split() == ["triple", "half", "1", "0", "1/1", "1/1"]
    twice = run("program_table.py", str(tmp_path), str(tmp_path)).stdout.splitlines()
    assert twice[4].split()[:6] == ["pair", "all", "8", "2", "4/8", "2/4"]
    assert twice[-1] == "10 of the grid's 18 cells done"
    missing = run("program_table.py", str(tmp_path), str(tmp_path / "none"))
    assert missing.returncode == 2 and len(missing.stderr.strip().splitlines()) == 1


def test_reread_ink_reads_a_runs_ink_with_the_current_reader(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    t = np.linspace(0, 2 * np.pi, 90)
    circle = 0.02 * np.stack([np.cos(t), np.sin(t)], axis=1)  # 4 cm across, counter-clockwise
    write_ink(run_dir / INK_FILE, [circle], [0])
    program = [{"repeat": 1, "figure": {"kind": "circle", "direction": "ccw"}}]
    (run_dir / "metrics.json").write_text(json.dumps({"drawing": {
        "program": program, "robot_program": [{"repeat": 1, "figure": {"kind": "triangle",
                                                                      "direction": "ccw"}}]}}))
    proc = run("reread_ink.py", str(run_dir))
    assert proc.returncode == 0, proc.stderr
    assert "robot circle ccw  (changed)" in proc.stdout
    assert proc.stdout.splitlines()[-1] == ("robot's program equal to the demonstration's: "
                                            "1/1 now, 0/1 when run")
    assert run("reread_ink.py", str(tmp_path / "empty")).returncode == 2

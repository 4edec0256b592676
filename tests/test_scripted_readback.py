"""tools/scripted_readback.py: a scripted program read back from its true hand path."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOOL = ROOT / "tools" / "scripted_readback.py"


def run(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}  # this checkout's robotlib
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True,
                          timeout=300, env=env)


def test_a_program_is_read_back_beside_what_was_scripted():
    proc = run("line-left,circle-cw")
    assert proc.returncode == 0, proc.stderr
    first, total = proc.stdout.splitlines()
    assert first.split()[:2] == ["ok", "line-left,circle-cw"]
    assert "read: line left, circle cw" in first
    assert first.endswith("expected: line left, circle cw")
    assert total == "1/1 read right"


def test_a_bad_program_or_rate_is_bad_input():
    for args in (("zigzag",), ("--fps", "0", "circle")):
        proc = run(*args)
        assert proc.returncode == 2, proc.stdout
        assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
        assert proc.stderr.startswith("scripted_readback: ")

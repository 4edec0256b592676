"""The main job never destroys earlier results (issue 16, "data lost"): every input is read before
any output is touched, and a run's folder replaces the old one only when the run succeeded."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from robotlib.cli import main

FAST = ["--figure", "hline", "--perception", "oracle", "--backend", "kinematic",
        "--inverse", "closed-form"]


def test_a_failed_imitate_leaves_the_previous_results_as_they_were(tmp_path: Path,
                                                                     capsys) -> None:
    out = tmp_path / "run"
    assert main(["imitate", *FAST, "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert {"metrics.json", "drawing.png", "joints.png"} <= set(before)
    bad = tmp_path / "table.npz"
    bad.write_bytes(b"PK\x03\x04 truncated")
    capsys.readouterr()
    code = main(["imitate", "--figure", "hline", "--colour-table", str(bad), "--force",
                 "--out", str(out)])
    assert code == 2 and "colour table" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "table.npz"]  # no stray folder


def test_a_failed_imitate_into_a_new_folder_leaves_no_folder(tmp_path: Path) -> None:
    out = tmp_path / "a" / "b"
    assert main(["imitate", "--motion", str(tmp_path / "missing.trc"), "--out", str(out)]) == 2
    assert not (tmp_path / "a").exists()
    # the same folders, with good input, are made
    assert main(["imitate", *FAST, "--out", str(out)]) == 0
    written = {p.name for p in out.iterdir()}
    assert {"drawing.png", "ink.csv", "joints.png", "metrics.json"} <= written


@pytest.mark.parametrize("special", ["symlink", "fifo"])
def test_imitate_never_writes_through_a_special_path(tmp_path: Path, special: str) -> None:
    out = tmp_path / "out"
    if special == "symlink":
        target = tmp_path / "elsewhere"
        target.mkdir()
        out.symlink_to(target)
    else:
        os.mkfifo(out)
    assert main(["imitate", *FAST, "--out", str(out)]) == 2
    assert out.is_symlink() if special == "symlink" else out.is_fifo()
    if special == "symlink":
        assert list((tmp_path / "elsewhere").iterdir()) == []


def test_a_failed_replay_keeps_the_previous_results(tmp_path: Path) -> None:
    out = tmp_path / "replay"
    out.mkdir()
    (out / "metrics.json").write_text("{\"earlier\": true}")
    assert main(["replay", str(tmp_path / "absent.mcap"), "--out", str(out)]) == 2
    assert (out / "metrics.json").read_text() == "{\"earlier\": true}"

"""Outputs never destroy anything (issue 16, "data lost"): robotlib.common.output_files, the
log writer's partial recordings, and `robotlib log crop` over devices, FIFOs and symlinks."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from robotlib.cli import main
from robotlib.common.errors import BadInput
from robotlib.common.output_files import atomic_write, check_destination, staged_dir, staged_file
from robotlib.log import LogReader, LogWriter, synthetic, topics

ROOT = Path(__file__).resolve().parents[1]


def _special(tmp_path: Path, kind: str) -> Path:
    """A destination that must never be replaced: a device node, a FIFO or a symlink."""
    path = tmp_path / f"{kind}.mcap"
    if kind == "device":
        try:  # the numbers of /dev/null: harmless even if something wrote through it
            os.mknod(path, stat.S_IFCHR | 0o600, os.makedev(1, 3))
        except (PermissionError, OSError):
            pytest.skip("creating a device node needs root")
    elif kind == "fifo":
        os.mkfifo(path)
    else:
        target = tmp_path / "precious.txt"
        target.write_text("keep me")
        path.symlink_to(target)
    return path


def _same(path: Path, before: os.stat_result) -> bool:
    after = os.lstat(path)
    return (after.st_mode, after.st_ino, after.st_rdev) == (
        before.st_mode, before.st_ino, before.st_rdev)


@pytest.fixture(scope="module")
def log_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("src") / "run.mcap"
    synthetic.write_log(path, 30, seed=3, width_px=16, height_px=8)
    return path


def _cli(capsys, *argv: str) -> tuple[int, str]:
    try:
        rc = main(list(argv))
    except SystemExit as exc:
        rc = int(exc.code or 0)
    _, err = capsys.readouterr()
    return rc, err


@pytest.mark.parametrize("kind", ["device", "fifo", "symlink"])
def test_crop_never_replaces_a_device_fifo_or_symlink(kind, log_path, tmp_path, capsys) -> None:
    dst = _special(tmp_path, kind)
    before = os.lstat(dst)
    for extra in ((), ("--force",)):
        rc, err = _cli(capsys, "log", "crop", str(log_path), str(dst), "--frames", "2:5", *extra)
        assert rc == 2 and err.count("\n") == 1 and "refusing" in err, err
        assert _same(dst, before)
    if kind == "symlink":
        assert (tmp_path / "precious.txt").read_text() == "keep me"
    assert not list(tmp_path.glob(".*")) and not list(tmp_path.glob("*.partial"))


@pytest.mark.parametrize("kind", ["device", "fifo", "symlink"])
def test_no_primitive_writes_through_a_special_file(kind, tmp_path) -> None:
    dst = _special(tmp_path, kind)
    before = os.lstat(dst)
    for overwrite in (False, True):
        with pytest.raises(BadInput, match="refusing to replace or write through"):
            check_destination(dst, overwrite=overwrite)
        with pytest.raises(BadInput, match="refusing"), atomic_write(dst, overwrite=overwrite):
            pass
        with pytest.raises(BadInput, match="refusing"), LogWriter(dst, overwrite=overwrite):
            pass
        with pytest.raises(BadInput, match="refusing|a file"), staged_dir(dst,
                                                                          overwrite=overwrite):
            pass
    assert _same(dst, before)


def test_a_partial_log_that_is_a_symlink_is_refused(tmp_path) -> None:
    target = tmp_path / "elsewhere"
    target.write_text("keep me")
    (tmp_path / "run.mcap.partial").symlink_to(target)
    with pytest.raises(BadInput, match="symbolic link"):
        LogWriter(tmp_path / "run.mcap")
    assert target.read_text() == "keep me"


def test_atomic_write_keeps_the_old_file_on_failure(tmp_path) -> None:
    dst = tmp_path / "result.json"
    dst.write_text("old")
    with pytest.raises(RuntimeError), atomic_write(dst, overwrite=True) as fh:
        fh.write(b"half of the new")
        raise RuntimeError("the job failed")
    assert dst.read_text() == "old"
    with pytest.raises(BadInput, match="exists"), atomic_write(dst):
        pass
    with atomic_write(dst, overwrite=True, fsync=True) as fh:
        fh.write(b"new")
    assert dst.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]
    with pytest.raises(BadInput, match="is a folder"), atomic_write(tmp_path, overwrite=True):
        pass
    with pytest.raises(BadInput, match="does not exist"), atomic_write(tmp_path / "no" / "x"):
        pass


def test_staged_file_refuses_a_destination_that_appears_meanwhile(tmp_path) -> None:
    dst = tmp_path / "out.bin"
    with pytest.raises(BadInput, match="appeared while"), staged_file(dst) as tmp:
        tmp.write_bytes(b"new")
        dst.write_bytes(b"someone else's")
    assert dst.read_bytes() == b"someone else's"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bin"]


def test_staged_dir_swaps_only_on_success(tmp_path) -> None:
    dst = tmp_path / "run"
    with pytest.raises(RuntimeError), staged_dir(dst) as d:
        (d / "metrics.json").write_text("{}")
        raise RuntimeError("failed run")
    assert list(tmp_path.iterdir()) == []  # no empty folder left behind
    with staged_dir(dst) as d:
        (d / "metrics.json").write_text("first")
    with pytest.raises(BadInput, match="exists"), staged_dir(dst):
        pass
    with pytest.raises(RuntimeError), staged_dir(dst, overwrite=True) as d:
        (d / "metrics.json").write_text("second, failed")
        raise RuntimeError("failed run")
    assert (dst / "metrics.json").read_text() == "first"
    with staged_dir(dst, overwrite=True) as d:
        (d / "metrics.json").write_text("third")
    assert (dst / "metrics.json").read_text() == "third"
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_a_writer_left_open_is_visibly_partial(tmp_path) -> None:
    path = tmp_path / "run.mcap"
    log = LogWriter(path, chunk_duration_s=0.1)
    for i in range(20):
        log.write(topics.CONTROLLER_STATE, {"state": "watching"}, i * 50_000_000)
    assert not path.exists() and log.partial_path.is_file()
    with pytest.raises(BadInput, match="being recorded by another process"):
        LogWriter(path)
    with LogReader(log.partial_path) as r:  # the closed chunks are readable meanwhile
        assert r.info.recovery is not None and r.info.message_count >= 15
    log.close()
    assert path.is_file() and not log.partial_path.exists()
    with LogReader(path) as r:
        assert r.info.recovery is None and r.info.message_count == 20


def test_a_failed_or_empty_recording_leaves_the_old_log_intact(log_path, tmp_path) -> None:
    path = tmp_path / "run.mcap"
    old = log_path.read_bytes()
    path.write_bytes(old)
    with pytest.raises(BadInput), LogWriter(path, overwrite=True) as log:  # bad input at once
        log.write(topics.CONTROLLER_STATE, {"state": ""}, 0)
    assert path.read_bytes() == old and not log.partial_path.exists()
    with pytest.raises(RuntimeError), LogWriter(path, overwrite=True) as log:  # fails midway
        log.write(topics.CONTROLLER_STATE, {"state": "watching"}, 0)
        raise RuntimeError("the colour table is truncated")
    assert path.read_bytes() == old
    assert log.partial_path.is_file()  # kept for inspection, never over the old log
    log.partial_path.unlink()
    with LogWriter(path, overwrite=True) as log:
        log.write(topics.CONTROLLER_STATE, {"state": "done"}, 0)
    with LogReader(path) as r:
        assert [m.data["state"] for m in r.messages()] == ["done"]


_CHILD = textwrap.dedent("""
    import sys
    from robotlib.log import LogWriter, synthetic
    log = LogWriter(sys.argv[1], chunk_duration_s=0.2, overwrite=True)
    for k, (topic, message, t_ns) in enumerate(synthetic.messages(10**9, 4, 16, 8)):
        log.write(topic, message, t_ns)
        if len(log.chunks) == 3:
            print("3 chunks", flush=True)
            sys.stdin.readline()
""")


def test_a_killed_recording_leaves_the_old_log_intact_and_is_recoverable(
        log_path, tmp_path, capsys) -> None:
    path = tmp_path / "run.mcap"
    old = log_path.read_bytes()
    path.write_bytes(old)
    child = subprocess.Popen([sys.executable, "-c", _CHILD, str(path)], stdout=subprocess.PIPE,
                             stdin=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        assert child.stdout is not None and child.stdout.readline() == "3 chunks\n"
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.kill()
        child.communicate()
    assert path.read_bytes() == old
    partial = path.with_name("run.mcap.partial")
    rc, err = _cli(capsys, "record", "--figure", "circle", "--out", str(path), "--force")
    assert rc == 2 and "interrupted recording" in err and err.count("\n") == 1
    assert path.read_bytes() == old
    with LogReader(partial) as r:
        assert r.info.recovery is not None and len(r.info.chunks) >= 3
        kept = [(m.topic, m.data, m.log_time_ns) for m in r.messages()]
    rc, err = _cli(capsys, "log", "recover", str(partial), str(tmp_path / "recovered.mcap"))
    assert rc == 0, err
    with LogReader(tmp_path / "recovered.mcap") as r:
        assert r.info.recovery is None
        assert [(m.topic, m.data, m.log_time_ns) for m in r.messages()] == kept
        assert r.info.metadata["recovered_from"] == partial.name


def test_record_with_bad_input_leaves_the_old_log_and_no_stub(log_path, tmp_path,
                                                              capsys) -> None:
    """Issue 16: `record --force` with a bad motion file used to truncate the old log, and
    without --force it left a 'complete' empty log that blocked a retry."""
    bad = tmp_path / "bad.trc"
    bad.write_text("PathFileType\t4\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
                   "30\t30\tnan\t1\tm\nFrame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n")
    old = tmp_path / "old.mcap"
    old.write_bytes(log_path.read_bytes())
    rc, err = _cli(capsys, "record", "--motion", str(bad), "--out", str(old), "--force")
    assert rc == 2 and err.count("\n") == 1
    assert old.read_bytes() == log_path.read_bytes()
    rc, _ = _cli(capsys, "record", "--motion", str(bad), "--out", str(tmp_path / "new.mcap"))
    assert rc == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.trc", "old.mcap"]

"""Nothing lost, round two (issue 33, cases 1, 5, 6, 7, 10 and 11): an existing output folder is
never emptied, an existing file never silently replaced, a bad path or input is one line with
exit 2, and the station bounds slow senders. Each case shows the old files intact, the exit code
and the one line."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from robotlib.cli import main as robotlib_main
from robotlib.log import synthetic
from station.cli import main as station_main

ROOT = Path(__file__).resolve().parents[1]
LOGS = ROOT / "logs"
FAST = ["--figure", "hline", "--perception", "oracle", "--backend", "kinematic",
        "--inverse", "closed-form", "--no-log"]


def _run(main: Any, capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str]:
    """A command's exit code and its stderr (SystemExit from argparse included)."""
    capsys.readouterr()
    try:
        rc = int(main(list(argv)) or 0)
    except SystemExit as exc:
        rc = int(exc.code or 0)
    return rc, capsys.readouterr().err


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip() and "pybullet build time" not in ln]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (hidden ones too: a leftover staging folder shows)."""
    return {str(p.relative_to(folder)): p.read_bytes() if p.is_file() else b"<dir>"
            for p in sorted(folder.rglob("*"))}


@pytest.fixture(scope="module")
def a_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    synthetic.write_log(path, 12, seed=2, width_px=32, height_px=24)
    return path


# --- case 1: an existing output folder is never emptied ---------------------------------------

#: (command, argv with {out} and {log}, a file of a previous run of it, the main to call)
REFUSED = [
    ("imitate", ["imitate", *FAST, "--out", "{out}"], "metrics.json", robotlib_main),
    ("replay", ["replay", str(LOGS / "hline.mcap"), "--out", "{out}"], "drawing.png",
     robotlib_main),
    ("demo", ["demo", "--out", "{out}"], "camera_view.png", robotlib_main),
    ("fuzzy", ["fuzzy", "--actor", "ers7", "--imitator", "ers210", "--out", "{out}"],
     "learning_curves.png", robotlib_main),
    ("msi", ["msi", "--search", "exhaustive", "--trials", "1", "--out", "{out}"],
     "trial3.gif", robotlib_main),
    ("evaluate", ["evaluate", "--figures", "hline", "--perception", "oracle", "--backend",
                  "kinematic", "--out", "{out}"], "results.csv", robotlib_main),
    ("station render", ["render", "{log}", "--plugin", "raw", "--out", "{out}"],
     "raw_000002.png", station_main),
    ("train colour-table", ["train", "colour-table", "--out", "{out}/t.npz", "--report",
                            "{out}"], "sigma_curve.png", robotlib_main),
    ("train inverse", ["train", "inverse", "--out", "{out}/m.npz", "--report", "{out}"],
     "learning_curves.png", robotlib_main),
]


@pytest.mark.parametrize(("name", "argv", "previous", "main"), REFUSED,
                         ids=[r[0] for r in REFUSED])
def test_a_folder_with_a_previous_run_is_refused_without_force(
        name: str, argv: list[str], previous: str, main: Any, tmp_path: Path, a_log: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "u"
    out.mkdir()
    (out / "notes.txt").write_text("precious")
    (out / previous).write_bytes(b"an earlier result")
    before = _snapshot(out)
    t0 = time.perf_counter()
    rc, err = _run(main, capsys, *[a.format(out=out, log=a_log) for a in argv])
    line = _one_line(err)
    assert rc == 2 and "previous run" in line and "--force" in line and previous in line
    assert _snapshot(out) == before
    assert time.perf_counter() - t0 < 60  # refused up front, not after the job


def test_staged_outputs_moves_files_in_only_on_success(tmp_path: Path) -> None:
    from robotlib.common.errors import BadInput
    from robotlib.common.output_files import staged_outputs

    out = tmp_path / "u"
    out.mkdir()
    (out / "notes.txt").write_text("precious")
    (out / "a.json").write_text("old")
    before = _snapshot(out)
    with pytest.raises(RuntimeError), staged_outputs(out, ("a.json",), force=True) as st:
        (st.path / "a.json").write_text("half")
        raise RuntimeError("the job failed")
    assert _snapshot(out) == before  # nothing moved in, no staging folder left
    with pytest.raises(BadInput, match="previous run"), staged_outputs(out, ("a.json",)):
        pass
    with staged_outputs(out, ("a.json", "b.png"), force=True) as st:
        (st.path / "a.json").write_text("new")
        (st.path / "b.png").write_bytes(b"png")
    assert st.written == ["a.json", "b.png"]
    assert sorted(os.listdir(out)) == ["a.json", "b.png", "notes.txt"]
    assert (out / "a.json").read_text() == "new" and (out / "notes.txt").read_text() == "precious"


def test_imitate_with_force_replaces_its_files_and_keeps_every_other(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "u"
    out.mkdir()
    (out / "notes.txt").write_text("precious")
    (out / "metrics.json").write_text("{\"earlier\": true}")
    (out / "perception.mcap").write_bytes(b"a log of another run")  # not written with --no-log
    rc, _ = _run(robotlib_main, capsys, "imitate", *FAST, "--force", "--out", str(out))
    assert rc == 0
    assert (out / "notes.txt").read_text() == "precious"
    assert (out / "perception.mcap").read_bytes() == b"a log of another run"
    assert json.loads((out / "metrics.json").read_text())["config"]["figure"] == "hline"
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == []


def test_replay_of_a_log_inside_its_out_folder_keeps_the_log(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "u"
    out.mkdir()
    log = out / "perception.mcap"
    shutil.copyfile(LOGS / "hline.mcap", log)
    (out / "notes.txt").write_text("precious")
    (out / "metrics.json").write_text("{\"earlier\": true}")
    fast = ["--backend", "kinematic", "--perception", "oracle", "--inverse", "closed-form"]
    rc, err = _run(robotlib_main, capsys, "replay", str(log), *fast, "--out", str(out))
    assert rc == 2 and "previous run" in _one_line(err)
    rc, _ = _run(robotlib_main, capsys, "replay", str(log), *fast, "--force", "--out", str(out))
    assert rc == 0
    assert log.read_bytes() == (LOGS / "hline.mcap").read_bytes()
    assert (out / "notes.txt").read_text() == "precious"
    assert json.loads((out / "metrics.json").read_text())["replayed_from"] == str(log)


def test_station_render_with_force_replaces_only_its_views(
        tmp_path: Path, a_log: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "views"
    out.mkdir()
    (out / "notes.txt").write_text("precious")
    (out / "raw.png").write_bytes(b"an earlier view")
    (out / "stick.png").write_bytes(b"another plugin's view")
    rc, _ = _run(station_main, capsys, "render", str(a_log), "--plugin", "raw", "--force",
                 "--out", str(out))
    assert rc == 0
    assert (out / "raw.png").read_bytes().startswith(b"\x89PNG")
    assert (out / "notes.txt").read_text() == "precious"
    assert (out / "stick.png").read_bytes() == b"another plugin's view"


def test_an_input_is_never_replaced_even_with_force(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """A log named like one of the render's outputs, read from the --out folder."""
    out = tmp_path / "u"
    out.mkdir()
    log = out / "raw.png"
    synthetic.write_log(log, 6, seed=1, width_px=16, height_px=8)
    before = log.read_bytes()
    rc, err = _run(station_main, capsys, "render", str(log), "--plugin", "raw", "--force",
                   "--out", str(out))
    assert rc == 2 and "this run's input" in _one_line(err)
    assert log.read_bytes() == before


READ_ONLY = [
    ("imitate", ["imitate", *FAST, "--out", "{out}"], robotlib_main),
    ("msi", ["msi", "--search", "exhaustive", "--trials", "1", "--out", "{out}"],
     robotlib_main),
    ("station render", ["render", "{log}", "--plugin", "raw", "--out", "{out}"],
     station_main),
]


@pytest.mark.parametrize(("name", "argv", "main"), READ_ONLY, ids=[r[0] for r in READ_ONLY])
def test_a_read_only_folder_is_refused_not_swapped(name: str, argv: list[str], main: Any,
                                                   tmp_path: Path, a_log: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ro"
    out.mkdir()
    (out / "notes.txt").write_text("precious")
    out.chmod(0o555)
    try:
        ino = out.stat().st_ino
        rc, err = _run(main, capsys, *[a.format(out=out, log=a_log) for a in argv])
        assert rc == 2 and "read-only" in _one_line(err)
        assert out.stat().st_ino == ino and (out / "notes.txt").read_text() == "precious"
        assert os.listdir(out) == ["notes.txt"]
    finally:
        out.chmod(0o755)


def test_out_dot_is_checked_before_the_job(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("precious")
    rc, _ = _run(robotlib_main, capsys, "imitate", *FAST, "--out", ".")
    assert rc == 0 and (tmp_path / "metrics.json").is_file()
    assert (tmp_path / "notes.txt").read_text() == "precious"
    before = _snapshot(tmp_path)
    t0 = time.perf_counter()
    rc, err = _run(robotlib_main, capsys, "imitate", *FAST, "--out", ".")
    assert rc == 2 and "previous run" in _one_line(err)
    assert time.perf_counter() - t0 < 5.0  # the job (several seconds) did not run
    assert _snapshot(tmp_path) == before


# --- case 5: station label --out ------------------------------------------------------------

def test_station_label_refuses_an_existing_file_unless_forced(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import numpy as np

    from station.outputs import write_png_atomic

    image = tmp_path / "frame.png"
    write_png_atomic(image, np.full((12, 16, 3), 200, np.uint8))
    out = tmp_path / "mask.png"
    out.write_bytes(b"someone's file")
    argv = ["label", str(image), "--seed", "3,3,green", "--out", str(out)]
    rc, err = _run(station_main, capsys, *argv)
    assert rc == 2 and "exists" in _one_line(err) and "--force" in err
    assert out.read_bytes() == b"someone's file"
    rc, _ = _run(station_main, capsys, *argv, "--force")
    assert rc == 0 and out.read_bytes().startswith(b"\x89PNG")


# --- case 6: evaluate --resume does not trust a record without its metrics -------------------

def test_resume_reruns_a_cell_whose_metrics_are_missing_or_damaged(tmp_path: Path) -> None:
    """Three cells' metrics.json missing, cut short and empty: each is run again, and the
    fourth, intact, is not touched."""
    from robotlib.evaluate.grid import Grid
    from robotlib.evaluate.results import read_csv
    from robotlib.evaluate.runner import evaluate

    def run(**kw: Any) -> Any:
        return evaluate(Grid.build(figures="hline", seeds_text="0,1,2,3", perception="oracle",
                                   backend="kinematic", inverse="closed-form"), out,
                        workers=1, processes=False, dashboard_address=None, stream=None,
                        echo=lambda s: None, **kw)

    out = tmp_path / "eval"
    first = run()
    assert (first.ok, first.failed) == (4, 0)
    cells = sorted(p for p in (out / "cells").iterdir())
    kept_before = _snapshot(cells[3])
    (cells[0] / "metrics.json").unlink()
    (cells[1] / "metrics.json").write_text("{\"frames\": ")
    (cells[2] / "metrics.json").write_text("{}")
    again = run(resume=True)
    assert (again.skipped, again.ran, again.ok) == (1, 3, 4)
    for cell in cells[:3]:
        assert json.loads((cell / "metrics.json").read_text())["config"]["figure"] == "hline"
    assert _snapshot(cells[3]) == kept_before
    rows = read_csv(out / "results.csv")
    assert len(rows) == 4 and all(r["status"] == "ok" and r["frames_total"] for r in rows)


# --- case 7: a path that is not UTF-8 ---------------------------------------------------------

def test_an_out_folder_that_is_not_utf8_is_written_without_a_crash(tmp_path: Path) -> None:
    """The scene picture (pybullet backend) used to crash OpenCV's writer (exit 139) and
    leave the staging folder behind; run in a subprocess, so a crash cannot take pytest."""
    parent = os.fsencode(tmp_path)
    out = parent + b"/u\xff"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p))
    proc = subprocess.run(
        [sys.executable, "-m", "robotlib.cli", "imitate", "--figure", "hline", "--perception",
         "oracle", "--inverse", "closed-form", "--backend", "pybullet", "--no-log", "--out",
         out], capture_output=True, env=env, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    names = sorted(os.listdir(out))
    assert {b"scene.png", b"metrics.json"} <= set(names), names
    assert (Path(os.fsdecode(out)) / "scene.png").read_bytes().startswith(b"\x89PNG")
    assert os.listdir(parent) == [b"u\xff"]  # no staging folder beside it


def test_a_killed_runs_staging_folder_is_removed_by_the_next_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    dead_pid = int(done.stdout)  # a process that has exited
    out = tmp_path / "u"
    out.mkdir()
    (out / "notes.txt").write_text("precious")
    dead = out / f".staged-{dead_pid}-0000abcd"
    dead.mkdir()
    (dead / "metrics.json").write_text("half written")
    alive = out / f".staged-{os.getpid()}-0000abcd"  # a live process's: left alone
    alive.mkdir()
    rc, _ = _run(robotlib_main, capsys, "imitate", *FAST, "--out", str(out))
    assert rc == 0
    assert not dead.exists() and alive.is_dir()
    assert (out / "notes.txt").read_text() == "precious"


def test_station_render_into_a_folder_that_is_not_utf8(tmp_path: Path, a_log: Path,
                                                        capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    out = Path(os.fsdecode(os.fsencode(tmp_path) + b"/v\xfe"))
    rc, _ = _run(station_main, capsys, "render", str(a_log), "--plugin", "raw", "--every",
                 "4", "--video", "--fps", "5", "--out", str(out))
    assert rc == 0
    assert sorted(os.listdir(out)) == ["raw.mp4"] and (out / "raw.mp4").stat().st_size > 0
    assert os.listdir(tmp_path) == [out.name]


# --- case 10: numba's cache for a user who does not own the package, and a huge seek --------

def test_the_numba_cache_falls_back_to_a_user_folder(tmp_path: Path) -> None:
    from vision.numba_cache import APP_DIR, choose_cache_dir

    pkg = tmp_path / "site-packages" / "vision"
    home, tmp = tmp_path / "home", tmp_path / "tmp"
    writable: set[Path] = set()

    def can_write(p: Path) -> bool:
        return any(p == w or w in p.parents for w in writable)

    def choose(env: dict[str, str]) -> tuple[bool, Path | None]:
        return choose_cache_dir(pkg, env, writable=can_write, home=home, tmp=tmp, uid=7)

    assert choose({"NUMBA_CACHE_DIR": "/somewhere"}) == (True, None)  # the user's choice
    writable.add(pkg)
    assert choose({}) == (True, None)  # numba's own cache beside the sources
    writable.clear()
    assert choose({}) == (False, None)  # nowhere to write: compiled, not cached
    writable.add(tmp)
    assert choose({}) == (True, tmp / "monocular-imitation-numba-7")
    writable.add(home)
    assert choose({}) == (True, home / ".cache" / APP_DIR)
    writable.add(tmp_path / "xdg")
    assert choose({"XDG_CACHE_HOME": str(tmp_path / "xdg")}) == (True,
                                                                 tmp_path / "xdg" / APP_DIR)


def _as_nobody() -> tuple[list[str], str, list[str]] | None:
    """(command prefix, interpreter, extra import path) to run this project as the user
    ``nobody``, who owns neither the clone nor the package, or None where that is not
    possible: this interpreter, or else the system's of the same version with this one's
    site-packages (an interpreter under /root is out of nobody's reach)."""
    import site

    runuser = shutil.which("runuser")
    if os.geteuid() != 0 or runuser is None:
        return None
    prefix = [runuser, "-u", "nobody", "--"]
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    for python, path in ((sys.executable, []),
                         (f"/usr/bin/python{version}", site.getsitepackages())):
        try:
            subprocess.run([*prefix, "env", "-i", f"PYTHONPATH={':'.join(path)}", python, "-c",
                            "import numba, numpy, cv2"], check=True, capture_output=True,
                           timeout=60)
        except (subprocess.CalledProcessError, subprocess.TimeoutExpired, OSError):
            continue
        return prefix, python, list(path)
    return None


def test_every_command_runs_as_a_user_who_does_not_own_the_package(tmp_path: Path) -> None:
    found = _as_nobody()
    if found is None:
        pytest.skip("needs root, runuser and an interpreter the user nobody may run")
    prefix, python, path = found
    import tempfile

    work = Path(tempfile.mkdtemp(prefix="as-nobody-"))  # pytest's own folder is root's only
    try:
        work.chmod(0o777)
        env = {"PATH": "/usr/bin:/bin", "HOME": "/nonexistent",
               "PYTHONPATH": ":".join([str(ROOT), *path]), "PYTHONDONTWRITEBYTECODE": "1",
               "TMPDIR": str(work)}
        for argv in (["robotlib.cli", "--help"], ["station.cli", "--help"],
                     ["robotlib.cli", "imitate", *FAST, "--out", str(work / "run")]):
            proc = subprocess.run([*prefix, "env", "-i", *(f"{k}={v}" for k, v in env.items()),
                                   python, "-m", *argv], capture_output=True, text=True,
                                  timeout=600, cwd=work)
            assert proc.returncode == 0, proc.stderr[-2000:]
        assert (work / "run" / "metrics.json").is_file()
    finally:
        shutil.rmtree(work, ignore_errors=True)


def test_a_seek_past_64_bit_nanoseconds_is_a_400(tmp_path: Path) -> None:
    status, body = _station_call(tmp_path, "/api/control", {"action": "seek", "t_s": 1e308})
    assert status == 400 and b"at most" in body


def _station_app(tmp_path: Path) -> Any:
    from robotlib.log import topics
    from station.http import HostPolicy
    from station.plugins import PluginHost
    from station.server import Station, StationApp
    from station.sources import LogSource, Player

    synthetic.write_log(tmp_path / "f.mcap", 4, seed=1, width_px=32, height_px=24)
    src = LogSource(tmp_path / "f.mcap", [topics.FRAME])
    st_ = Station(PluginHost.create(["raw"]), Player(iter(src), speed=None, paused=True),
                  label_dir=tmp_path / "labels", log=src)
    st_.player.step()
    st_.pump_once()
    st_.grab()
    return StationApp(st_, HostPolicy("127.0.0.1", 8765))


def _station_call(tmp_path: Path, path: str, body: dict[str, Any],
                  app: Any = None) -> tuple[int, bytes]:
    import io

    app = app or _station_app(tmp_path)
    raw = json.dumps(body).encode()
    env = {"REQUEST_METHOD": "POST", "PATH_INFO": path, "HTTP_HOST": "127.0.0.1:8765",
           "CONTENT_TYPE": "application/json", "CONTENT_LENGTH": str(len(raw)),
           "wsgi.input": io.BytesIO(raw)}
    got: list[str] = []
    out = b"".join(app(env, lambda status, headers: got.append(status)))
    return int(got[0].split()[0]), out


# --- case 11: messages and exit codes said once ------------------------------------------------

def _special_input(tmp_path: Path, kind: str, suffix: str) -> Path:
    path = tmp_path / f"input{suffix}"
    if kind == "folder":
        path.mkdir()
    else:
        os.mkfifo(path)
    return path


@pytest.mark.parametrize("option", ["--motion", "--colour-table", "--inverse-models"])
@pytest.mark.parametrize(("kind", "said"), [("folder", "is a directory"),
                                            ("fifo", "FIFO (named pipe), not a regular file")])
def test_a_folder_or_fifo_as_input_is_named_as_such(option: str, kind: str, said: str,
                                                    tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    suffix = {"--motion": ".bvh", "--colour-table": ".npz", "--inverse-models": ".npz"}[option]
    path = _special_input(tmp_path, kind, suffix)
    demo = ["--motion", str(path)] if option == "--motion" else ["--figure", "hline",
                                                                  option, str(path)]
    out = tmp_path / "out"
    rc, err = _run(robotlib_main, capsys, "imitate", *demo, "--out", str(out))
    line = _one_line(err)
    assert rc == 2 and said in line and option in line and "no such file" not in line
    assert not out.exists()


@pytest.mark.parametrize("main", [robotlib_main, station_main], ids=["robotlib", "station"])
def test_permission_denied_is_bad_input_in_every_command(main: Any, tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch,
                                                         capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    """One rule (robotlib.common.errors.exit_code) for every front end: a path this user may
    not read or write is bad input (2); another OSError is a failure (1)."""
    import station.render
    from robotlib.pipeline import job

    target = job if main is robotlib_main else station.render
    name = "imitate" if main is robotlib_main else "render"
    argv = (["imitate", *FAST, "--out", str(tmp_path / "o")] if main is robotlib_main
            else ["render", str(tmp_path / "x.mcap"), "--plugin", "raw", "--out",
                  str(tmp_path / "o")])
    for exc, code in ((PermissionError(13, "Permission denied", str(tmp_path / "x")), 2),
                      (OSError(5, "Input/output error"), 1)):
        def fail(*args: Any, _exc: OSError = exc, **kw: Any) -> Any:
            raise _exc

        monkeypatch.setattr(target, name, fail)
        rc, err = _run(main, capsys, *argv)
        assert rc == code and _one_line(err)


@pytest.mark.parametrize("fps", ["1e-9", "0.5", "241", "1e308"])
def test_fps_out_of_range_is_refused_up_front(fps: str, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    rc, err = _run(robotlib_main, capsys, "imitate", "--figure", "hline", "--fps", fps,
                   "--out", str(tmp_path / "o"))
    line = _one_line(err)
    assert rc == 2 and "1..240 frames per second" in line and "log_time_ns" not in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("name", ["..", ".", ".hidden", "-x", "a/b"])
def test_a_label_name_that_is_not_a_plain_name_is_refused(name: str, tmp_path: Path) -> None:
    app = _station_app(tmp_path)
    status, body = _station_call(tmp_path, "/api/label/save",
                                 {"seeds": [[3, 3, "green"]], "name": name}, app)
    assert status == 400 and b"label name" in body
    assert not (tmp_path / "labels").exists() or os.listdir(tmp_path / "labels") == []
    status, _ = _station_call(tmp_path, "/api/label/save",
                              {"seeds": [[3, 3, "green"]], "name": "ok.1"}, app)
    assert status == 200 and sorted(os.listdir(tmp_path / "labels")) == ["ok.1.png",
                                                                          "ok.1_image.png"]


@pytest.mark.parametrize("command", ["station render", "robotlib imitate"])
def test_a_symlinked_out_folder_is_refused_everywhere(command: str, tmp_path: Path, a_log: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "elsewhere"
    target.mkdir()
    out = tmp_path / "out"
    out.symlink_to(target)
    if command == "station render":
        rc, err = _run(station_main, capsys, "render", str(a_log), "--plugin", "raw", "--out",
                       str(out))
    else:
        rc, err = _run(robotlib_main, capsys, "imitate", *FAST, "--out", str(out))
    assert rc == 2 and "symbolic link" in _one_line(err)
    assert out.is_symlink() and os.listdir(target) == []


def test_slow_senders_are_closed_and_the_page_stays_responsive() -> None:
    """200 sockets that each trickle a byte of a request every 0.3 s (never silent long
    enough for the idle timeout) while normal requests are answered within 1 s; with a
    request deadline of 1.5 s every trickler is closed within a few seconds. 127.0.0.1 only;
    every socket has a timeout, so the test stops by itself."""
    from station.http import HttpServer

    def app(environ: dict[str, Any], start_response: Any) -> list[bytes]:
        start_response("200 OK", [("Content-Type", "text/plain")])
        return [b"ok"]

    server = HttpServer(app, 0, "127.0.0.1", request_deadline_s=1.5, cleanup_interval_s=0.25)
    server.start()
    port = server.port
    slow = [socket.create_connection(("127.0.0.1", port), timeout=5) for _ in range(200)]
    request = f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nX-Slow: {'a' * 40}\r\n\r\n".encode()
    stop = threading.Event()

    def trickle() -> None:
        k = 0
        while not stop.is_set() and k < len(request) - 4:
            for s in slow:
                try:
                    s.send(request[k:k + 1])
                except OSError:
                    pass
            k += 1
            stop.wait(0.3)

    t = threading.Thread(target=trickle, daemon=True)
    t.start()
    try:
        worst_s = 0.0
        for _ in range(5):
            t0 = time.perf_counter()
            with socket.create_connection(("127.0.0.1", port), timeout=5) as c:
                c.sendall(f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
                          "Connection: close\r\n\r\n".encode())
                answer = c.recv(4096)
            worst_s = max(worst_s, time.perf_counter() - t0)
            assert answer.startswith(b"HTTP/1.1 200")
            time.sleep(0.2)  # spread the probes over the tricklers' lifetime (wall clock)
        assert worst_s < 1.0, worst_s
        deadline = time.monotonic() + 8.0
        closed = 0
        for s in slow:
            s.settimeout(max(0.1, deadline - time.monotonic()))
            try:
                closed += s.recv(1) == b""
            except ConnectionResetError:
                closed += 1
            except TimeoutError:
                pass
        assert closed == len(slow) and server.slow_closed >= len(slow)
    finally:
        stop.set()
        t.join(5)
        for s in slow:
            s.close()
        server.shutdown()


def test_the_web_labeler_never_replaces_a_saved_label_unasked(tmp_path: Path) -> None:
    app = _station_app(tmp_path)
    seeds = {"seeds": [[3, 3, "green"]], "name": "kept"}
    assert _station_call(tmp_path, "/api/label/save", seeds, app)[0] == 200
    saved = {p.name: p.read_bytes() for p in (tmp_path / "labels").iterdir()}
    (tmp_path / "labels" / "kept.png").write_bytes(b"labelled by hand")
    status, body = _station_call(tmp_path, "/api/label/save", seeds, app)
    assert status == 400 and b"exists" in body
    assert (tmp_path / "labels" / "kept.png").read_bytes() == b"labelled by hand"
    assert (tmp_path / "labels" / "kept_image.png").read_bytes() == saved["kept_image.png"]
    status, _ = _station_call(tmp_path, "/api/label/save", {**seeds, "overwrite": True}, app)
    assert status == 200
    assert (tmp_path / "labels" / "kept.png").read_bytes() == saved["kept.png"]
    status, body = _station_call(tmp_path, "/api/label/save", {**seeds, "overwrite": "yes"},
                                 app)
    assert status == 400 and b"overwrite" in body


def test_view_never_replaces_a_picture_unasked(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "view.png"
    rc, _ = _run(robotlib_main, capsys, "view", "--out", str(out))
    assert rc == 0 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out.write_bytes(b"a picture kept by hand")
    rc, err = _run(robotlib_main, capsys, "view", "--out", str(out))
    assert rc == 2 and str(out) in _one_line(err)
    assert out.read_bytes() == b"a picture kept by hand"
    rc, _ = _run(robotlib_main, capsys, "view", "--out", str(out), "--force")
    assert rc == 0 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["view.png"]  # nothing left beside
    link = tmp_path / "link.png"
    link.symlink_to(tmp_path / "elsewhere.png")
    rc, err = _run(robotlib_main, capsys, "view", "--out", str(link), "--force")
    assert rc == 2 and "link" in _one_line(err) and not (tmp_path / "elsewhere.png").exists()

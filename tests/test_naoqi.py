"""The NAOqi path (DESIGN.md §17) over the real protocol: `robotlib naoqi-sim` in a subprocess
on a free 127.0.0.1 port, driven by the real `qi` client: a plain NAOqi client script, the
live imitation end to end, and the faults (a wrong URL, the robot killed, Ctrl-C while
drawing, a throttled camera)."""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from robotlib.backends.naoqi_client import (
    CONNECT_TIMEOUT_S,
    NaoqiRobot,
    check_url,
    tighter_limits,
)
from robotlib.common.errors import BadInput
from robotlib.pipeline.live import (
    REGISTRATION_FRAMES,
    REST_HOLD_S,
    EndFinder,
    LiveCamera,
    at_rest,
)
from robotlib.pipeline.records import Observation, PerceivedFrame
from robotlib.robots import load_robot

ROOT = Path(__file__).resolve().parents[1]
PLAIN_CLIENT = Path(__file__).with_name("naoqi_plain_client.py")


def env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def _load_tool() -> Any:
    """tools/naoqi_compare.py, whose `SimRobot` runs the simulated Nao for the tests too."""
    spec = importlib.util.spec_from_file_location("naoqi_compare", ROOT / "tools/naoqi_compare.py")
    assert spec is not None and spec.loader is not None
    module = sys.modules.setdefault("naoqi_compare", importlib.util.module_from_spec(spec))
    if not hasattr(module, "SimRobot"):
        spec.loader.exec_module(module)
    return module


Sim = _load_tool().SimRobot  # `robotlib naoqi-sim` in a subprocess; ``url`` once it listens


@pytest.fixture(scope="module")
def sim_circle(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    sim = Sim(("--figure", "circle", "--speed", "4"), tmp_path_factory.mktemp("sim") / "sim.log")
    yield sim
    sim.stop()


@pytest.fixture
def sim_hline(tmp_path: Path) -> Iterator[Any]:
    # 56 frames: the shortest figure
    sim = Sim(("--figure", "hline", "--speed", "4"), tmp_path / "sim.log")
    yield sim
    sim.stop()


def robotlib(*args: str, timeout_s: float = 600.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "robotlib.cli", *args], capture_output=True,
                          text=True, env=env(), timeout=timeout_s)


def errors(stderr: str) -> list[str]:
    """stderr without libqi's own start-up warning."""
    return [line for line in stderr.splitlines() if line.strip() and
            "qi.path.sdklayout" not in line and not line.startswith("[W]")]


def qi_call(url: str, service: str, method: str, *args: object) -> object:
    """One NAOqi call from a fresh session (the test's own view of the robot)."""
    robot = NaoqiRobot(url)
    try:
        return robot.call(service, method, *args)
    finally:
        robot.close()


# --- no robot needed ---------------------------------------------------------------------------

def test_a_url_must_be_tcp_host_port():
    assert check_url("tcp://nao.local:9559") == "tcp://nao.local:9559"
    for bad in ("nao.local:9559", "tcp://nao.local", "http://nao:9559", "tcp://nao:70000"):
        with pytest.raises(BadInput):
            check_url(bad)


def test_the_tighter_of_the_robots_and_the_descriptions_limits():
    arm = load_robot("nao").arm("right")
    ours = np.asarray(arm.limits)
    reported = [[lo - 0.1, hi - 0.2, 8.0, 1.0] for lo, hi in ours]  # wider below, tighter above
    lo, hi = tighter_limits(arm, reported)
    np.testing.assert_allclose(lo, ours[:, 0], atol=1e-12)
    np.testing.assert_allclose(hi, ours[:, 1] - 0.2, atol=1e-12)
    with pytest.raises(BadInput):
        tighter_limits(arm, [[10.0, 11.0, 1.0, 1.0]] * len(ours))  # no range left
    with pytest.raises(BadInput):
        tighter_limits(arm, reported[:2])


def _frame(stick_deg: tuple[float, float, float, float] | None) -> PerceivedFrame:
    stick = np.full(4, np.nan) if stick_deg is None else np.radians(stick_deg)
    return PerceivedFrame(stick, "ok" if stick_deg is not None else "missing")


def test_the_end_of_a_live_demonstration_is_the_arm_back_at_rest():
    down, out = (-90.0, 0.0, -90.0, 0.0), (-20.0, 40.0, 60.0, 40.0)
    assert at_rest(np.radians(down)) and not at_rest(np.radians(out))
    assert not at_rest(np.full(4, np.nan))
    fps = 15
    finder = EndFinder(LiveCamera(fps), duration_s=None)
    hold = int(np.ceil(REST_HOLD_S * fps))
    # at rest before moving (the registration is over at 10): not the end
    seq = [down] * 15 + [out] * 30 + [None] * 3 + [down] * (hold + 5)
    ended = next(i for i, s in enumerate(seq)
                 if finder(Observation(i, "demonstration"), _frame(s)))
    assert ended == 48 + hold - 1
    assert finder.end == 48  # the demonstration: every frame before the rest that ended it


def test_a_duration_ends_the_demonstration():
    finder = EndFinder(LiveCamera(15), duration_s=2.0)
    i = 0
    while not finder(Observation(i, "demonstration"), _frame((-20.0, 40.0, 60.0, 40.0))):
        i += 1
    assert i == 29 and finder.end == 30


def test_a_url_that_does_not_answer_is_bad_input_within_5_s():
    with socket.socket() as mute:  # accepts connections, never speaks
        mute.bind(("127.0.0.1", 0))
        mute.listen(1)
        url = f"tcp://127.0.0.1:{mute.getsockname()[1]}"
        t0 = time.monotonic()
        with pytest.raises(BadInput, match="no NAOqi robot answers"):
            NaoqiRobot(url)
        assert time.monotonic() - t0 < 5.0
    assert CONNECT_TIMEOUT_S < 5.0


def test_a_wrong_url_is_exit_2_and_one_line(tmp_path):
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    r = robotlib("imitate", "--figure", "circle", "--robot-url", f"tcp://127.0.0.1:{port}",
                 "--out", str(tmp_path / "out"))
    assert r.returncode == 2
    assert len(errors(r.stderr)) == 1 and "no NAOqi robot answers" in r.stderr
    assert not (tmp_path / "out").exists()
    r = robotlib("imitate", "--figure", "circle", "--dry-run", "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "--dry-run needs --robot-url" in r.stderr


# --- against the simulated robot ------------------------------------------------------------

def test_a_plain_naoqi_client_sees_the_camera_and_moves_the_arm(sim_circle):
    # the client script imports qi only: run it without our code on its path
    r = subprocess.run([sys.executable, str(PLAIN_CLIENT), sim_circle.url],
                       capture_output=True, text=True, timeout=120,
                       env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"},
                       cwd=PLAIN_CLIENT.parent.parent.parent)
    assert r.returncode == 0, r.stderr[-2000:]
    seen = json.loads(r.stdout.strip().splitlines()[-1])
    assert (seen["width"], seen["height"], seen["layers"], seen["colour_space"]) == \
        (320, 240, 2, 9)
    assert seen["bytes"] == 320 * 240 * 2
    left, top, right, bottom = seen["fov_rad"]
    camera = load_robot("nao").description.cameras["top"]
    assert np.degrees(left - right) == pytest.approx(camera.hfov_deg, abs=0.01)
    assert np.degrees(top - bottom) == pytest.approx(camera.vfov_deg, abs=0.01)
    assert seen["found"] == [0.0, 0.0, 0.0, 0.0]  # a Nao wakes with its motors off
    assert seen["before"][0] == pytest.approx(1.45, abs=0.02)
    assert seen["after"][0] == pytest.approx(0.6, abs=0.03)  # moved, to within 2 deg
    # the other joints held
    np.testing.assert_allclose(seen["after"][1:], seen["before"][1:], atol=0.03)
    # and the stiffness as the client left it
    assert qi_call(sim_circle.url, "ALMotion", "getStiffnesses", "RArm") == [0.0] * 4


def test_a_dry_run_moves_nothing(sim_circle, tmp_path):
    before = qi_call(sim_circle.url, "ALMotion", "getAngles", "RArm", True)
    r = robotlib("imitate", "--figure", "circle", "--robot-url", sim_circle.url, "--dry-run",
                 "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "camera 320x240 YUV422" in r.stdout and "nothing moved" in r.stdout
    after = qi_call(sim_circle.url, "ALMotion", "getAngles", "RArm", True)
    np.testing.assert_allclose(after, before, atol=0.005)
    assert not (tmp_path / "out").exists()


def test_record_a_live_demonstration(sim_circle, tmp_path):
    from robotlib.log import LogReader, topics

    log = tmp_path / "live.mcap"
    r = robotlib("record", "--figure", "circle", "--robot-url", sim_circle.url, "--duration",
                 "2", "--out", str(log))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "30 frames" in r.stdout
    with LogReader(log) as reader:
        seqs = [m.data["seq"] for m in reader.messages((topics.FRAME,))]
    # 2 s at 15 fps, in order, by the robot's timestamps (a frame may be lost on the link)
    assert seqs == sorted(set(seqs)) and set(seqs) <= set(range(30)) and len(seqs) >= 25


def test_a_figure_end_to_end_through_naoqi(sim_hline, tmp_path):
    from robotlib.backends.naoqi_client import REST_RAD
    from robotlib.log import LogReader, topics

    out = tmp_path / "out"
    r = robotlib("imitate", "--figure", "hline", "--robot-url", sim_hline.url,
                 "--out", str(out), timeout_s=900)
    assert r.returncode == 0, r.stderr[-3000:]
    m = json.loads((out / "metrics.json").read_text())
    assert m["config"]["backend"] == "naoqi" and m["config"]["robot_url"] == sim_hline.url
    assert m["robot"]["simulated"] and m["robot"]["speed_fraction"] == pytest.approx(0.2)
    assert m["drawing"]["source"] == "ink"
    assert m["drawing"]["demo_class"] == "hline" and m["drawing"]["robot_class"] == "hline"
    # the end found online: the script's 56 frames (one more if the first at rest was lost)
    assert 56 <= m["frames"]["total"] <= 57 and m["frames"]["demonstration"] == 31
    assert m["perception"]["stick_error_deg"]["overall"]["mean"] < 2.0  # in-process: 0.4
    assert m["reproduction"]["targets_reached"] == m["reproduction"]["targets"]
    with LogReader(out / "perception.mcap") as reader:  # the frames, at the robot's times
        times = [msg.log_time_ns for msg in reader.messages((topics.FRAME,))]
    assert len(times) >= m["robot"]["camera"]["frames_received"] >= 40
    assert np.all(np.diff(times) > 0)
    # the arm rested and its stiffness given back as found
    assert qi_call(sim_hline.url, "ALMotion", "getStiffnesses", "RArm") == [0.0] * 4
    q = qi_call(sim_hline.url, "ALMotion", "getAngles", "RArm", True)
    np.testing.assert_allclose(q, REST_RAD, atol=0.05)


def kill_the_robot_during(sim: Any, out: Path, ready: Callable[[], bool], deadline_s: float,
                          poll_s: float, after_s: float = 0.0) -> tuple[int, str]:
    """The circle imitated live on ``sim`` into ``out``; the robot killed ``after_s`` after
    ``ready()`` (polled every ``poll_s``, for at most ``deadline_s``): the job's exit code and
    stderr."""
    job = subprocess.Popen([sys.executable, "-m", "robotlib.cli", "imitate", "--figure",
                            "circle", "--robot-url", sim.url, "--out", str(out)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env())
    try:
        deadline = time.monotonic() + deadline_s
        while time.monotonic() < deadline and not ready():
            time.sleep(poll_s)
        time.sleep(after_s)
        sim.proc.kill()
        sim.proc.wait()
        _, stderr = job.communicate(timeout=120)
    finally:
        sim.stop()
        if job.poll() is None:
            job.kill()
    return job.returncode, stderr


@pytest.mark.slow
def test_the_robot_killed_mid_demonstration_is_exit_1_and_the_log_kept(tmp_path):
    from robotlib.log import LogReader, topics

    sim = Sim(("--figure", "circle", "--speed", "4"), tmp_path / "sim.log")
    out = tmp_path / "out"

    def into_the_demonstration() -> bool:
        taken = qi_call(sim.url, "ALMemory", "getData", "RobotlibSim/FramesTaken")
        return isinstance(taken, int) and taken >= 60

    returncode, stderr = kill_the_robot_during(sim, out, into_the_demonstration, 300.0, 0.5)
    assert returncode == 1
    lines = errors(stderr)
    assert len(lines) == 1 and "connection to the robot was lost" in lines[0]
    kept = tmp_path / "out-perception.mcap.partial"
    assert kept.is_file() and not out.exists()
    with LogReader(kept) as reader:  # readable: every closed chunk, frames among them
        frames = list(reader.messages((topics.FRAME,)))
    assert len(frames) >= 10


@pytest.mark.slow
def test_the_robot_killed_mid_drawing_is_exit_1_and_the_arms_last_state_logged(tmp_path):
    from robotlib.log import LogReader, topics

    sim = Sim(("--figure", "circle"), tmp_path / "sim.log")  # real time: drawing takes seconds

    def drawing() -> bool:  # the stiffness is on
        return qi_call(sim.url, "ALMotion", "getStiffnesses", "RArm") == [1.0] * 4

    returncode, stderr = kill_the_robot_during(sim, tmp_path / "out", drawing, 900.0, 0.2,
                                               after_s=1.5)
    assert returncode == 1, stderr[-2000:]
    lines = errors(stderr)
    assert len(lines) == 1 and "connection to the robot was lost" in lines[0]
    with LogReader(tmp_path / "out-perception.mcap.partial") as reader:
        states = list(reader.messages((topics.JOINT_STATE,)))
    assert len(states) == 1 and len(states[0].data["positions_rad"]) == 4


@pytest.mark.slow
def test_ctrl_c_mid_drawing_stops_the_arm_and_gives_the_stiffness_back(tmp_path):
    sim = Sim(("--figure", "circle", "--speed", "4"), tmp_path / "sim.log")
    try:
        job = subprocess.Popen([sys.executable, "-m", "robotlib.cli", "imitate", "--figure",
                                "circle", "--robot-url", sim.url, "--out",
                                str(tmp_path / "out")], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=env())
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline:  # drawing: the stiffness is on
            if qi_call(sim.url, "ALMotion", "getStiffnesses", "RArm") == [1.0] * 4:
                break
            time.sleep(0.3)
        time.sleep(1.0)
        job.send_signal(signal.SIGINT)
        _, stderr = job.communicate(timeout=120)
        assert job.returncode == 130, stderr[-2000:]
        assert qi_call(sim.url, "ALMotion", "getStiffnesses", "RArm") == [0.0] * 4
        q = np.array(qi_call(sim.url, "ALMotion", "getAngles", "RArm", True))
        from robotlib.backends.naoqi_client import REST_RAD

        np.testing.assert_allclose(q, REST_RAD, atol=0.05)  # rested
    finally:
        sim.stop()


@pytest.mark.slow
def test_a_throttled_camera_loses_frames_and_perception_goes_on(tmp_path):
    sim = Sim(("--figure", "circle", "--speed", "4", "--throttle-fps", "5"), tmp_path / "sim.log")
    out = tmp_path / "out"
    try:
        r = robotlib("imitate", "--figure", "circle", "--robot-url", sim.url, "--duration",
                     "8", "--out", str(out), timeout_s=900)
    finally:
        sim.stop()
    assert r.returncode == 0, r.stderr[-3000:]
    m = json.loads((out / "metrics.json").read_text())
    cam = m["robot"]["camera"]
    assert cam["frames_received"] + cam["frames_lost"] == m["frames"]["total"] == 120
    # 5 of every 15 frames served: two thirds lost, give or take the ends
    assert cam["frames_lost"] == pytest.approx(80, abs=3)
    # perceived as lost in their places (as registering within the registration), and the
    # frames between them perceived
    assert m["frames"]["status"]["lost"] >= cam["frames_lost"] - REGISTRATION_FRAMES
    assert m["frames"]["status"]["ok"] >= 30


def test_naoqi_sim_bad_options_are_exit_2_and_one_line():
    r = robotlib("naoqi-sim", "--figure", "circle", "--speed", "0")
    assert r.returncode == 2 and len(errors(r.stderr)) == 1 and "--speed" in r.stderr
    r = robotlib("naoqi-sim", "--figure", "circle", "--listen", "nowhere")
    assert r.returncode == 2 and len(errors(r.stderr)) == 1 and "--listen" in r.stderr

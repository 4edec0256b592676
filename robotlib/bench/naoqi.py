"""`robotlib bench naoqi`: the NAOqi path measured against the simulated Nao (`robotlib
naoqi-sim`, started here in a subprocess on a free 127.0.0.1 port, in real time): at 15 and
30 fps, each frame perceived as it arrives (as `imitate --robot-url` watches) for a set
number of the robot's seconds, then

- the frame's age when perceived: from when the robot took it (the simulated robot's
  wall-clock time of each frame, from its ground truth) to the end of its perception, median
  and p95, ms;
- the frames lost: numbers the robot's timestamps skipped;
- the simulated robot's clock against the wall clock (it runs slow where the world cannot
  render at the camera's rate);
- the command round trip: ``ALMotion.getAngles(names, True)`` and ``setAngles``, median and p95.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from robotlib.backends import naoqi_api as api
from robotlib.backends.naoqi_client import NaoqiCamera, NaoqiRobot
from robotlib.common.errors import RuntimeFailure
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.live import (
    REGISTRATION_FRAMES,
    EndFinder,
    LiveCamera,
    live_observations,
    warm_up,
)
from robotlib.pipeline.watch import perceive
from robotlib.robots import load_robot
from vision.colour_table import ColourTable

ROOT = Path(__file__).resolve().parents[2]
SIM_START_S = 120.0  # the simulated robot's start on a busy machine
ROUND_TRIPS = 200


def _spread_ms(seconds: list[float]) -> dict[str, float] | None:
    v = np.array(seconds, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return None
    return {"median": float(np.median(v) * 1e3), "p95": float(np.percentile(v, 95) * 1e3),
            "n": int(v.size)}


class _Sim:
    def __init__(self, fps: int) -> None:
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "robotlib.cli", "naoqi-sim", "--figure", "circle",
             "--listen", "tcp://127.0.0.1:0", "--fps", str(fps)], stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL, text=True, env=env)
        assert self.proc.stdout is not None
        deadline = time.monotonic() + SIM_START_S
        self.url = ""
        while time.monotonic() < deadline and not self.url:
            line = self.proc.stdout.readline()
            if not line:
                break
            if "listening on " in line:
                self.url = line.split("listening on ")[1].strip()
        if not self.url:
            self.close()
            raise RuntimeFailure("robotlib naoqi-sim did not start")

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def bench_rate(fps: int, table: ColourTable, seconds: float) -> dict[str, Any]:
    """One rate: watch ``seconds`` of the robot's time, perceiving every frame."""
    sim = _Sim(fps)
    try:
        robot = NaoqiRobot(sim.url)
        try:
            config = ImitationConfig(figure="circle", fps=float(fps))
            spec = load_robot(config.robot).description.cameras["top"]
            counts = LiveCamera(fps)
            finder = EndFinder(counts, duration_s=seconds)
            wall0 = time.monotonic()
            camera = NaoqiCamera(robot, spec, fps)
            warm_up(config, table, camera)
            observations = live_observations(camera, counts)
            try:
                perceive(observations, config, REGISTRATION_FRAMES, table, until=finder)
            finally:
                observations.close()
            wall_s = time.monotonic() - wall0
            taken = {int(r[0]): float(r[2]) for r in robot.memory(api.SIM_TRUTH) or ()}
            ages = [counts.perceived_s[k] - taken[k] for k in counts.perceived_s if k in taken]
            stamps = sorted(counts.stamps_s.items())
            robot_s = stamps[-1][1] - stamps[0][1] if len(stamps) > 1 else 0.0
            names = list(load_robot(config.robot).arm("right").joint_names)
            get_s, set_s = [], []
            q = robot.call(api.MOTION, "getAngles", names, True)
            for _ in range(ROUND_TRIPS):
                t0 = time.perf_counter()
                q = robot.call(api.MOTION, "getAngles", names, True)
                get_s.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                robot.call(api.MOTION, "setAngles", names, q, 0.1)  # where it is: no motion
                set_s.append(time.perf_counter() - t0)
        finally:
            robot.close()
    finally:
        sim.close()
    n = finder.end or 0
    return {"fps": fps, "robot_seconds": seconds, "frames": n,
            "frames_received": counts.received, "frames_lost": counts.lost,
            "lost_fraction": counts.lost / n if n else None,
            "frame_age_ms": _spread_ms(ages),
            "robot_clock_per_wall_s": robot_s / wall_s if wall_s > 0 else None,
            "polls": camera.polls,
            "get_angles_ms": _spread_ms(get_s), "set_angles_ms": _spread_ms(set_s)}


def run_naoqi_bench(table: ColourTable, seconds: float = 8.0) -> dict[str, Any]:
    """Both camera rates (see the module doc)."""
    return {"rates": [bench_rate(fps, table, seconds) for fps in api.CAMERA_RATES_FPS],
            "load_average": list(os.getloadavg()), "cores": os.cpu_count()}

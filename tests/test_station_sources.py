"""Log sources, paced replay (with a fake clock: no sleeping) and the interactive player."""

from __future__ import annotations

from pathlib import Path

import pytest

from robotlib.common.errors import BadInput
from robotlib.log import topics
from robotlib.log.synthetic import write_log
from station.protocol import Message
from station.sources import LogSource, Player, frame_steps, paced


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0
        self.waits: list[float] = []

    def __call__(self) -> float:
        return self.t

    def wait(self, s: float) -> None:
        self.waits.append(s)
        self.t += s


@pytest.fixture()
def log(tmp_path: Path) -> tuple[Path, list]:
    written, _ = write_log(tmp_path / "a.mcap", 12, seed=4)
    return tmp_path / "a.mcap", written


def test_log_source_yields_the_log_in_order(log) -> None:  # type: ignore[no-untyped-def]
    path, written = log
    with LogSource(path) as src:
        got = list(src)
        assert src.recovery is None
    assert [(m.topic, m.log_time_ns) for m in got] == [(t, ns) for t, _, ns in written]
    with LogSource(path, topics=["/vision/stick_figure"]) as src:
        assert {m.topic for m in src} == {"/vision/stick_figure"}


def test_log_source_bad_input(tmp_path: Path) -> None:
    with pytest.raises(BadInput, match="not found"):
        LogSource(tmp_path / "missing.mcap")
    (tmp_path / "x.mcap").write_bytes(b"not a log at all")
    with pytest.raises(BadInput):
        LogSource(tmp_path / "x.mcap")


def test_paced_replays_at_recorded_speed(log) -> None:  # type: ignore[no-untyped-def]
    path, written = log
    for speed in (1.0, 4.0):
        clock = FakeClock()
        with LogSource(path) as src:
            out = []
            for m in paced(src, speed, clock, clock.wait):
                out.append((m.log_time_ns, clock.t))
        t0_log, t0_wall = out[0]
        for t_log, t_wall in out:  # each message no earlier than due, and never late here
            assert t_wall == pytest.approx(t0_wall + (t_log - t0_log) / 1e9 / speed, abs=1e-9)
        span = (written[-1][2] - written[0][2]) / 1e9
        assert sum(clock.waits) == pytest.approx(span / speed)
    clock = FakeClock()
    with LogSource(path) as src:
        assert len(list(paced(src, None, clock, clock.wait))) == len(written)
    assert clock.waits == []


def test_frame_steps_group_each_frame_with_what_follows(log) -> None:  # type: ignore
    path, _ = log
    with LogSource(path) as src:
        steps = list(frame_steps(src))
    assert len(steps) == 12
    for i, step in enumerate(steps):
        assert step[0].topic == "/camera/frame" and step[0].data["seq"] == i
        assert sum(m.topic == "/camera/frame" for m in step) == 1
        assert len(step) == len(topics.NAMES)  # the synthetic log has every topic per frame


def test_player_pause_step_play(log) -> None:  # type: ignore[no-untyped-def]
    path, written = log
    clock = FakeClock()
    with LogSource(path) as src:
        p = Player(iter(src), speed=1.0, paused=True, clock=clock)
        assert p.poll() == []
        p.step()
        first = p.poll()
        assert [m.topic for m in first][0] == "/camera/frame" and len(first) == len(topics.NAMES)
        assert p.poll() == []  # paused again after the step
        p.step(2)
        assert len(p.poll()) == 2 * len(topics.NAMES)
        p.play()
        now = p.poll()  # due at once: the first message after play anchors the clock
        assert len(now) >= 1 and all(m.log_time_ns == now[0].log_time_ns for m in now)
        clock.t += 1.0 / 15 + 1e-5  # a frame period later: the next frame is due
        nxt = p.poll()
        assert sum(m.topic == "/camera/frame" for m in nxt) == 1
        p.set_speed(None)  # as fast as possible: the rest at once
        rest = p.poll()
        assert p.delivered == len(written) and p.poll() == []
        assert p.finished and len(first) + 2 * len(topics.NAMES) + len(now) + len(nxt) + len(rest) \
            == len(written)


def test_player_over_a_live_callable_never_finishes() -> None:
    queue = [Message("/controller/state", 5, {"state": "a"})]
    p = Player(lambda: queue.pop() if queue else None)
    assert [m.data["state"] for m in p.poll()] == ["a"]
    assert p.poll() == [] and not p.finished
    queue.append(Message("/controller/state", 6, {"state": "b"}))
    assert [m.data["state"] for m in p.poll()] == ["b"]

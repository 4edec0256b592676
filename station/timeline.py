"""The station's timeline over a log: positions, frames, and the state at a position.

A *position* is an absolute log time (ns); the state at a position is what the plugins show
after consuming every message with ``log time <= position``, chosen so that a frame is always
shown whole (`Timeline` says where frame k and time t fall). `seek` puts freshly made plugins
into the state at a position by replaying every message of their topics from the log start, so
a plugin needs no seek code of its own; `Seeker` (what the page uses) keeps keyframes on the
way so that a later seek starts from the nearest one. Its speed is in the README.
"""

from __future__ import annotations

import bisect
import copy
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from robotlib.common.errors import BadInput
from robotlib.log import topics
from station.plugins import Plugin, PluginHost
from station.protocol import Message
from station.sources import LogSource

#: The largest time a seek accepts, in seconds: a log's times are signed 64-bit nanoseconds (MCAP).
MAX_TIME_S = (2**63 - 1) / 1e9


@dataclass(frozen=True)
class Timeline:
    """The frame times and extent of a log (absolute ns).

    - **frame k** (0-based, in the log's order) is the end of its step: just before frame k+1, or
      the end of the log for the last frame. It is where stepping k+1 times from the start lands.
    - **time t** (seconds from the log start) snaps to the end of the step of the frame shown at t,
      the last frame at or before t. In the last frame's step (e.g. a run's execution, logged after
      the last frame) it is t itself, but at least one frame period after that frame.
    """

    start_ns: int
    end_ns: int
    frame_times_ns: tuple[int, ...]

    @classmethod
    def of(cls, source: LogSource) -> Timeline:
        info = source.info
        if info.start_ns is None or info.end_ns is None:
            raise BadInput(f"{source.path}: the log has no messages")
        return cls(info.start_ns, info.end_ns, tuple(info.frame_times_ns))

    @property
    def n_frames(self) -> int:
        return len(self.frame_times_ns)

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) / 1e9

    @property
    def period_ns(self) -> int:
        """The median frame period (1/15 s if the log has fewer than two frames)."""
        t = self.frame_times_ns
        if len(t) < 2:
            return round(1e9 / 15)
        gaps = sorted(b - a for a, b in zip(t, t[1:], strict=False))
        return max(1, gaps[len(gaps) // 2])

    def frame_at(self, position_ns: int) -> int | None:
        """Index of the last frame at or before ``position_ns`` (None before the first)."""
        k = bisect.bisect_right(self.frame_times_ns, position_ns) - 1
        return None if k < 0 else k

    def position_of_frame(self, k: int) -> int:
        if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < self.n_frames:
            raise BadInput(f"frame must be an integer in 0..{self.n_frames - 1}, got {k!r}"[:120])
        if k + 1 < self.n_frames:
            return self.frame_times_ns[k + 1] - 1
        return self.end_ns

    def position_of_time(self, t_s: float) -> int:
        """The position shown at ``t_s`` seconds from the log start (`Timeline`)."""
        if isinstance(t_s, bool) or not isinstance(t_s, int | float) or not t_s == t_s \
                or t_s in (float("inf"), float("-inf")):
            raise BadInput(f"a time is a finite number of seconds, got {t_s!r}"[:120])
        if t_s < 0:
            raise BadInput(f"a time is >= 0 seconds from the log start, got {t_s}")
        if t_s > MAX_TIME_S:
            raise BadInput(f"a time is at most {MAX_TIME_S:.3g} s from the log start (a log's "
                           f"times are 64-bit nanoseconds), got {t_s:g}")
        t_ns = min(self.end_ns, self.start_ns + round(t_s * 1e9))
        k = self.frame_at(t_ns)
        if k is None:
            return t_ns
        if k + 1 < self.n_frames:
            return self.frame_times_ns[k + 1] - 1
        return min(self.end_ns, max(t_ns, self.frame_times_ns[k] + self.period_ns - 1))

    def relative_s(self, position_ns: int) -> float:
        return (position_ns - self.start_ns) / 1e9


def state_messages(source: LogSource, host: PluginHost, timeline: Timeline,
                   position_ns: int) -> Iterator[Message]:
    """The messages that put freshly reset plugins into the state at ``position_ns``: every
    message of their topics from the log start up to it."""
    return source.between(host.topics, None, position_ns + 1)


def seek(source: LogSource, host: PluginHost, timeline: Timeline, position_ns: int) -> int:
    """Reset ``host``'s plugins and replay them into the state at ``position_ns``; returns the
    number of messages replayed."""
    host.reset()
    n = 0
    for m in state_messages(source, host, timeline, position_ns):
        host.dispatch(m)
        n += 1
    return n


_PLAIN = (list, dict, set, bytearray, np.ndarray)


def snapshot(plugins: dict[str, Plugin]) -> dict[str, Plugin]:
    """Copies of the plugins whose containers (lists, dicts, sets, arrays) are their own, and
    whose other attributes (a robot model, a colour table, a message) are shared: plugins only
    ever replace those, never change them. Raises whatever copying a plugin raises."""
    out = {}
    for name, p in plugins.items():
        c = copy.copy(p)
        for k, v in vars(p).items():
            if isinstance(v, _PLAIN):
                setattr(c, k, copy.deepcopy(v))
        out[name] = c
    return out


class Seeker:
    """Seeks with keyframes: while it replays, it keeps a snapshot of the plugins every
    ``interval`` of log time (at the start of a frame's step), and a later seek starts from
    the nearest snapshot before its position instead of from the log start. So a seek costs at
    most one interval of replay once the log has been seen up to there. At most `MAX_KEYFRAMES`
    snapshots; a plugin that cannot be copied turns them off (seeks then replay from the start,
    and are still exact)."""

    MAX_KEYFRAMES = 32
    MIN_INTERVAL_NS = 2_000_000_000

    def __init__(self, source: LogSource, host: PluginHost, timeline: Timeline) -> None:
        self.source, self.host, self.timeline = source, host, timeline
        self.interval_ns = max(self.MIN_INTERVAL_NS,
                               (timeline.end_ns - timeline.start_ns) // self.MAX_KEYFRAMES + 1)
        self.keyframes: dict[int, dict[str, Plugin]] = {}  # position -> plugins at it
        self.enabled = True
        self.replayed = 0  # messages replayed by the last seek

    def seek(self, position_ns: int) -> Iterator[Message]:
        """Put the host's plugins into the state at ``position_ns``; yields every message it
        replays (the caller may watch them, e.g. for the last camera frame)."""
        tl, host = self.timeline, self.host
        before = [k for k in self.keyframes if k <= position_ns]
        if before:
            start = max(before)
            host.plugins = snapshot(self.keyframes[start])
            host.set_log_start(host.log_start_ns)
            lo: int | None = start + 1
        else:
            host.reset()
            lo = None
        nxt = tl.start_ns + self.interval_ns * (1 + ((lo or tl.start_ns) - tl.start_ns)
                                                // self.interval_ns)
        n = 0
        for m in self.source.between(host.topics, lo, position_ns + 1):
            if self.enabled and m.topic == topics.FRAME and m.log_time_ns >= nxt:
                key = m.log_time_ns - 1  # the state just before this frame's step
                if key not in self.keyframes and len(self.keyframes) < self.MAX_KEYFRAMES:
                    try:
                        self.keyframes[key] = snapshot(host.plugins)
                    except Exception:  # noqa: BLE001 - a plugin that cannot be copied
                        self.enabled = False
                        self.keyframes.clear()
                nxt = tl.start_ns + self.interval_ns * (1 + (m.log_time_ns - tl.start_ns)
                                                        // self.interval_ns)
            host.dispatch(m)
            n += 1
            yield m
        self.replayed = n


__all__ = ["Seeker", "Timeline", "seek", "snapshot", "state_messages"]

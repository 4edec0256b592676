"""Station sources: time-ordered messages from a perception log or from the live stream.

`LogSource` reads a log (a damaged log is served up to its damage, and `recovery` says where it
stopped); `paced` replays any message iterator at recorded speed (times a factor) or as fast as
possible, with an injectable clock so that tests never sleep; `Player` is the interactive front
the web page drives (play, pause, step one camera frame, speed), over a log or the live stream;
`LiveSource` listens on 127.0.0.1 for the framed protocol of station/PROTOCOL.md sent by
`robotlib.stream.Publisher`: bad frames are counted and skipped, connections and the queue are
bounded (its docstring says how), and the oldest messages are dropped when the station is slow.
"""

from __future__ import annotations

import collections
import socket
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robotlib.common.errors import BadInput
from robotlib.log import LogReader, topics
from robotlib.log.losses import Recovery
from robotlib.log.reader import LogInfo
from station.protocol import Message, Rejections, StreamDecoder

LOOPBACK = "127.0.0.1"
RECV_BYTES = 256 * 1024


class LogSource:
    """Messages of a perception log, in log-time order (optionally some topics, a time range)."""

    def __init__(self, path: str | Path, topics: Iterable[str] | None = None,
                 start_ns: int | None = None, end_ns: int | None = None) -> None:
        path = Path(path)
        if not path.exists():
            raise BadInput(f"log not found: {path}")
        if not path.is_file():
            raise BadInput(f"log {path} is not a regular file")
        self.path = path
        try:
            self._reader = LogReader(path)
        except OSError as exc:
            raise BadInput(f"cannot read log {path}: {exc.strerror or exc}") from None
        self.topics = None if topics is None else tuple(topics)
        self.start_ns, self.end_ns = start_ns, end_ns
        self._lock = threading.Lock()

    @property
    def info(self) -> LogInfo:
        return self._reader.info

    @property
    def recovery(self) -> Recovery | None:
        return self._reader.info.recovery

    def __iter__(self) -> Iterator[Message]:
        return self.between(self.topics, self.start_ns, self.end_ns)

    def between(self, topics: Iterable[str] | None, start_ns: int | None,
                end_ns: int | None) -> Iterator[Message]:
        """Messages of ``topics`` (None: all) with ``start_ns <= log time < end_ns``. Several
        of these iterators may be read at once, from several threads: each read of the file is
        done under the source's lock."""
        it = self._reader.messages(topics, start_ns, end_ns)
        while True:
            with self._lock:
                m = next(it, None)
            if m is None:
                return
            yield Message(m.topic, m.log_time_ns, m.data)

    def close(self) -> None:
        self._reader.close()

    def __enter__(self) -> LogSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def paced(messages: Iterable[Message], speed: float | None = 1.0,
          clock: Callable[[], float] = time.monotonic,
          wait: Callable[[float], Any] = time.sleep) -> Iterator[Message]:
    """Yield messages no earlier than their recorded spacing divided by ``speed``.

    ``speed=None`` (or 0) yields as fast as possible. ``clock`` returns seconds; ``wait(s)``
    waits about ``s`` seconds (a tests passes a fake clock whose wait advances it).
    """
    if speed is not None and speed < 0:
        raise BadInput(f"replay speed must be positive, got {speed}")
    t0_log: int | None = None
    t0_wall = 0.0
    for m in messages:
        if speed:
            if t0_log is None:
                t0_log, t0_wall = m.log_time_ns, clock()
            due = t0_wall + (m.log_time_ns - t0_log) / 1e9 / speed
            delay = due - clock()
            if delay > 0:
                wait(delay)
        yield m


def frame_steps(messages: Iterable[Message]) -> Iterator[list[Message]]:
    """Group messages into steps: each step ends just before the next camera frame.

    The first step holds everything up to the second frame, so every step (except perhaps
    the first, if the log does not start with a frame) begins with a camera frame.
    """
    step: list[Message] = []
    for m in messages:
        if m.topic == topics.FRAME and any(s.topic == topics.FRAME for s in step):
            yield step
            step = []
        step.append(m)
    if step:
        yield step


# --- interactive playback -------------------------------------------------------------------

class Player:
    """Play / pause / step over a message source, for the web page.

    ``source`` is an iterator of messages from a log, replayed at ``speed`` times the recorded
    rate (``speed=None``: as fast as possible), or a callable returning the next live message
    or None (`LiveSource.get`): live messages are delivered as they come, never "finished".
    `poll` returns the messages due now. While paused nothing is returned except what `step`
    asks for: everything up to the next camera frame.
    """

    def __init__(self, source: Iterator[Message] | Callable[[], Message | None],
                 speed: float | None = 1.0, paused: bool = False,
                 clock: Callable[[], float] = time.monotonic, max_batch: int = 2000) -> None:
        live = callable(source) and not isinstance(source, Iterator)
        self._get: Callable[[], Message | None] | None = source if live else None  # type: ignore
        self._it: Iterator[Message] = iter(()) if live else source  # type: ignore[assignment]
        self._peek: Message | None = None
        self._clock = clock
        self.speed = speed
        self.paused = paused
        self.live = live
        self.finished = False
        self.max_batch = max_batch
        self._anchor: tuple[int, float] | None = None  # (log ns, wall s) of the play origin
        self._steps_wanted = 0
        self.delivered = 0
        self._lock = threading.Lock()

    def play(self) -> None:
        with self._lock:
            self.paused = False
            self._anchor = None

    def pause(self) -> None:
        with self._lock:
            self.paused = True

    def step(self, n: int = 1) -> None:
        with self._lock:
            self.paused = True
            self._steps_wanted += max(0, n)

    def restart(self, source: Iterator[Message]) -> None:
        """Go on from another iterator (after a seek); keeps paused and speed."""
        if self.live:
            raise BadInput("a live stream cannot seek")
        with self._lock:
            self._it = source
            self._peek = None
            self.finished = False
            self._anchor = None
            self._steps_wanted = 0

    def set_speed(self, speed: float | None) -> None:
        if speed is not None and speed < 0:
            raise BadInput(f"speed must be positive, got {speed}")
        with self._lock:
            self.speed = speed or None
            self._anchor = None

    def _peek_next(self) -> Message | None:
        if self._peek is None and self._get is not None:
            self._peek = self._get()
        elif self._peek is None and not self.finished:
            try:
                self._peek = next(self._it)
            except StopIteration:
                self.finished = True
        return self._peek

    def _take(self) -> Message:
        m = self._peek
        assert m is not None
        self._peek = None
        self.delivered += 1
        return m

    def poll(self) -> list[Message]:
        """The messages due now (bounded by ``max_batch``)."""
        with self._lock:
            out: list[Message] = []
            if self.paused:
                while self._steps_wanted > 0:
                    seen_frame = False
                    while len(out) < 100 * self.max_batch:
                        m = self._peek_next()
                        if m is None or (m.topic == topics.FRAME and seen_frame):
                            break
                        seen_frame |= m.topic == topics.FRAME
                        out.append(self._take())
                    self._steps_wanted -= 1
                    if self._peek is None and self.finished:
                        self._steps_wanted = 0
                return out
            now = self._clock()
            while len(out) < self.max_batch:
                m = self._peek_next()
                if m is None:
                    break
                if self.speed and not self.live:
                    if self._anchor is None:
                        self._anchor = (m.log_time_ns, now)
                    due = self._anchor[1] + (m.log_time_ns - self._anchor[0]) / 1e9 / self.speed
                    if due > now:
                        break
                out.append(self._take())
            return out


# --- the live stream ------------------------------------------------------------------------

@dataclass(frozen=True)
class LiveStats:
    """What the listener saw: connections, bytes, messages decoded, rejected (by reason),
    dropped (queue overflow), refused connections (every slot held by a publisher), evicted
    ones (displaced by a newcomer before they sent a valid frame) and timed-out ones."""

    connections: int
    open_connections: int
    refused_connections: int
    bytes_received: int
    received: int
    received_by_topic: dict[str, int]
    rejected: int
    rejected_by_reason: dict[str, int]
    recent_rejections: tuple[str, ...]
    dropped: int
    evicted_connections: int = 0
    timed_out_connections: int = 0

    def to_json(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


@dataclass(eq=False)
class _Conn:
    sock: socket.socket
    opened_s: float
    proven: bool = False  # it has delivered at least one valid frame
    closing: bool = False


class LiveSource:
    """Listener for the live stream on ``bind:port`` (127.0.0.1; port 0 picks a free one).

    Slots: at most ``max_connections`` connections are open. A connection that has delivered a
    valid frame is a *publisher* and keeps its slot until it closes or is silent for
    ``idle_timeout_s``. One that has not must deliver a valid frame within ``hello_timeout_s``
    (bytes that never make a frame do not count), and while the slots are full a newcomer
    displaces the oldest such connection. So idle or trickling sockets can never lock a real
    publisher out; only when every slot holds a publisher is a newcomer refused.

    Each connection has a reader thread and its own `StreamDecoder`; bad frames are counted and
    skipped, never fatal. Decoded messages wait in a bounded queue; when the station's consumer
    is slower than the stream the oldest are dropped and counted.
    """

    def __init__(self, port: int = 0, bind: str = LOOPBACK, max_connections: int = 8,
                 queue_size: int = 4096, idle_timeout_s: float = 60.0,
                 hello_timeout_s: float = 30.0) -> None:
        if not isinstance(port, int) or not 0 <= port < 65536:
            raise BadInput(f"port must be an int in 0..65535, got {port!r}")
        if max_connections < 1:
            raise BadInput(f"max_connections must be >= 1, got {max_connections}")
        self.bind = bind
        self.max_connections = max_connections
        self._queue: collections.deque[Message] = collections.deque(maxlen=queue_size)
        self._cond = threading.Condition()
        self._rejections = Rejections()
        self._lock = threading.Lock()
        self._by_topic: collections.Counter[str] = collections.Counter()
        self._connections = self._refused = self._bytes = self._dropped = 0
        self._evicted = self._timed_out = 0
        self._open: list[_Conn] = []
        self._idle_timeout_s = idle_timeout_s
        self._hello_timeout_s = hello_timeout_s
        self._stop = threading.Event()
        try:
            self._server = socket.create_server((bind, port), reuse_port=False, backlog=64)
        except OSError as exc:
            raise BadInput(f"cannot listen on {bind}:{port}: {exc.strerror or exc}") from None
        except OverflowError:
            raise BadInput(f"port must be an int in 0..65535, got {port!r}") from None
        self._server.settimeout(0.2)
        self.port: int = self._server.getsockname()[1]
        self._threads: list[threading.Thread] = []
        self._accept_thread = threading.Thread(target=self._accept_loop, daemon=True,
                                               name="station-listen")
        self._accept_thread.start()

    # --- consumer side -------------------------------------------------------------------
    def get(self, timeout_s: float = 0.0) -> Message | None:
        """The next message, waiting at most ``timeout_s``; None if none came."""
        with self._cond:
            if not self._queue and timeout_s > 0:
                self._cond.wait_for(lambda: bool(self._queue) or self._stop.is_set(),
                                    timeout_s)
            return self._queue.popleft() if self._queue else None

    def messages(self, timeout_s: float = 0.0) -> Iterator[Message]:
        """Messages as they arrive; stops when nothing came for ``timeout_s`` (0: at once) or
        the source is closed."""
        while not self._stop.is_set():
            m = self.get(timeout_s)
            if m is None:
                return
            yield m

    @property
    def stats(self) -> LiveStats:
        with self._lock:
            return LiveStats(self._connections, len(self._open), self._refused, self._bytes,
                             sum(self._by_topic.values()), dict(self._by_topic),
                             self._rejections.total, dict(self._rejections.by_reason),
                             tuple(self._rejections.recent), self._dropped, self._evicted,
                             self._timed_out)

    def close(self) -> None:
        self._stop.set()
        with self._cond:
            self._cond.notify_all()
        try:
            self._server.close()
        except OSError:
            pass
        self._accept_thread.join(timeout=2.0)
        for t in self._threads:
            t.join(timeout=2.0)

    def __enter__(self) -> LiveSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- network side --------------------------------------------------------------------
    @staticmethod
    def _hang_up(conn: _Conn) -> None:
        """End a connection from another thread: its reader sees the end and cleans up."""
        conn.closing = True
        try:
            conn.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass

    def _admit(self, sock: socket.socket) -> _Conn | None:
        """A slot for a new connection (displacing the oldest unproven one if need be)."""
        with self._lock:
            if len(self._open) >= self.max_connections:
                unproven = [c for c in self._open if not c.proven and not c.closing]
                if not unproven:
                    self._refused += 1
                    return None
                oldest = min(unproven, key=lambda c: c.opened_s)
                self._open.remove(oldest)
                self._evicted += 1
                self._hang_up(oldest)
            conn = _Conn(sock, time.monotonic())
            self._open.append(conn)
            self._connections += 1
            return conn

    def _accept_loop(self) -> None:
        while not self._stop.is_set():
            try:
                sock, _ = self._server.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            conn = self._admit(sock)
            if conn is None:
                sock.close()
                continue
            self._threads = [t for t in self._threads if t.is_alive()]
            t = threading.Thread(target=self._read_loop, args=(conn,), daemon=True,
                                 name="station-conn")
            self._threads.append(t)
            t.start()

    def _read_loop(self, conn: _Conn) -> None:
        decoder = _LockedDecoder(self._rejections, self._lock)
        sock = conn.sock
        sock.settimeout(0.2)
        last_data_s = time.monotonic()
        try:
            while not self._stop.is_set() and not conn.closing:
                now = time.monotonic()
                if not conn.proven and now - conn.opened_s > self._hello_timeout_s:
                    with self._lock:
                        self._timed_out += 1
                    break
                try:
                    data = sock.recv(RECV_BYTES)
                except TimeoutError:
                    if now - last_data_s > self._idle_timeout_s:
                        with self._lock:
                            self._timed_out += 1
                        break
                    continue
                except OSError:
                    break
                if not data:
                    break
                last_data_s = time.monotonic()
                with self._lock:
                    self._bytes += len(data)
                msgs = decoder.feed(data)
                if msgs:
                    conn.proven = True
                    self._deliver(msgs)
        finally:
            decoder.close()
            sock.close()
            with self._lock:
                if conn in self._open:
                    self._open.remove(conn)

    def _deliver(self, msgs: list[Message]) -> None:
        with self._cond:
            overflow = max(0, len(self._queue) + len(msgs) - (self._queue.maxlen or 0))
            self._queue.extend(msgs)
            self._cond.notify_all()
        with self._lock:
            self._dropped += overflow
            for m in msgs:
                self._by_topic[m.topic] += 1


class _LockedDecoder(StreamDecoder):
    """A connection's decoder whose rejections are shared (and counted under a lock)."""

    def __init__(self, rejections: Rejections, lock: threading.Lock) -> None:
        self._shared, self._shared_lock = rejections, lock
        super().__init__(Rejections())

    def _merge(self) -> None:
        if self.rejections.by_reason:
            with self._shared_lock:
                self._shared.by_reason.update(self.rejections.by_reason)
                self._shared.recent.extend(self.rejections.recent)
            self.rejections = Rejections()

    def feed(self, data: bytes) -> list[Message]:
        out = super().feed(data)
        self._merge()
        return out

    def close(self) -> None:
        super().close()
        self._merge()


__all__ = ["LOOPBACK", "LiveSource", "LiveStats", "LogSource", "Message", "Player", "frame_steps",
           "paced"]

"""The live stream's publisher: the controller's side of the station protocol (station/PROTOCOL.md).

A `Publisher` sends perception-log messages (the topics and schemas of `robotlib.log.schema`) to a
station listening on 127.0.0.1 while the controller runs. It never blocks and never raises for
the network: `publish` checks and encodes the message (`encode`, whose docstring has the frame
layout), then puts it in a bounded queue and returns at once. A background thread connects (and
reconnects) to the station and sends. If no station is listening, or the station reads too
slowly and the queue is full, messages are dropped and counted in `stats`; the robot keeps
going. Nothing is pickled; the station never unpickles either.
"""

from __future__ import annotations

import queue
import socket
import struct
import threading
import time
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from robotlib.common.errors import BadInput
from robotlib.log import schema as S
from robotlib.log import topics as T

MAGIC = b"IMST"
VERSION = 1
PREFIX = struct.Struct("<4sBBHIIQI")  # magic, version, flags, T, H, P, log_time_ns, crc32
PREFIX_BYTES = PREFIX.size  # 28
MAX_TOPIC_BYTES = 256
MAX_HEADER_BYTES = 1024 * 1024  # 1 MiB of JSON
MAX_PAYLOAD_BYTES = 16 * 1024 * 1024  # 16 MiB: far above any camera frame
DEFAULT_QUEUE = 256  # messages held while the station is slow


def encode(topic: str, message: Mapping[str, Any], log_time_ns: int) -> bytes:
    """One protocol frame for a checked message; raises BadInput for a message that is wrong.

    Frame layout (all integers little-endian; see station/PROTOCOL.md for the full contract)::

        0   4  magic  b"IMST"
        4   1  version (1)
        5   1  flags (0)
        6   2  topic length T (uint16)
        8   4  header length H (uint32)
        12  4  payload length P (uint32)
        16  8  log_time_ns (uint64)
        24  4  CRC-32 of the T + H + P bytes that follow
        28  T  topic, UTF-8
        ..  H  header: UTF-8 JSON object (the message; for a camera frame, its header without data)
        ..  P  payload: the camera frame's raw YUYV bytes (empty for every other topic)
    """
    T.topic(topic)
    if not isinstance(log_time_ns, int) or isinstance(log_time_ns, bool) or \
            not 0 <= log_time_ns < 1 << 64:
        raise BadInput(f"log_time_ns must be an int in 0..2**64-1, got {log_time_ns!r}")
    if not isinstance(message, Mapping):
        raise BadInput(f"{topic}: a message is a JSON object (dict), got {type(message).__name__}")
    if topic == T.FRAME:
        body = S.encode_message(topic, message)  # uint32 header length | header | bytes
        (n,) = struct.unpack_from("<I", body, 0)
        header, payload = body[4:4 + n], body[4 + n:]
    else:
        header, payload = S.encode_message(topic, message), b""
    t = topic.encode()
    if len(header) > MAX_HEADER_BYTES or len(payload) > MAX_PAYLOAD_BYTES:
        raise BadInput(f"{topic}: message too large for the stream "
                       f"({len(header)} header bytes, {len(payload)} payload bytes)")
    crc = zlib.crc32(payload, zlib.crc32(header, zlib.crc32(t)))
    return PREFIX.pack(MAGIC, VERSION, 0, len(t), len(header), len(payload), log_time_ns,
                       crc) + t + header + payload


@dataclass(frozen=True)
class PublisherStats:
    """What a publisher did: messages sent, dropped (no station, or queue full), queued now."""

    published: int
    sent: int
    dropped: int
    queued: int
    connected: bool
    connections: int


class Publisher:
    """Non-blocking sender of stream frames to a station on ``host:port`` (127.0.0.1 default).

    ``queue_size`` bounds the messages waiting to be sent; beyond it new messages are dropped.
    ``retry_s`` is the pause between connection attempts while no station listens.
    """

    def __init__(self, port: int, host: str = "127.0.0.1", queue_size: int = DEFAULT_QUEUE,
                 retry_s: float = 0.2, send_timeout_s: float = 2.0) -> None:
        if not isinstance(port, int) or not 0 < port < 65536:
            raise BadInput(f"port must be an int in 1..65535, got {port!r}")
        if queue_size < 1:
            raise BadInput(f"queue_size must be >= 1, got {queue_size}")
        self.host, self.port = host, port
        self._queue: queue.Queue[bytes] = queue.Queue(maxsize=queue_size)
        self._retry_s, self._send_timeout_s = retry_s, send_timeout_s
        self._lock = threading.Lock()
        self._published = self._sent = self._dropped = self._connections = 0
        self._sock: socket.socket | None = None
        self._stop = threading.Event()
        self._connected = threading.Event()
        self._thread = threading.Thread(target=self._run, name="robotlib-stream", daemon=True)
        self._thread.start()

    # --- the controller's side -----------------------------------------------------------
    def publish(self, topic: str, message: Mapping[str, Any], log_time_ns: int) -> bool:
        """Queue one message; False if it was dropped (queue full or publisher closed)."""
        frame = encode(topic, message, log_time_ns)
        with self._lock:
            self._published += 1
        if self._stop.is_set():
            self._drop()
            return False
        try:
            self._queue.put_nowait(frame)
        except queue.Full:
            self._drop()
            return False
        return True

    @property
    def stats(self) -> PublisherStats:
        with self._lock:
            return PublisherStats(self._published, self._sent, self._dropped,
                                  self._queue.qsize(), self._connected.is_set(),
                                  self._connections)

    def wait_connected(self, timeout_s: float) -> bool:
        """True once connected to a station (for tests and start-up), False on timeout."""
        return self._connected.wait(timeout_s)

    def flush(self, timeout_s: float) -> bool:
        """Wait until the queue is empty (sent or dropped), at most ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while self._queue.unfinished_tasks and time.monotonic() < deadline:
            self._stop.wait(0.005)
        return self._queue.unfinished_tasks == 0

    def close(self, flush_timeout_s: float = 1.0) -> None:
        """Send what is queued (for at most ``flush_timeout_s``), then stop; idempotent."""
        if not self._stop.is_set() and self._connected.is_set():
            self.flush(flush_timeout_s)
        self._stop.set()
        self._thread.join(timeout=self._send_timeout_s + 1.0)
        self._drain_dropping()  # whatever is left was not sent

    def __enter__(self) -> Publisher:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- the sender thread ---------------------------------------------------------------
    def _drop(self) -> None:
        with self._lock:
            self._dropped += 1

    def _connect(self) -> socket.socket | None:
        try:
            sock = socket.create_connection((self.host, self.port), timeout=self._retry_s + 0.5)
        except OSError:
            return None
        sock.settimeout(self._send_timeout_s)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        with self._lock:
            self._connections += 1
        self._connected.set()
        return sock

    def _disconnect(self) -> None:
        self._connected.clear()
        if self._sock is not None:
            try:
                self._sock.close()
            except OSError:
                pass
            self._sock = None

    def _run(self) -> None:
        while not self._stop.is_set():
            if self._sock is None:
                self._sock = self._connect()
                if self._sock is None:
                    self._drain_dropping()
                    self._stop.wait(self._retry_s)
                    continue
            try:
                frame = self._queue.get(timeout=0.05)
            except queue.Empty:
                continue
            try:
                self._sock.sendall(frame)
            except OSError:  # the station went away or stalled: drop, reconnect later
                self._drop()
                self._disconnect()
            else:
                with self._lock:
                    self._sent += 1
            finally:
                self._queue.task_done()
        self._disconnect()

    def _drain_dropping(self) -> None:
        """Drop (and count) every message still queued."""
        while True:
            try:
                self._queue.get_nowait()
            except queue.Empty:
                return
            self._queue.task_done()
            self._drop()


__all__ = ["MAGIC", "MAX_HEADER_BYTES", "MAX_PAYLOAD_BYTES", "MAX_TOPIC_BYTES", "PREFIX",
           "PREFIX_BYTES", "VERSION", "Publisher", "PublisherStats", "encode"]

"""The station's decoder of the live-stream protocol (station/PROTOCOL.md).

`StreamDecoder` is fed the bytes of one TCP connection as they arrive and returns the messages
it could decode. Every frame is checked before it is trusted: the magic, the version, each
length against its limit (before anything is buffered for it), the CRC-32, the topic, the JSON
(no NaN, no deep nesting) and the topic's schema (`robotlib.log.schema`). A frame that fails
any check is *rejected*: counted by reason, remembered in a short list, and skipped. After a
frame with a bad magic or bad lengths the decoder resynchronises by scanning for the next magic.
The buffer never holds more than one maximal frame, so a hostile peer cannot make it grow
without bound. Nothing is ever unpickled or executed.
"""

from __future__ import annotations

import zlib
from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Any

from robotlib.common.errors import BadInput
from robotlib.log import schema as S
from robotlib.log import topics as T
from robotlib.stream import (
    MAGIC,
    MAX_HEADER_BYTES,
    MAX_PAYLOAD_BYTES,
    MAX_TOPIC_BYTES,
    PREFIX,
    PREFIX_BYTES,
    VERSION,
)

MAX_REASONS_KEPT = 20


@dataclass(frozen=True)
class Message:
    """One message from a log or a stream: topic, absolute log time (ns) and the JSON object
    (a camera frame's raw bytes under ``data``)."""

    topic: str
    log_time_ns: int
    data: dict[str, Any]


@dataclass
class Rejections:
    """Rejected frames, by reason, and the most recent descriptions."""

    by_reason: Counter[str] = field(default_factory=Counter)
    recent: deque[str] = field(default_factory=lambda: deque(maxlen=MAX_REASONS_KEPT))

    @property
    def total(self) -> int:
        return sum(self.by_reason.values())

    def add(self, reason: str, detail: str) -> None:
        self.by_reason[reason] += 1
        self.recent.append(f"{reason}: {detail}"[:200])


def decode_body(topic_b: bytes, header_b: bytes, payload: bytes, log_time_ns: int) -> Message:
    """Check and decode the three parts of a frame whose CRC already matched; BadInput if wrong."""
    try:
        topic = topic_b.decode("utf-8")
    except UnicodeDecodeError:
        raise BadInput("topic is not UTF-8") from None
    T.topic(topic)
    if topic == T.FRAME:
        body = len(header_b).to_bytes(4, "little") + header_b + payload
        data = S.decode_message(topic, body, "stream")
    else:
        if payload:
            raise BadInput(f"{topic}: only camera frames carry a payload")
        data = S.decode_message(topic, header_b, "stream")
    return Message(topic, log_time_ns, data)


class StreamDecoder:
    """Incremental decoder of one connection's byte stream (see the module docstring)."""

    def __init__(self, rejections: Rejections | None = None) -> None:
        self.rejections = rejections if rejections is not None else Rejections()
        self._buf = bytearray()
        self._in_garbage = False  # inside a run of bytes being skipped (counted once)
        self.decoded = 0

    @property
    def buffered_bytes(self) -> int:
        return len(self._buf)

    def feed(self, data: bytes) -> list[Message]:
        """Add bytes; return the messages completed by them (in order)."""
        self._buf += data
        out: list[Message] = []
        while True:
            msg, progressed = self._next()
            if msg is not None:
                out.append(msg)
            if not progressed:
                return out

    def close(self) -> None:
        """The connection ended: whatever is left in the buffer is a truncated frame."""
        if self._buf and not self._in_garbage:
            self.rejections.add("truncated", f"connection closed with {len(self._buf)} bytes "
                                             f"of an incomplete frame")
        self._buf.clear()

    def _resync(self, reason: str, detail: str) -> None:
        """Reject, then drop bytes up to the next magic after the current position."""
        self.rejections.add(reason, detail)
        k = self._buf.find(MAGIC, 1)
        if k < 0:  # keep a tail that may be the start of a magic
            del self._buf[:max(1, len(self._buf) - (len(MAGIC) - 1))]
            self._in_garbage = True
        else:
            del self._buf[:k]

    def _next(self) -> tuple[Message | None, bool]:
        buf = self._buf
        if len(buf) < len(MAGIC):
            return None, False
        if buf[:4] != MAGIC:
            if not self._in_garbage:
                self.rejections.add("bad_magic", "bytes that do not start a frame were skipped")
                self._in_garbage = True
            k = buf.find(MAGIC)
            if k < 0:
                del buf[:max(0, len(buf) - (len(MAGIC) - 1))]
                return None, False
            del buf[:k]
            return None, True
        self._in_garbage = False
        if len(buf) < PREFIX_BYTES:
            return None, False
        _, version, flags, n_t, n_h, n_p, t_ns, crc = PREFIX.unpack_from(buf, 0)
        if version != VERSION:
            self._resync("bad_version", f"version {version}, this station reads {VERSION}")
            return None, True
        if flags != 0:
            self._resync("bad_flags", f"flags {flags:#x}")
            return None, True
        if not 0 < n_t <= MAX_TOPIC_BYTES or n_h > MAX_HEADER_BYTES or n_p > MAX_PAYLOAD_BYTES:
            self._resync("oversized", f"topic {n_t}, header {n_h}, payload {n_p} bytes "
                                      f"(limits {MAX_TOPIC_BYTES}, {MAX_HEADER_BYTES}, "
                                      f"{MAX_PAYLOAD_BYTES})")
            return None, True
        end = PREFIX_BYTES + n_t + n_h + n_p
        if len(buf) < end:
            return None, False
        body = bytes(buf[PREFIX_BYTES:end])
        if zlib.crc32(body) != crc:
            self._resync("bad_crc", "CRC-32 does not match")
            return None, True
        del buf[:end]
        try:
            msg = decode_body(body[:n_t], body[n_t:n_t + n_h], body[n_t + n_h:], t_ns)
        except BadInput as exc:
            self.rejections.add("bad_message", str(exc))
            return None, True
        except (RecursionError, MemoryError, ValueError, TypeError) as exc:
            self.rejections.add("bad_message", f"{type(exc).__name__}: {exc}")
            return None, True
        self.decoded += 1
        return msg, True


__all__ = ["Message", "Rejections", "StreamDecoder", "decode_body"]

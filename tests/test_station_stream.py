"""The live-stream protocol: publisher encoding, the station's decoder, the listener, and the
publisher's behaviour without a station (non-blocking, drops counted)."""

from __future__ import annotations

import socket
import time
import zlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robotlib.common.errors import BadInput
from robotlib.log.synthetic import messages
from robotlib.stream import MAGIC, PREFIX, VERSION, Publisher, encode
from station.protocol import StreamDecoder
from station.sources import LiveSource

SAMPLE = list(messages(3, seed=2))  # 30 messages: every topic, frames included


def _stream() -> bytes:
    return b"".join(encode(t, m, ns) for t, m, ns in SAMPLE)


def _same(decoded, sample) -> None:  # type: ignore[no-untyped-def]
    assert [(m.topic, m.log_time_ns) for m in decoded] == [(t, ns) for t, _, ns in sample]
    for m, (_, orig, _) in zip(decoded, sample, strict=True):
        assert m.data == orig


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.integers(1, 40_000), min_size=1, max_size=30))
def test_decoder_round_trips_under_any_chunking(cuts: list[int]) -> None:
    data = _stream()
    dec = StreamDecoder()
    out, pos = [], 0
    for c in cuts:
        out += dec.feed(data[pos:pos + c])
        pos += c
    out += dec.feed(data[pos:])
    dec.close()
    _same(out, SAMPLE)
    assert dec.rejections.total == 0 and dec.buffered_bytes == 0


@settings(max_examples=60, deadline=None)
@given(st.binary(min_size=0, max_size=3000), st.integers(0, 29))
def test_garbage_between_frames_costs_no_valid_frame(garbage: bytes, where: int) -> None:
    garbage = garbage.replace(MAGIC, b"")
    frames = [encode(t, m, ns) for t, m, ns in SAMPLE]
    data = b"".join(frames[:where]) + garbage + b"".join(frames[where:])
    dec = StreamDecoder()
    out = dec.feed(data)
    dec.close()
    _same(out, SAMPLE)
    # a run of garbage is one rejection; a run that looks like a frame start may cost a frame
    # check, never a valid frame
    assert dec.rejections.total <= (1 if garbage else 0) + 1


def test_each_kind_of_bad_frame_is_rejected_once_with_its_reason() -> None:
    good = encode("/controller/state", {"state": "ok"}, 5)
    topic, body = b"/controller/state", b'{"state":"ok"}'

    def frame(version: int = VERSION, flags: int = 0, t: bytes = topic, b: bytes = body,
              crc: int | None = None, n_p: int = 0) -> bytes:
        c = zlib.crc32(t + b) if crc is None else crc
        return PREFIX.pack(MAGIC, version, flags, len(t), len(b), n_p, 1, c) + t + b

    cases = {
        "bad_version": frame(version=2), "bad_flags": frame(flags=1),
        "bad_crc": frame(crc=1), "oversized": frame(n_p=(1 << 32) - 1),
        "bad_message": frame(b=b'{"state": ""}'),  # minLength 1
    }
    for reason, bad in cases.items():
        dec = StreamDecoder()
        out = dec.feed(good + bad + good)
        assert len(out) == 2, reason
        assert dict(dec.rejections.by_reason) == {reason: 1}, reason
    dec = StreamDecoder()
    assert dec.feed(good[:-3]) == []
    dec.close()
    assert dict(dec.rejections.by_reason) == {"truncated": 1}


def test_a_frame_payload_must_match_its_header() -> None:
    t, m, ns = SAMPLE[0]
    assert t == "/camera/frame"
    raw = bytearray(encode(t, m, ns))
    _, v, f, n_t, n_h, n_p, tns, _ = PREFIX.unpack_from(raw, 0)
    body = bytes(raw[PREFIX.size:-1])  # one payload byte short, CRC fixed up
    bad = PREFIX.pack(MAGIC, v, f, n_t, n_h, n_p - 1, tns, zlib.crc32(body)) + body
    dec = StreamDecoder()
    assert dec.feed(bad) == []
    assert dec.rejections.by_reason["bad_message"] == 1
    assert "bytes" in dec.rejections.recent[-1]


def test_encode_refuses_what_a_log_would_refuse() -> None:
    with pytest.raises(BadInput):
        encode("/no/such/topic", {}, 0)
    with pytest.raises(BadInput):
        encode("/controller/state", {"state": float("nan")}, 0)
    with pytest.raises(BadInput):
        encode("/controller/state", {"state": "x"}, -1)


def test_publisher_without_station_never_blocks_and_counts_drops() -> None:
    with socket.socket() as s:  # a port with nobody listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    pub = Publisher(port, queue_size=8, retry_s=0.05)
    t0 = time.perf_counter()
    for i in range(500):
        pub.publish("/controller/state", {"state": "run"}, i)
    elapsed = time.perf_counter() - t0
    pub.close(flush_timeout_s=0.1)
    s = pub.stats
    assert elapsed < 1.0  # 500 publishes, no blocking on the missing station
    assert s.published == 500 and s.sent == 0 and s.dropped == 500 and not s.connected


def test_listener_receives_what_the_publisher_sent_and_binds_to_loopback() -> None:
    with LiveSource(0) as live:
        assert live._server.getsockname()[0] == "127.0.0.1"
        with Publisher(live.port) as pub:
            assert pub.wait_connected(5.0)
            for t, m, ns in SAMPLE:
                assert pub.publish(t, m, ns)
            assert pub.flush(5.0)
        deadline = time.monotonic() + 5.0
        got = []
        while len(got) < len(SAMPLE) and time.monotonic() < deadline:
            m = live.get(0.1)
            if m is not None:
                got.append(m)
        _same(got, SAMPLE)
        assert pub.stats.sent == len(SAMPLE) and pub.stats.dropped == 0
        stats = live.stats
        assert stats.received == len(SAMPLE) and stats.rejected == 0
        assert stats.received_by_topic["/camera/frame"] == 3


def test_a_slow_station_makes_the_publisher_drop_not_block() -> None:
    # a listener that accepts but never reads: the kernel buffers fill, then the queue
    srv = socket.create_server(("127.0.0.1", 0))
    try:
        pub = Publisher(srv.getsockname()[1], queue_size=4, send_timeout_s=0.2)
        conn, _ = srv.accept()
        assert pub.wait_connected(5.0)
        frame_t, frame_m, _ = SAMPLE[0]
        t0 = time.perf_counter()
        for i in range(300):  # 300 frames of 150 kB: far more than socket buffers hold
            pub.publish(frame_t, frame_m, i)
        assert time.perf_counter() - t0 < 3.0
        pub.close(flush_timeout_s=0.2)
        s = pub.stats
        assert s.dropped > 0 and s.sent + s.dropped == 300
        conn.close()
    finally:
        srv.close()


def test_live_source_keeps_its_slots_for_publishers() -> None:
    """Beyond the limit a newcomer displaces the oldest connection that has sent no valid frame;
    once every slot holds a publisher, newcomers are refused."""
    good = encode("/controller/state", {"state": "ok"}, 1)
    with LiveSource(0, max_connections=2) as live:
        idle = [socket.create_connection(("127.0.0.1", live.port)) for _ in range(4)]
        _wait(lambda: live.stats.evicted_connections == 2)
        assert live.stats.open_connections == 2 and live.stats.refused_connections == 0
        pubs = [socket.create_connection(("127.0.0.1", live.port)) for _ in range(2)]
        for s in pubs:
            s.sendall(good)
        _wait(lambda: live.stats.received == 2 and live.stats.evicted_connections == 4)
        late = socket.create_connection(("127.0.0.1", live.port))
        _wait(lambda: live.stats.refused_connections == 1)
        assert live.stats.open_connections == 2
        for s in [*idle, *pubs, late]:
            s.close()


def test_an_unproven_connection_times_out() -> None:
    with LiveSource(0, hello_timeout_s=0.3) as live:
        s = socket.create_connection(("127.0.0.1", live.port))
        s.sendall(b"I")  # a trickled byte is no frame
        _wait(lambda: live.stats.timed_out_connections == 1 and live.stats.open_connections == 0)
        s.close()


def _wait(pred, timeout_s: float = 5.0) -> None:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout_s
    while not pred():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)  # polling with a deadline


def test_random_bytes_never_crash_the_decoder() -> None:
    rng = np.random.default_rng(0)
    dec = StreamDecoder()
    for _ in range(200):
        chunk = rng.integers(0, 256, int(rng.integers(1, 4000)), dtype=np.uint8).tobytes()
        if rng.random() < 0.3:  # plausible frame starts with hostile lengths
            chunk = MAGIC + bytes([VERSION, 0]) + chunk
        dec.feed(chunk)
        assert dec.buffered_bytes < 17 * 1024 * 1024
    dec.close()
    assert dec.rejections.total > 0
    # and it still decodes a good frame afterwards
    out = dec.feed(encode("/controller/state", {"state": "ok"}, 1))
    assert [m.data["state"] for m in out] == ["ok"]

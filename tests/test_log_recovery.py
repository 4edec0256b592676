"""Perception-log recovery and hardening: cuts, bit flips, random and hostile bytes, SIGKILL.

The ground truth is what the writer wrote and where it says each chunk went (LogWriter.chunks).
"""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import tracemalloc
import zlib
from pathlib import Path

import numpy as np
import pytest
import zstandard
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robotlib.common.errors import BadInput
from robotlib.log import LogReader, synthetic, topics
from robotlib.log.writer import MAGIC

W, H = 32, 24


@pytest.fixture(scope="module")
def log_file(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("rec") / "log.mcap"
    written, chunks = synthetic.write_log(path, 45, seed=7, width_px=W, height_px=H)
    assert len(chunks) >= 5
    return path, path.read_bytes(), written, chunks


def _read(path: Path):
    """(info, messages as (topic, data, time)) or raise BadInput."""
    with LogReader(path) as log:
        info = log.info
        return info, [(m.topic, m.data, m.log_time_ns) for m in log.messages()]


def _expected_after_cut(offset: int, chunks) -> int:
    """Messages in the chunks that lie wholly before ``offset``."""
    complete = [c for c in chunks if c.end_byte <= offset]
    return complete[-1].messages_total if complete else 0


def test_truncated_at_random_offsets_recovers_up_to_the_last_complete_chunk(
        log_file, tmp_path: Path) -> None:
    path, data, written, chunks = log_file
    rng = np.random.default_rng(11)
    offsets = sorted(int(x) for x in rng.integers(1, len(data), 10))
    # plus the edges: inside the header, just after the metadata, exactly at a chunk's end,
    # just after the last chunk, and inside the footer
    offsets += [20, chunks[0].start_byte, chunks[2].end_byte, chunks[-1].end_byte + 3,
                len(data) - 5]
    outcomes = []
    for offset in offsets:
        cut = tmp_path / f"cut{offset}.mcap"
        cut.write_bytes(data[:offset])
        n_want = _expected_after_cut(offset, chunks)
        if n_want == 0:
            with pytest.raises(BadInput, match="nothing can be recovered"):
                _read(cut)
            outcomes.append((offset, "rejected"))
            continue
        info, got = _read(cut)
        assert got == written[:n_want], offset
        assert info.recovery is not None, offset
        last_complete = max(c.end_byte for c in chunks if c.end_byte <= offset)
        assert last_complete <= info.recovery.stopped_at_byte <= offset
        assert info.recovery.last_log_time_ns == written[n_want - 1][2]
        assert info.recovery.file_bytes == offset
        outcomes.append((offset, n_want))
    assert sum(o[1] == "rejected" for o in outcomes) >= 2  # the header cases
    assert sum(o[1] != "rejected" for o in outcomes) >= 8


def test_whole_file_is_whole(log_file) -> None:
    path, _, written, _ = log_file
    info, got = _read(path)
    assert info.recovery is None and got == written


def _check_damaged(path: Path, written) -> str:
    """A damaged log is rejected, or recovered to whole chunks of what was written, in order,
    with the loss counted right where it is counted; never whole, never a crash."""
    try:
        info, got = _read(path)
    except BadInput as exc:
        assert str(exc)
        return "rejected"
    rec = info.recovery
    assert rec is not None, "a damaged log was accepted as whole"
    kept = _kept_indices(got, written)
    assert rec.messages_read == len(got)
    if rec.messages_lost is not None:
        assert rec.messages_lost == len(written) - len(got), rec.describe()
    if rec.frame_numbers_lost is not None:
        frames = [k for k, (topic, _, _) in enumerate(written) if topic == topics.FRAME]
        lost_frames = [n for n, k in enumerate(frames) if k not in kept]
        assert list(rec.frame_numbers_lost) == lost_frames, rec.describe()
    return "recovered"


def _kept_indices(got, written) -> set[int]:
    """The indices in ``written`` of the messages read: an in-order subsequence, or fail."""
    kept, k = set(), 0
    for m in got:
        while k < len(written) and written[k] != m:
            k += 1
        assert k < len(written), "a message was read that was never written"
        kept.add(k)
        k += 1
    return kept


def _lost_chunks(got, written, chunks) -> list[int]:
    """The writer's chunks (by index) whose messages are missing; each wholly or not at all."""
    kept = _kept_indices(got, written)
    out, start = [], 0
    for i, c in enumerate(chunks):
        span = set(range(start, c.messages_total))
        assert span <= kept or not span & kept, f"chunk {i} is partly read"
        if not span <= kept:
            out.append(i)
        start = c.messages_total
    return out


def test_bit_flips_are_rejected_or_recovered_never_accepted(log_file, tmp_path: Path) -> None:
    path, data, written, chunks = log_file
    rng = np.random.default_rng(5)
    results = []
    for k in range(40):
        pos = int(rng.integers(0, len(data)))
        bad = bytearray(data)
        bad[pos] ^= 1 << int(rng.integers(0, 8))
        p = tmp_path / f"flip{k}.mcap"
        p.write_bytes(bytes(bad))
        results.append(_check_damaged(p, written))
        if results[-1] == "recovered":  # one flip costs at most the chunk it hit
            _, got = _read(p)
            hit = [i for i, c in enumerate(chunks) if c.start_byte <= pos < c.end_byte]
            assert _lost_chunks(got, written, chunks) in ([], hit), pos
    assert results.count("recovered") == 40  # a flip in the header or metadata loses nothing


def test_flip_in_every_kind_of_region(log_file, tmp_path: Path) -> None:
    """Header, metadata, a chunk, a message index, the summary and the closing magic."""
    path, data, written, chunks = log_file
    regions = {"header": 20, "metadata": chunks[0].start_byte - 10,
               "chunk 3 body": (chunks[3].start_byte + chunks[3].end_byte) // 2,
               "message index": chunks[3].end_byte + 12,
               "summary": len(data) - 200, "magic": len(data) - 2}
    for name, pos in regions.items():
        bad = bytearray(data)
        bad[pos] ^= 0x10
        p = tmp_path / f"{name}.mcap"
        p.write_bytes(bytes(bad))
        assert _check_damaged(p, written) == "recovered", name
    for name in ("header", "metadata"):  # the metadata is written twice: nothing is lost
        with LogReader(tmp_path / f"{name}.mcap") as log:
            assert log.info.message_count == len(written), name
            assert log.info.recovery.messages_lost == 0 and not log.info.recovery.lost
            assert any("byte" in p for p in log.info.recovery.problems), name
    with LogReader(tmp_path / "chunk 3 body.mcap") as log:
        n3 = chunks[3].messages_total - chunks[2].messages_total
        assert log.info.message_count == len(written) - n3
        rec = log.info.recovery
        assert "CRC" in rec.reason and rec.messages_lost == n3 and len(rec.lost) == 1
        assert rec.lost[0].start_byte == chunks[3].start_byte
    with LogReader(tmp_path / "message index.mcap") as log:  # an index it does not need
        assert log.info.message_count == len(written) and log.info.recovery.messages_lost == 0


def test_random_bytes_are_rejected(log_file, tmp_path: Path) -> None:
    _, data, _, chunks = log_file
    rng = np.random.default_rng(2)
    prefixes = [b"", MAGIC, data[:chunks[0].start_byte]]  # nothing; MCAP magic; our header
    for k in range(30):
        body = rng.bytes(int(rng.integers(0, 5000)))
        p = tmp_path / f"rand{k}.mcap"
        p.write_bytes(prefixes[k % 3] + body)
        with pytest.raises(BadInput):
            _read(p)


def _record(opcode: int, body: bytes) -> bytes:
    return bytes([opcode]) + len(body).to_bytes(8, "little") + body


def _chunk(raw: bytes, compressed: bytes, size: int, compression: bytes = b"zstd") -> bytes:
    body = ((0).to_bytes(8, "little") * 2 + size.to_bytes(8, "little")
            + zlib.crc32(raw).to_bytes(4, "little") + len(compression).to_bytes(4, "little")
            + compression + len(compressed).to_bytes(8, "little") + compressed)
    return _record(0x06, body)


def test_hostile_lengths_and_bombs_stay_bounded(log_file, tmp_path: Path) -> None:
    _, data, _, chunks = log_file
    head = data[:chunks[0].start_byte]
    zeros = bytes(50_000_000)
    bomb = zstandard.ZstdCompressor(level=3).compress(zeros)  # declares 50 MB, is ~2 kB
    cases = {
        "huge record length": head + bytes([0x06]) + (2**63).to_bytes(8, "little"),
        "huge decompressed size": head + _chunk(b"", bomb, 2**40),
        "bomb larger than declared": head + _chunk(zeros[:100], bomb, 100),
        "unknown compression": head + _chunk(b"x", b"x", 1, b"brotli"),
        "unknown opcode": head + _record(0x7F, b"abc"),
        "huge string length": head + _record(0x06, (0).to_bytes(28, "little")
                                             + (2**32 - 1).to_bytes(4, "little")),
    }
    for name, blob in cases.items():
        p = tmp_path / "hostile.mcap"
        p.write_bytes(blob)
        tracemalloc.start()
        try:
            with pytest.raises(BadInput, match="nothing can be recovered"):
                _read(p)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        assert peak < 5_000_000, (name, peak)  # nothing near the claimed sizes


def _mutated(data: bytes, edits, cut: int | None) -> bytes:
    bad = bytearray(data)
    for pos, value in edits:
        bad[pos % len(bad)] = value
    return bytes(bad[:cut] if cut is not None else bad)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(edits=st.lists(st.tuples(st.integers(0, 10**9), st.integers(0, 255)), max_size=4),
       cut=st.one_of(st.none(), st.integers(0, 10**9)))
def test_fuzz_mutated_logs(small_log_bytes, edits, cut) -> None:
    data, written = small_log_bytes
    blob = _mutated(data, edits, None if cut is None else cut % (len(data) + 1))
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "m.mcap"
        p.write_bytes(blob)
        if blob == data:
            info, got = _read(p)
            assert info.recovery is None and got == written
        else:
            _check_damaged(p, written)


@settings(max_examples=60, deadline=None)
@given(prefix=st.sampled_from([b"", MAGIC]), body=st.binary(max_size=3000))
def test_fuzz_random_bytes(prefix, body) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "r.mcap"
        p.write_bytes(prefix + body)
        with pytest.raises(BadInput):
            _read(p)


@pytest.fixture(scope="module")
def small_log_bytes(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("fuzz") / "s.mcap"
    written, chunks = synthetic.write_log(path, 12, seed=1, width_px=8, height_px=4,
                                          chunk_duration_s=0.2)
    assert len(chunks) >= 3
    return path.read_bytes(), written


_CHILD = textwrap.dedent("""
    import sys
    from robotlib.log import LogWriter, synthetic
    log = LogWriter(sys.argv[1], chunk_duration_s=0.5)
    seen = 0
    for topic, message, t_ns in synthetic.messages(10**9, 4, 32, 24):
        log.write(topic, message, t_ns)
        if len(log.chunks) != seen:
            seen = len(log.chunks)
            print(log.chunks[-1].messages_total, flush=True)
""")


def test_sigkill_mid_recording_leaves_a_recoverable_log(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    child = subprocess.Popen([sys.executable, "-c", _CHILD, str(path)], stdout=subprocess.PIPE,
                             text=True, cwd=Path(__file__).resolve().parents[1])
    totals = []
    try:
        assert child.stdout is not None
        while len(totals) < 3:
            line = child.stdout.readline()
            assert line, "the recording process ended early"
            totals.append(int(line))
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.kill()
        rest, _ = child.communicate()
    assert child.returncode == -signal.SIGKILL
    totals += [int(x) for x in rest.split()]
    assert not path.exists()  # the recording is visibly partial
    with LogReader(path.with_name(path.name + ".partial")) as log:
        info = log.info
        got = [(m.topic, m.data, m.log_time_ns) for m in log.messages()]
    assert info.recovery is not None  # no footer: it was killed
    n = len(got)
    assert n >= totals[2]
    assert n in totals or n > totals[-1]  # it ends on a chunk boundary
    assert got == list(itertools.islice(synthetic.messages(10**9, 4, 32, 24), n))

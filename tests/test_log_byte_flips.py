"""Every region of a log flipped byte by byte: no flip costs more than the chunk it lands in,
and the loss count of `log info` and `log recover` equals the frames actually missing
(issue 33).

The truth is computed apart from the reader's own accounting: the camera frames the damaged
log still returns, by the frame index each frame's header carries (`seq`), against those of
the undamaged log. A flip may cost only frames of the chunk record it lands in (none at all
in a message index, the DataEnd record, the summary or the footer), must be noticed, and the
reader's count (`Recovery.frame_numbers_lost`, `messages_lost`) must be exactly what went
missing. A flip in the magic, the Header or a Metadata record costs nothing either, and the
log's metadata (the run's configuration), format version and library must come back
unchanged: the writer puts the metadata twice. Only a log written with one copy (the
committed samples) is still refused, with a BadInput (exit 2), where the flip lands in that
copy, or, for a log of other versions than the reader's, in the Header's library string,
which its CRC needs (logs/README.md).

The fast test sweeps a small synthetic log (robotlib/log/synthetic.py, 20 frames of 8x6 px in
3 chunks, with a run configuration in its metadata): every byte of the magic, the Header, both
metadata copies, one chunk's record header and last bytes, its message index, the DataEnd
record, the summary's last records and the footer, with several values; the compressed data
and the summary's schemas are sampled. The slow test does the same on logs/circle.mcap (real
frames, 22 chunks, one metadata copy).
`python tests/test_log_byte_flips.py` prints the table of both.
"""

from __future__ import annotations

import json
import struct
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from robotlib.common.errors import BadInput
from robotlib.log import LogReader, synthetic, topics

SAMPLE = Path(__file__).resolve().parents[1] / "logs" / "circle.mcap"
FEW = (0xFF, 0x01, 0x80)  # all bits, the lowest, the highest
ONE = (0xFF,)


@dataclass
class Log:
    data: bytes
    frames: list[int]  # the frame index of every camera frame, in order
    n_messages: int
    chunks: list[tuple[int, int, set[int]]]  # (start_byte, end_byte, frame indices in it)
    data_start: int  # where the first chunk starts
    index: list[tuple[int, int]]  # each chunk's message-index block [start, end)
    data_end: int  # the DataEnd record
    summary_end: int  # the Footer record
    metadata: list[tuple[int, int]]  # each Metadata record [start, end), before the chunks
    identity: tuple[dict[str, str], str, str]  # what the reader gives: metadata, version, library

    def chunk_at(self, pos: int) -> set[int]:
        """The frames of the chunk record holding byte ``pos`` (empty if none does)."""
        return next((f for a, b, f in self.chunks if a <= pos < b), set())


def _frames(path: Path) -> tuple[list[int], int]:
    with LogReader(path) as r:
        got = [m.data["seq"] for m in r.messages([topics.FRAME])]
        return got, r.info.message_count


def _load(path: Path) -> Log:
    data = path.read_bytes()
    with LogReader(path) as r:
        info = r.info
        msgs = [(m.topic, m.log_time_ns, m.sequence, m.data.get("seq")) for m in r.messages()]
    assert info.recovery is None
    frames = [s for t, _, _, s in msgs if t == topics.FRAME]
    assert frames == [q for t, _, q, _ in msgs if t == topics.FRAME]  # header seq == sequence
    chunks = [(c.start_byte, c.end_byte, {s for t, when, _, s in msgs
                                          if t == topics.FRAME and c.start_ns <= when <= c.end_ns})
              for c in info.chunks]
    starts = [c.start_byte for c in info.chunks]
    footer = len(data) - 8 - 29
    (summary_start,) = struct.unpack_from("<Q", data, footer + 9)
    data_end = summary_start - 13
    index = [(c.end_byte, nxt) for c, nxt in zip(info.chunks, starts[1:] + [data_end],
                                                   strict=True)]
    metadata, pos = [], 8 + 9 + struct.unpack_from("<Q", data, 9)[0]  # after the Header
    while pos < starts[0]:
        assert data[pos] == 0x0C  # a Metadata record
        metadata.append((pos, pos + 9 + struct.unpack_from("<Q", data, pos + 1)[0]))
        pos = metadata[-1][1]
    assert pos == starts[0]
    return Log(data, frames, len(msgs), chunks, starts[0], index, data_end, footer, metadata,
               (info.metadata, info.format_version, info.library))


@dataclass
class Region:
    """What the flips in one region of the file did."""

    flips: int = 0
    refused: int = 0
    worst_frames_lost: int = 0
    chunk_frames: int = 0  # frames in the chunk record hit (the most a flip may cost)
    count_right: int = 0  # flips where the reader's count equals the frames missing
    failures: list[str] = field(default_factory=list)


def regions(log: Log, k: int, sample_step: int) -> dict[str, tuple[list[int], tuple[int, ...]]]:
    """Region name -> (offsets, values to XOR) for chunk ``k`` of ``log``."""
    a, b, _ = log.chunks[k]
    i0, i1 = log.index[k]
    rec = log.index[k][0]  # the first index record: opcode, length, channel, entries
    (first_len,) = struct.unpack_from("<Q", log.data, rec + 1)
    tail = max(log.data_end + 13, log.summary_end - 600)
    head = {"magic and Header": (list(range(log.metadata[0][0])), FEW)}
    for i, (m0, m1) in enumerate(log.metadata):
        head[f"metadata copy {i + 1} of {len(log.metadata)}"] = (list(range(m0, m1)), FEW)
    return {
        **head,
        f"chunk {k}: record header": (list(range(a, a + 60)), FEW),
        f"chunk {k}: compressed data": (list(range(a + 60, b - 16, sample_step)), ONE),
        f"chunk {k}: last 16 bytes": (list(range(b - 16, b)), FEW),
        f"chunk {k}: one index record": (list(range(rec, rec + 9 + first_len)), FEW),
        f"chunk {k}: the rest of its index": (list(range(rec + 9 + first_len, i1)), ONE),
        "DataEnd": (list(range(log.data_end, log.data_end + 13)), FEW),
        "summary: schemas (sampled)": (list(range(log.data_end + 13, tail, sample_step)), ONE),
        "summary: statistics, indexes, offsets": (list(range(tail, log.summary_end)), ONE),
        "footer and magic": (list(range(log.summary_end, len(log.data))), FEW),
    }


def sweep(log: Log, offsets: list[int], values: tuple[int, ...], tmp: Path,
          may_refuse: bool) -> Region:
    out = Region()
    truth = set(log.frames)
    path = tmp / "flipped.mcap"
    for pos in offsets:
        allowed = log.chunk_at(pos)
        out.chunk_frames = max(out.chunk_frames, len(allowed))
        for value in values:
            bad = bytearray(log.data)
            bad[pos] ^= value
            path.write_bytes(bytes(bad))
            out.flips += 1
            where = f"byte {pos} ^ 0x{value:02x}"
            try:
                with LogReader(path) as r:
                    got = [m.data["seq"] for m in r.messages([topics.FRAME])]
                    info = r.info
            except BadInput:
                out.refused += 1
                if not may_refuse:
                    out.failures.append(f"{where}: refused")
                continue
            if (info.metadata, info.format_version, info.library) != log.identity:
                out.failures.append(f"{where}: the metadata, version or library changed")
            missing = sorted(truth - set(got))
            out.worst_frames_lost = max(out.worst_frames_lost, len(missing))
            rec = info.recovery
            if len(got) != len(set(got)) or not set(got) <= truth:
                out.failures.append(f"{where}: a frame twice or one never written")
            if not set(missing) <= allowed:
                out.failures.append(f"{where}: lost {missing}, more than the chunk it hit")
            if rec is None:
                out.failures.append(f"{where}: the damage went unnoticed")
                continue
            if rec.frame_numbers_lost == tuple(missing) and rec.frames_lost == len(missing) \
                    and rec.messages_lost == log.n_messages - info.message_count:
                out.count_right += 1
            else:
                out.failures.append(f"{where}: missing frames {missing}, the reader counts "
                                    f"{rec.frame_numbers_lost}")
    return out


def _may_refuse(log: Log, name: str) -> bool:
    """Only a log with one metadata copy may be refused, and only for a flip before its
    chunks: in that copy, or in the Header strings its CRC covers."""
    return len(log.metadata) == 1 and name.startswith(("magic", "metadata"))


def _check(name: str, result: Region, may_refuse: bool) -> None:
    assert not result.failures, f"{name}: {result.failures[:5]}"
    assert result.refused + result.count_right == result.flips
    if not may_refuse:
        assert result.refused == 0
    if name.startswith(("magic", "metadata")):
        assert result.worst_frames_lost == 0


CONFIG = {"figure": "circle", "seed": 3, "perception": "vision", "backend": "kinematic"}


def _write_small(path: Path) -> Log:
    _, chunks = synthetic.write_log(path, 20, seed=3, width_px=8, height_px=6,
                                    metadata={"imitation_config": json.dumps(CONFIG)})
    assert len(chunks) == 3
    return _load(path)


@pytest.fixture(scope="module")
def small_log(tmp_path_factory: pytest.TempPathFactory) -> Log:
    log = _write_small(tmp_path_factory.mktemp("flips") / "small.mcap")
    assert len(log.metadata) == 2 and json.loads(log.identity[0]["imitation_config"]) == CONFIG
    return log


@pytest.mark.parametrize("name", [
    "magic and Header", "metadata copy 1 of 2", "metadata copy 2 of 2",
    "chunk 1: record header", "chunk 1: compressed data",
    "chunk 1: last 16 bytes", "chunk 1: one index record", "chunk 1: the rest of its index",
    "DataEnd", "summary: schemas (sampled)", "summary: statistics, indexes, offsets",
    "footer and magic"])
def test_a_flip_costs_at_most_its_chunk_and_is_counted_exactly(small_log: Log, tmp_path: Path,
                                                               name: str) -> None:
    offsets, values = regions(small_log, 1, 29)[name]
    if name.startswith("metadata"):  # every byte, but one value: the copies are long and alike
        values = ONE
    # the other index records are alike; the summary's last records are CRC-checked as one
    step = {"chunk 1: the rest of its index": 5, "summary: statistics, indexes, offsets": 2}.get(
        name, 1)
    result = sweep(small_log, offsets[::step], values, tmp_path, False)
    assert result.flips > 0
    _check(name, result, False)


@pytest.mark.slow
@pytest.mark.parametrize("k", [0, 7, 21])
def test_circle_every_region_of_a_chunk_flipped(tmp_path: Path, k: int) -> None:
    log = _load(SAMPLE)
    for name, (offsets, values) in regions(log, k, 101).items():
        if k and not name.startswith("chunk"):
            continue  # the header, DataEnd, summary and footer once
        result = sweep(log, offsets, values, tmp_path, _may_refuse(log, name))
        _check(name, result, _may_refuse(log, name))


def _table(label: str, log: Log, k: int, step: int) -> None:
    print(f"\n{label}: {len(log.data)} bytes, {len(log.chunks)} chunks, {len(log.frames)} "
          "frames")
    print("| region | flips | refused | worst frames lost | frames in the chunk hit | "
          "count == truth | failures |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, (offsets, values) in regions(log, k, step).items():
            r = sweep(log, offsets, values, Path(tmp), _may_refuse(log, name))
            counted = r.flips - r.refused
            print(f"| {name} | {r.flips} | {r.refused} | {r.worst_frames_lost} | "
                  f"{r.chunk_frames} | {r.count_right}/{counted} | {len(r.failures)} |")


def _main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        _table("synthetic (20 frames, 8x6 px)", _write_small(Path(tmp) / "small.mcap"), 1, 29)
    _table("logs/circle.mcap, chunk 7", _load(SAMPLE), 7, 101)


if __name__ == "__main__":  # python tests/test_log_byte_flips.py
    _main()

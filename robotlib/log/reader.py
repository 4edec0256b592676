"""Hardened reader of perception logs, with recovery of truncated or damaged files.

DESIGN.md §10; format in logs/README.md; MCAP record layout from mcap.dev/spec. The record
stream is parsed here rather than by `mcap`'s readers, because those trust length fields and
decompress to the size a zstd frame claims. Here every length is checked against the bytes that
remain before anything is read, a record is at most `MAX_RECORD_BYTES`, a decompressed chunk
at most `MAX_CHUNK_BYTES`, every loop advances, and nothing is executed or unpickled. Damage
costs only the damaged stretch; `LogInfo.recovery` says what was lost, where and why
(`robotlib.log.losses`). `LogReader`'s docstring says how a log is opened and scanned.

    with LogReader("logs/circle.mcap") as r: frames = list(r.messages(("/camera/frame",)))
"""

from __future__ import annotations

import copy
import io
import os
import struct
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO, NoReturn

import zstandard
from mcap.opcode import Opcode

from robotlib.common.errors import BadInput
from robotlib.log import schema as S
from robotlib.log import topics as T
from robotlib.log.losses import KeptChunk, LostStretch, Recovery, SequenceAccount
from robotlib.log.writer import LIBRARY, MAGIC, RESERVED_METADATA

MAX_RECORD_BYTES = 80 * 1024 * 1024  # any one record in the file
MAX_CHUNK_BYTES = 64 * 1024 * 1024  # a decompressed chunk
MAX_HEADER_BYTES = 1024 * 1024  # Header and Metadata records
_ZSTD_MAX_WINDOW = 1 << 27
_U64 = struct.Struct("<Q")
_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")
_INDEX_ENTRY = struct.Struct("<QQ")


class _Damage(Exception):
    """The record stream is damaged here (internal; becomes a `Recovery`)."""


class _Body:
    """Bounds-checked little-endian reads from a record body."""

    __slots__ = ("buf", "pos", "end")

    def __init__(self, buf: memoryview, pos: int = 0, end: int | None = None) -> None:
        self.buf, self.pos, self.end = buf, pos, len(buf) if end is None else end

    def take(self, n: int) -> memoryview:
        if n < 0 or n > self.end - self.pos:
            raise _Damage(f"a field of {n} bytes overruns its record")
        view = self.buf[self.pos:self.pos + n]
        self.pos += n
        return view

    def u16(self) -> int:
        return int.from_bytes(self.take(2), "little")

    def u32(self) -> int:
        return int.from_bytes(self.take(4), "little")

    def u64(self) -> int:
        return int.from_bytes(self.take(8), "little")

    def text(self) -> str:
        try:
            return str(self.take(self.u32()), "utf-8")
        except UnicodeDecodeError:
            raise _Damage("a string is not UTF-8") from None

    def string_map(self) -> dict[str, str]:
        n = self.u32()
        sub = _Body(self.buf, self.pos, self.pos + n)
        if n > self.end - self.pos:
            raise _Damage("a map overruns its record")
        out = {}
        while sub.pos < sub.end:
            k = sub.text()
            out[k] = sub.text()
        self.pos = sub.end
        return out

    def done(self) -> None:
        if self.pos != self.end:
            raise _Damage(f"{self.end - self.pos} unexpected bytes at the end of a record")


@dataclass(frozen=True)
class TopicInfo:
    topic: str
    schema_name: str
    count: int
    first_ns: int
    last_ns: int


@dataclass(frozen=True)
class ChunkInfo:
    start_byte: int
    end_byte: int
    start_ns: int
    end_ns: int
    n_messages: int


@dataclass(frozen=True)
class LogInfo:
    """What a scan found. Times are absolute log times in ns; ``start_ns`` is the log start."""

    path: Path
    file_bytes: int
    format_version: str
    library: str
    metadata: dict[str, str]
    topics: tuple[TopicInfo, ...]
    chunks: tuple[ChunkInfo, ...]
    message_count: int
    start_ns: int | None
    end_ns: int | None
    frame_size_px: tuple[int, int] | None  # (width, height) of the first frame
    frame_times_ns: tuple[int, ...] = field(repr=False)
    recovery: Recovery | None

    @property
    def recovered(self) -> bool:
        return self.recovery is not None

    @property
    def duration_s(self) -> float:
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) / 1e9


@dataclass(frozen=True)
class LogMessage:
    topic: str
    log_time_ns: int
    sequence: int
    data: dict[str, Any]


@dataclass
class _Channel:
    topic: str
    schema_id: int


@dataclass
class _Scan:
    """What one scan of a log's chunks has found so far (`LogReader._walk`)."""

    problems: list[str]  # damage that cost no message
    crc: int | None  # the data-section CRC so far; None once damage was stepped over
    data_end: int  # where the data section ends
    chunks: list[ChunkInfo] = field(default_factory=list)
    counts: dict[int, list[int]] = field(default_factory=dict)  # channel -> [n, first, last ns]
    frame_times: list[int] = field(default_factory=list)
    frame_size: tuple[int, int] | None = None
    seqs: SequenceAccount = field(default_factory=SequenceAccount)
    last_seq: dict[int, int] = field(default_factory=dict)  # channel -> last sequence kept
    lost: list[LostStretch] = field(default_factory=list)
    stats: dict[int, int] | None = None  # the summary's per-channel counts, if intact
    last_ns: int | None = None  # the last message kept


class _ChunkParser:
    """Decompresses and checks chunks; remembers the schemas and channels seen so far."""

    def __init__(self) -> None:
        self.schemas: dict[int, tuple[str, str, bytes]] = {}
        self.channels: dict[int, _Channel] = {}
        self.index: dict[int, list[tuple[int, int]]] = {}  # the last chunk's: (log_ns, offset)
        self._dctx = zstandard.ZstdDecompressor(max_window_size=_ZSTD_MAX_WINDOW)

    def parse(self, body: memoryview) -> tuple[int, int, list[tuple[int, int, int, memoryview]]]:
        """Chunk record body -> (start_ns, end_ns, [(channel, log_ns, sequence, data)])."""
        b = _Body(body)
        start_ns, end_ns, size, crc = b.u64(), b.u64(), b.u64(), b.u32()
        compression = b.text()
        records = b.take(b.u64())
        b.done()
        if size > MAX_CHUNK_BYTES:
            raise _Damage(f"a chunk claims {size} bytes decompressed (limit {MAX_CHUNK_BYTES})")
        if compression == "zstd":
            try:
                if zstandard.frame_content_size(records) == size:  # allocation is bounded
                    raw = self._dctx.decompress(records, max_output_size=size)
                else:  # unknown or wrong claimed size: read at most size + 1 bytes
                    raw = self._dctx.stream_reader(io.BytesIO(records)).read(size + 1)
            except zstandard.ZstdError as exc:
                raise _Damage(f"zstd: {exc}") from None
        elif compression == "":
            raw = bytes(records)
        else:
            raise _Damage(f"unsupported chunk compression {compression!r}")
        if len(raw) != size:
            raise _Damage(f"a chunk decompressed to {len(raw)} bytes, its header says {size}")
        if zlib.crc32(raw) != crc:
            raise _Damage("chunk CRC mismatch")
        out = self._records(memoryview(raw))
        if not out:
            raise _Damage("a chunk without messages")
        return start_ns, end_ns, out  # the header's times: they are not CRC-checked

    def index_records(self) -> bytes:
        """The MessageIndex records the writer puts after the last chunk parsed (in channel
        order: per message its log time and its record's offset in the chunk)."""
        out = bytearray()
        for cid, entries in sorted(self.index.items()):
            out += _REC.pack(Opcode.MESSAGE_INDEX, 2 + 4 + 16 * len(entries))
            out += struct.pack("<HI", cid, 16 * len(entries))
            for log_ns, offset in entries:
                out += _INDEX_ENTRY.pack(log_ns, offset)
        return bytes(out)

    def _records(self, raw: memoryview) -> list[tuple[int, int, int, memoryview]]:
        out: list[tuple[int, int, int, memoryview]] = []
        self.index = {}
        last_ns = -1
        pos, n = 0, len(raw)
        while pos < n:
            if n - pos < 9:
                raise _Damage("a record header overruns its chunk")
            op, length = _REC.unpack_from(raw, pos)
            pos += 9
            if length > n - pos:
                raise _Damage("a record overruns its chunk")
            if op == Opcode.MESSAGE:
                if length < 22:
                    raise _Damage("a message record is too short")
                cid, seq, log_ns, _pub = _MSG.unpack_from(raw, pos)
                if cid not in self.channels:
                    raise _Damage(f"a message on undefined channel {cid}")
                if log_ns < last_ns:
                    raise _Damage("a message time goes back within its chunk")
                last_ns = log_ns
                self.index.setdefault(cid, []).append((log_ns, pos - 9))
                out.append((cid, log_ns, seq, raw[pos + 22:pos + length]))
            elif op == Opcode.SCHEMA:
                self._schema(_Body(raw, pos, pos + length))
            elif op == Opcode.CHANNEL:
                self._channel(_Body(raw, pos, pos + length))
            else:
                raise _Damage(f"unexpected record opcode 0x{op:02x} in a chunk")
            pos += length
        return out

    def _schema(self, b: _Body) -> None:
        sid, name, enc = b.u16(), b.text(), b.text()
        data = bytes(b.take(b.u32()))
        b.done()
        if self.schemas.setdefault(sid, (name, enc, data)) != (name, enc, data):
            raise _Damage(f"schema {sid} is defined twice, differently")

    def _channel(self, b: _Body) -> None:
        cid, sid, topic, enc = b.u16(), b.u16(), b.text(), b.text()
        b.string_map()
        b.done()
        if topic not in T.BY_NAME:
            raise _Damage(f"channel {cid} has topic {topic!r}, not a topic of format "
                          f"version {S.FORMAT_VERSION}")
        schema = self.schemas.get(sid)
        if schema is None or schema[:2] != (T.BY_NAME[topic].schema_name, T.SCHEMA_ENCODING) \
                or enc != T.BY_NAME[topic].encoding:
            raise _Damage(f"channel {cid} ({topic}) has the wrong schema or encoding")
        if self.channels.setdefault(cid, _Channel(topic, sid)) != _Channel(topic, sid):
            raise _Damage(f"channel {cid} is defined twice, differently")


class LogReader:
    """Open and check a perception log; iterate its messages by topic and time range.

    Opening reads the magic, the Header and the metadata (the first copy that passes its
    CRC) and raises BadInput if the file is missing, is not an imitation log (no metadata of
    ours passes its CRC), or has a format version this reader does not know. The chunks are
    checked by one scan, done the first time `info` or `messages` needs it; a log damaged
    before its first complete chunk raises BadInput then. `messages` without a time range
    streams that first scan, so each chunk is decompressed once.

    >>> import tempfile, pathlib
    >>> from robotlib.log import LogWriter, topics
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.mcap"
    >>> with LogWriter(path) as w:
    ...     w.write(topics.CONTROLLER_STATE, {"state": "idle"}, log_time_ns=0)
    >>> with LogReader(path) as log:
    ...     print(log.info.recovery, [m.data for m in log.messages([topics.CONTROLLER_STATE])])
    None [{'state': 'idle'}]

    Opening a log takes the first Metadata record ``imitation-log`` that parses and passes its CRC
    (the writer puts two identical copies after the Header; the CRC is checked without trusting the
    Header), and reads its format version; a damaged magic, Header or copy costs nothing and is
    reported. One scan then decompresses every chunk and checks its CRC, and the MessageIndex
    records after it must be exactly those its messages imply (no claimed length is followed
    unchecked). Damage (a cut, a bad CRC, a record that does not parse) costs only the damaged
    stretch: the scan searches from the start of the damaged record for the next intact chunk
    (found by its record structure: opcode, lengths that agree, ``zstd``) and goes on; a damaged
    index is ignored. An intact chunk out of order (its times or sequence numbers go back) is not
    kept. Every chunk carries its own Schema and Channel records, so it is read without the others.
    `Recovery` lists each stretch stepped over, with its byte range, the log times around it, and
    the messages and camera frames it held, and each chunk missing between two intact ones (one
    account, robotlib.log.losses.SequenceAccount, from the per-channel sequence numbers the writer
    gives, and the summary's statistics where the summary is intact). A complete file also has its
    data-section and summary CRCs checked, so a changed byte anywhere is noticed: a log is only
    reported whole when every byte checks out.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise BadInput(f"no such log file: {self.path}")
        if not self.path.is_file():
            raise BadInput(f"{self.path} is not a file")
        self._file: BinaryIO = open(self.path, "rb")  # noqa: SIM115
        self._info: LogInfo | None = None
        try:
            self._size = self.path.stat().st_size
            self._open()
        except BaseException:
            self._file.close()
            raise

    # --- public API -------------------------------------------------------------------

    @property
    def info(self) -> LogInfo:
        """Topics, counts, times, chunks and recovery status (scans the log once)."""
        if self._info is None:
            for _ in self._walk():
                pass
        assert self._info is not None
        return self._info

    @property
    def format_version(self) -> str:
        return self._version

    def messages(self, topics: Iterable[str] | None = None, start_ns: int | None = None,
                 end_ns: int | None = None) -> Iterator[LogMessage]:
        """Messages on ``topics`` (all if None) with ``start_ns <= log time < end_ns``.

        Times are absolute log times in ns; the log starts at ``info.start_ns`` (see
        `relative_ns`). Messages stop where a damaged log's readable data stops.
        """
        wanted = None if topics is None else {T.topic(t).name for t in topics}
        lo = -1 if start_ns is None else start_ns
        hi = 2**64 if end_ns is None else end_ns
        if self._info is None and start_ns is None and end_ns is None:
            chunks: Iterator[tuple[list[Any], dict[int, _Channel]]] = (
                (records, parser.channels) for _, records, parser in self._walk())
        else:
            chunks = self._indexed(lo, hi)
        camera: dict[str, Any] | None = None  # the last camera model checked
        for records, channels in chunks:
            for cid, log_ns, seq, data in records:
                topic = channels[cid].topic
                if (wanted is None or topic in wanted) and lo <= log_ns < hi:
                    where = f"{self.path}: {topic} message at {log_ns} ns"
                    message = S.decode_message(topic, data, where, camera)
                    if topic == T.FRAME and message["camera"] != camera:
                        camera = copy.deepcopy(message["camera"])  # the caller may mutate theirs
                    yield LogMessage(topic, log_ns, seq, message)

    def relative_ns(self, t_s: float) -> int:
        """Seconds from the log start -> absolute log time in ns."""
        return (self.info.start_ns or 0) + round(t_s * 1e9)

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> LogReader:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # --- reading ----------------------------------------------------------------------

    def _indexed(self, lo: int, hi: int) -> Iterator[tuple[list[Any], dict[int, _Channel]]]:
        info = self.info
        parser = _ChunkParser()
        parser.schemas, parser.channels = dict(self._schemas), dict(self._channels)
        for chunk in info.chunks:
            if chunk.end_ns < lo or chunk.start_ns >= hi:
                continue
            body = self._read_at(chunk.start_byte + 9, chunk.end_byte - chunk.start_byte - 9)
            try:
                _, _, records = parser.parse(body)
            except _Damage as exc:
                raise BadInput(f"{self.path} changed while it was read ({exc})") from None
            yield records, parser.channels

    def _read_at(self, pos: int, n: int) -> memoryview:
        self._file.seek(pos)
        data = self._file.read(n)
        if len(data) != n:
            raise BadInput(f"{self.path} changed while it was read (short read)")
        return memoryview(data)

    def _record(self, pos: int, limit: int) -> tuple[int, memoryview, int]:
        """The record at ``pos``: (opcode, body, end). Raises _Damage naming the problem."""
        size = self._size
        if size - pos < 9:
            raise _Damage(f"the file ends inside a record header at byte {pos}")
        op, length = _REC.unpack(self._read_at(pos, 9))
        if length > size - pos - 9:
            raise _Damage(f"the record at byte {pos} needs {length} bytes; the file ends "
                          f"{size - pos - 9} bytes later")
        if length > limit:
            raise _Damage(f"the record at byte {pos} claims {length} bytes (limit {limit})")
        return op, self._read_at(pos + 9, length), pos + 9 + length

    def _open(self) -> None:
        """Identify the log and take its metadata; remember where the chunks begin.

        The metadata is the first Metadata record ``imitation-log`` that parses and passes
        its CRC, found after the Header or, if that is damaged, by its name (the writer puts
        `METADATA_COPIES` identical copies in a row). A damaged magic, Header or metadata copy
        is noted (`_head_problems`, reported by the scan) and costs nothing as long as one
        copy is intact; without one, or with another profile and no metadata of ours, the
        file is refused (BadInput).
        """
        where = str(self.path)
        head = self._header()
        problems = list(head.damage)
        failed: list[tuple[int, str]] = []  # metadata records that did not check out
        chosen: tuple[int, int, bytes, dict[str, str], str] | None = None
        for p in self._metadata_candidates(head.end):
            try:
                end, body, fields = self._metadata_at(p)
            except _Damage as exc:
                failed.append((p, str(exc)))
                continue
            library = _verified_library(fields, head.library)
            if library is None:
                failed.append((p, "it fails its CRC"))
                continue
            chosen = (p, end, body, fields, library)
            break
        if chosen is None:
            self._refuse(where, head, failed)
        p, end, body, fields, library = chosen
        if head.end is None:  # the Header did not parse: it is everything before the metadata
            problems[-1] = f"bytes 8-{p}: {problems[-1]}"
        version = fields.get("format_version")
        if version not in S.SUPPORTED_VERSIONS:
            raise BadInput(f"{where}: log format version {version!r} is not supported "
                           f"(this reader knows {', '.join(S.SUPPORTED_VERSIONS)})")
        if head.profile is not None and head.profile != S.PROFILE:
            problems.append(f"the Header record at byte 8 is damaged: its profile reads "
                            f"{head.profile!r}, the metadata's CRC says {S.PROFILE!r}")
        if head.library is not None and head.library != library:
            problems.append(f"the Header record at byte 8 is damaged: its library reads "
                            f"{head.library!r}, the metadata says {library!r}")
        first = head.end if head.end is not None and head.end < p else \
            min((f for f, _ in failed if f < p), default=None)
        if first is not None:
            why = next((w for f, w in failed if f == first), "it does not parse")
            problems.append(f"bytes {first}-{p}: the metadata record is damaged ({why}); its "
                            f"copy at byte {p} is intact and used (nothing lost)")
        # where the data section's records begin (after the metadata copies, or at the first
        # damaged record there: a chunk damaged past recognition may be that record), and
        # where the chunks are searched from
        self._records_start, self._data_start = self._after_metadata(end, body, problems)
        self._version: str = version
        self._library = library
        self._metadata = {k: v for k, v in fields.items() if k not in RESERVED_METADATA}
        self._head_problems = problems

    def _refuse(self, where: str, head: _Header, failed: list[tuple[int, str]]) -> NoReturn:
        """No metadata copy checks out: say why the file is not a readable log."""
        if "magic" in " ".join(head.damage):
            raise BadInput(f"{where} is not an MCAP file (bad magic)")
        if head.profile is not None and head.profile != S.PROFILE and not head.damage:
            raise BadInput(f"{where} is an MCAP file but not an imitation log "
                           f"(profile {head.profile!r}, expected {S.PROFILE!r})")
        if head.profile is None:
            raise BadInput(f"{where}: the MCAP header is gone or damaged ({head.damage[-1]}), "
                           "and no metadata record checks out; nothing can be recovered")
        if any(w == "it fails its CRC" for _, w in failed):
            raise BadInput(f"{where}: the log's metadata record fails its CRC (it or the "
                           "Header is damaged); nothing can be recovered")
        why = failed[0][1] if failed else "there is none"
        raise BadInput(f"{where}: the log's metadata record is gone or damaged ({why}); "
                       "nothing can be recovered")

    def _header(self) -> _Header:
        """The magic and the Header record, read without trusting the Header's length."""
        damage = []
        if self._size < 8 or bytes(self._read_at(0, 8)) != MAGIC:
            damage.append("the leading magic (bytes 0-7) is damaged")
        n = min(self._size - 8, 9 + MAX_HEADER_BYTES)
        if n < 9:
            return _Header(None, None, None, [*damage, "the file ends inside the Header"])
        buf = self._read_at(8, n)
        op, length = _REC.unpack_from(buf, 0)
        if op != Opcode.HEADER:
            damage.append(f"the Header record's opcode (byte 8) is 0x{op:02x}, not 0x01")
        b = _Body(buf, 9)
        try:
            raw_profile, raw_library = bytes(b.take(b.u32())), bytes(b.take(b.u32()))
        except _Damage as exc:
            return _Header(None, None, None, [*damage, f"the Header record at byte 8 does "
                                                        f"not parse ({exc})"])
        if length != b.pos - 9:
            damage.append(f"the Header record's length (bytes 9-16) is {length}, its strings "
                          f"take {b.pos - 9} bytes")
        try:  # a damaged profile is reported as it reads; the library is checked by the CRC
            library: str | None = raw_library.decode("utf-8")
        except UnicodeDecodeError:
            library = None
            damage.append(f"the Header record's library string (bytes "
                          f"{8 + b.pos - len(raw_library)}-{8 + b.pos}) is not UTF-8")
        return _Header(raw_profile.decode("utf-8", "replace"), library, 8 + b.pos, damage)

    def _metadata_candidates(self, after_header: int | None) -> Iterator[int]:
        """Where a metadata record may start: after the Header, then wherever its name is."""
        if after_header is not None:
            yield after_header
        stop = min(self._size, _HEAD_SCAN_BYTES)
        for at in self._find(_METADATA_SIGNATURE, 8 + 9, stop):
            p = at - 9
            if p != after_header and self._read_at(p, 1)[0] == Opcode.METADATA:
                yield p

    def _metadata_at(self, pos: int) -> tuple[int, bytes, dict[str, str]]:
        """The Metadata record ``imitation-log`` at ``pos``: (end, body, fields)."""
        op, body, end = self._record(pos, MAX_HEADER_BYTES)
        if op != Opcode.METADATA:
            raise _Damage(f"the record at byte {pos} is not the log's Metadata")
        b = _Body(body)
        name, fields = b.text(), b.string_map()
        b.done()
        if name != S.METADATA_NAME:
            raise _Damage(f"the metadata record is {name!r}")
        return end, bytes(body), fields

    def _after_metadata(self, pos: int, body: bytes, problems: list[str]) -> tuple[int, int]:
        """Where the records after the metadata copy ending at ``pos`` begin, past the
        identical copies that follow it, and where the chunks begin. A damaged record there
        (a damaged copy) is noted, and the chunks are searched for after it."""
        while pos < self._size and not (self._looks_like_chunk(pos) or self._is_data_end(pos)):
            try:
                end, copy_body, _ = self._metadata_at(pos)
                if copy_body != body:
                    raise _Damage("it differs from the copy before it")
            except _Damage as exc:
                nxt = self._next_chunk(pos + 1)
                stop = nxt if nxt is not None else self._size
                problems.append(f"bytes {pos}-{stop}: the record after the log's metadata (its "
                                f"second copy) is damaged ({exc}); the first copy is used")
                return pos, pos if nxt is None else nxt
            pos = end
        return pos, pos

    def _walk(self) -> Iterator[tuple[ChunkInfo, list[Any], _ChunkParser]]:
        """Scan the chunks in file order, yield each one kept; set `_info` at the end.

        No length is followed unchecked: a chunk must parse and pass its CRC, and the
        MessageIndex records after it must be exactly those its messages imply (so a damaged
        index, or a chunk whose opcode turned into an index's, is never stepped over by its
        claimed length). Damage anywhere in the data section is stepped over from the start of
        the damaged record: the scan resumes at the next intact chunk (`_next_chunk`) and
        records the stretch in between. A chunk that is intact but out of order (its
        messages go back in time or in their sequence numbers) is not kept: its messages
        are counted as lost there, or, if every one was read already, it is reported as a
        repeat. What is lost is counted once, by `SequenceAccount`, for every reader.
        """
        pos = self._data_start
        problems: list[str] = list(self._head_problems)  # damage that cost no message
        # the data-section CRC so far; None once damage was stepped over
        scan = _Scan(problems, None if problems else zlib.crc32(self._read_at(0, pos)),
                     data_end=self._size, seqs=SequenceAccount(self._records_start))
        parser = _ChunkParser()
        while True:
            try:
                op, body, end = self._record(pos, MAX_RECORD_BYTES)
                if op == Opcode.CHUNK:
                    kept = self._chunk(scan, parser, pos, end, body)
                    if kept is not None:
                        yield kept[0], kept[1], parser
                    at, pos = pos, end  # damage in its index starts at its end
                    pos, scan.crc = self._after_index(at, end, parser, body, scan.crc,
                                                      scan.problems)
                    continue
                if op == Opcode.DATA_END:
                    b = _Body(body)
                    stored_crc = b.u32()
                    b.done()
                    if scan.crc is not None and stored_crc != scan.crc:
                        scan.problems.append("the data-section CRC does not match (a record "
                                             "outside the chunks is damaged; the messages come "
                                             "from CRC-checked chunks)")
                    scan.data_end = pos
                    end_problems, scan.stats = self._check_end(end)
                    scan.problems += end_problems
                    break
                raise _Damage(f"unexpected record opcode 0x{op:02x}")
            except _Damage as exc:
                nxt = self._step_over(scan, pos, exc)
                if nxt is None:
                    break
                pos = nxt
        self._finish(scan, parser, pos)

    def _chunk(self, scan: _Scan, parser: _ChunkParser, pos: int, end: int, body: memoryview
               ) -> tuple[ChunkInfo, list[Any]] | None:
        """Parse and check the chunk [pos, end) and account for it: kept (its info and
        records), or intact but out of order (None: its messages are counted as lost)."""
        h0, h1, records = parser.parse(body)
        runs = _sequence_runs(records)
        if runs is None:
            scan.seqs.reliable = False  # not numbered one by one by the writer
        t0, t1 = records[0][1], records[-1][1]  # CRC-checked, unlike the header
        why = _out_of_order(t0, scan.last_ns, runs or {}, scan.last_seq)
        if why is not None:
            x = LostStretch(pos, end, f"the chunk at byte {pos} is intact but {why}",
                            scan.last_ns, content=runs or {})
            scan.lost.append(x)
            scan.seqs.lost(x)
            return None
        if (h0, h1) != (t0, t1):
            scan.problems.append(f"the chunk at byte {pos} has a damaged time range in its "
                                 "header (its messages are CRC-checked and kept)")
        for cid, log_ns, _seq, data in records:
            c = scan.counts.setdefault(cid, [0, log_ns, log_ns])
            c[0] += 1
            c[2] = log_ns
            if parser.channels[cid].topic == T.FRAME:
                scan.frame_times.append(log_ns)
                if scan.frame_size is None:
                    scan.frame_size = self._frame_size(data)
        for cid, (_, seq_end) in (runs or {}).items():
            scan.last_seq[cid] = seq_end - 1
        for x in reversed(scan.lost):
            if x.before_ns is not None:
                break
            x.before_ns = t0
        scan.last_ns = t1
        chunk = ChunkInfo(pos, end, t0, t1, len(records))
        scan.chunks.append(chunk)
        scan.seqs.kept(KeptChunk(pos, end, t0, t1, runs or {}))
        return chunk, records

    def _step_over(self, scan: _Scan, pos: int, exc: _Damage) -> int | None:
        """Record the damage at ``pos`` as a lost stretch up to the next intact chunk; where the
        scan goes on (None: at the end of the data section, found from the footer if it can)."""
        reason = str(exc) if "at byte" in str(exc) else f"record at byte {pos}: {exc}"
        nxt = self._next_chunk(pos + 1)
        summary = None if nxt is not None else self._summary_from_footer(pos)
        stop = nxt if nxt is not None else summary if summary is not None else self._size
        lost = scan.lost
        if lost and lost[-1].end_byte == pos and lost[-1].content is None:
            lost[-1].end_byte = stop  # no good chunk since: one stretch
        else:
            lost.append(LostStretch(pos, stop, reason, scan.last_ns))
            scan.seqs.lost(lost[-1])
        scan.crc = None
        if nxt is None and summary is not None:  # the data section's end, found from the footer
            scan.data_end = summary
            end_problems, scan.stats = self._check_end(summary + _DATA_END_BYTES)
            scan.problems += end_problems
        return nxt

    def _finish(self, scan: _Scan, parser: _ChunkParser, pos: int) -> None:
        """Set `_info` from the scan: what was read, and what was lost (`Recovery`)."""
        chunks, lost, problems = scan.chunks, scan.lost, scan.problems
        if not chunks:
            where = lost[0].start_byte if lost else pos
            why = lost[0].reason if lost else "no chunk"
            if lost or problems:
                raise BadInput(f"{self.path} is damaged or truncated before its first complete "
                               f"chunk (at byte {where}: {why}); nothing can be recovered")
        self._schemas, self._channels = parser.schemas, parser.channels
        topic_of = {c: ch.topic for c, ch in parser.channels.items()}
        stretches = []
        for x in scan.seqs.finish(scan.stats, scan.data_end):
            frozen = x.freeze(topic_of)
            if frozen.messages == 0 and frozen.frames == (0, 0):  # damage that cost nothing
                problems.append(f"bytes {x.start_byte}-{x.end_byte}: {x.reason} (no message "
                                "was lost)")
            else:
                stretches.append(frozen)
        topics = tuple(TopicInfo(parser.channels[c].topic,
                                 T.BY_NAME[parser.channels[c].topic].schema_name,
                                 n, t0, t1) for c, (n, t0, t1) in sorted(scan.counts.items()))
        start_ns = chunks[0].start_ns if chunks else None
        n_read = sum(c.n_messages for c in chunks)
        recovery = None
        if stretches or problems:
            recovery = Recovery(self._size, tuple(stretches), tuple(problems), n_read,
                                len(scan.frame_times), scan.last_ns, start_ns)
        self._info = LogInfo(self.path, self._size, self._version, self._library,
                             self._metadata, topics, tuple(chunks), n_read,
                             start_ns, chunks[-1].end_ns if chunks else None, scan.frame_size,
                             tuple(scan.frame_times), recovery)

    def _after_index(self, pos: int, end: int, parser: _ChunkParser, body: memoryview,
                     crc: int | None, problems: list[str]) -> tuple[int, int | None]:
        """Step over the MessageIndex records after the chunk [pos, end): where the next
        record starts, and the data-section CRC so far.

        The index must be exactly what the chunk's messages imply. A damaged one is ignored
        (reported; it costs nothing, the scan rebuilds what it needs) and its claimed
        lengths are not followed: the scan goes on after the bytes the right index would
        take if a chunk or the DataEnd record starts there, else raises _Damage at ``end``
        so that the next intact record is searched for from there.
        """
        if crc is not None:
            crc = zlib.crc32(body, zlib.crc32(_REC.pack(Opcode.CHUNK, len(body)), crc))
        want = parser.index_records()
        n = min(len(want), self._size - end)
        if bytes(self._read_at(end, n)) == want:
            return end + len(want), None if crc is None else zlib.crc32(want, crc)
        if want and (self._looks_like_chunk(end) or self._is_data_end(end)):
            problems.append(f"the chunk at byte {pos} has no message index (nothing lost)")
            return end, None
        nxt = end + len(want)
        if self._looks_like_chunk(nxt) or self._is_data_end(nxt):
            problems.append(f"the message index of the chunk at byte {pos} (bytes {end}-{nxt}) "
                            "is damaged (ignored: the chunk's messages are CRC-checked)")
            return nxt, None
        raise _Damage(f"the message index after the chunk at byte {pos} is damaged or "
                      f"missing, and no record starts after it at byte {nxt}")

    def _is_data_end(self, pos: int) -> bool:
        if self._size - pos < _DATA_END_BYTES:
            return False
        return _REC.unpack(self._read_at(pos, 9)) == (Opcode.DATA_END, 4)

    def _next_chunk(self, start: int) -> int | None:
        """The first position >= ``start`` where an intact-looking chunk record begins.

        A chunk record is opcode 0x06, its u64 length, three u64 and a u32 (times, size, CRC),
        then the compression ``zstd`` with its u32 length and the u64 length of the data,
        which together must fill the record. Only the writer's zstd chunks are looked for.
        """
        for at in self._find(_CHUNK_SIGNATURE, start + _SIGNATURE_OFFSET, self._size):
            if self._looks_like_chunk(at - _SIGNATURE_OFFSET):
                return at - _SIGNATURE_OFFSET
        return None

    def _find(self, sig: bytes, start: int, stop: int) -> Iterator[int]:
        """Every position in [start, stop) where ``sig`` begins, in order (read by blocks)."""
        block = 1 << 20
        at = start
        while at < stop:
            buf = bytes(self._read_at(at, min(block + len(sig) - 1, stop - at)))
            i = buf.find(sig)
            while 0 <= i < block:
                yield at + i
                i = buf.find(sig, i + 1)
            at += block

    def _looks_like_chunk(self, pos: int) -> bool:
        if self._size - pos < _SIGNATURE_OFFSET + len(_CHUNK_SIGNATURE) + 8:
            return False
        head = self._read_at(pos, _SIGNATURE_OFFSET + len(_CHUNK_SIGNATURE) + 8)
        op, length = _REC.unpack_from(head, 0)
        (n_data,) = _U64.unpack_from(head, _SIGNATURE_OFFSET + len(_CHUNK_SIGNATURE))
        return (op == Opcode.CHUNK and length <= min(MAX_RECORD_BYTES, self._size - pos - 9)
                and length == 8 * 3 + 4 + 4 + 4 + 8 + n_data)

    def _frame_size(self, data: memoryview) -> tuple[int, int]:
        try:
            header, _ = S.decode_frame_header(data, str(self.path))
        except BadInput as exc:
            raise _Damage(f"the first camera frame is malformed: {exc}") from None
        return int(header["width_px"]), int(header["height_px"])

    def _summary_from_footer(self, after: int) -> int | None:
        """Where the DataEnd record starts, found from the footer (None if that fails).

        The DataEnd record itself may be the damage: the summary the footer points at is
        trusted only through its own CRC (`_check_end`), not through the DataEnd record.
        """
        tail = 9 + 20 + 8
        if self._size - after < tail + _DATA_END_BYTES:
            return None
        footer = self._read_at(self._size - tail, tail)
        op, length = _REC.unpack_from(footer, 0)
        if op != Opcode.FOOTER or length != 20 or bytes(footer[29:]) != MAGIC:
            return None
        data_end = _U64.unpack_from(footer, 9)[0] - _DATA_END_BYTES
        if not after <= data_end <= self._size - tail - _DATA_END_BYTES:
            return None
        return data_end

    def _check_end(self, pos: int) -> tuple[list[str], dict[int, int] | None]:
        """After DataEnd at ``pos``: the summary CRC, footer and closing magic.

        Returns the problems found and, if the summary is intact, its per-channel message
        counts (from the Statistics record).
        """
        size = self._size
        tail = 9 + 20 + 8
        if size - pos < tail:
            return ["the summary or footer is cut off"], None
        footer = self._read_at(size - tail, tail)
        op, length = _REC.unpack_from(footer, 0)
        summary_start = _U64.unpack_from(footer, 9)[0]
        (summary_crc,) = struct.unpack_from("<I", footer, 25)
        n_summary = size - tail - pos
        if op != Opcode.FOOTER or length != 20 or bytes(footer[29:]) != MAGIC:
            return ["the footer or closing magic is missing or damaged"], None
        if summary_start != pos or n_summary > MAX_RECORD_BYTES:
            return ["the footer does not point at the summary"], None
        summary = self._read_at(pos, n_summary)
        calc = zlib.crc32(bytes(footer[:25]), zlib.crc32(summary))
        if calc != summary_crc:
            return ["the summary CRC does not match"], None
        try:
            return [], _statistics(summary)
        except _Damage as exc:
            return [f"the summary does not parse ({exc})"], None


_METADATA_SIGNATURE = struct.pack("<I", len(S.METADATA_NAME)) + S.METADATA_NAME.encode()
_HEAD_SCAN_BYTES = 8 + 2 * (9 + MAX_HEADER_BYTES)  # the first metadata copy starts before this
_DATA_END_BYTES = 9 + 4  # a DataEnd record: opcode, length, the data-section CRC
_CHUNK_SIGNATURE = b"\x04\x00\x00\x00zstd"  # the compression field of a zstd chunk
_SIGNATURE_OFFSET = 9 + 8 + 8 + 8 + 4  # from the record start: header, times, size, CRC


@dataclass(frozen=True)
class _Header:
    """The Header record as read: its strings (None if they do not parse), where the record
    after it starts by those strings' lengths, and what is wrong with it."""

    profile: str | None
    library: str | None
    end: int | None
    damage: list[str]


def _verified_library(fields: dict[str, str], header_library: str | None) -> str | None:
    """The library string with which ``fields`` pass their CRC (None: they do not).

    The CRC covers the profile, the library and the fields. The library is the Header's, or,
    in a log that repeats it among its fields (the writer's since the metadata is written
    twice), that copy: the metadata is then checked without trusting the Header at all. For
    an older log (one copy, no such field) whose Header string is damaged, this program's own
    library string is tried last: it fits a log written by the same versions.
    """
    for library in (header_library, fields.get("library"), LIBRARY):
        if library is not None and fields.get("crc32") == S.metadata_crc(S.PROFILE, library,
                                                                          fields):
            return library
    return None


def _sequence_runs(records: list[tuple[int, int, int, memoryview]],
                   ) -> dict[int, tuple[int, int]] | None:
    """Each channel's sequence numbers in a chunk as [first, end); None unless each channel's
    numbers go up one by one (as the writer gives them)."""
    runs: dict[int, list[int]] = {}
    for cid, _, seq, _ in records:
        r = runs.get(cid)
        if r is None:
            runs[cid] = [seq, seq + 1]
        elif seq != r[1]:
            return None
        else:
            r[1] = seq + 1
    return {c: (a, b) for c, (a, b) in runs.items()}


def _out_of_order(first_ns: int, last_ns: int | None, runs: dict[int, tuple[int, int]],
                  last_seq: dict[int, int]) -> str | None:
    """Why a chunk cannot follow the chunks kept so far (None if it can)."""
    if any(a <= last_seq.get(c, -1) for c, (a, _) in runs.items()):
        return "its sequence numbers go back (out of order, or a repeat)"
    if last_ns is not None and first_ns < last_ns:
        return "out of order (its messages go back in time)"
    return None


def _statistics(summary: memoryview) -> dict[int, int] | None:
    """The per-channel message counts of the summary's Statistics record (None if absent)."""
    pos = 0
    while pos < len(summary):
        if len(summary) - pos < 9:
            raise _Damage("a summary record header is cut off")
        op, length = _REC.unpack_from(summary, pos)
        if length > len(summary) - pos - 9:
            raise _Damage("a summary record overruns the summary")
        if op == Opcode.STATISTICS:
            b = _Body(summary, pos + 9, pos + 9 + length)
            b.take(8 + 2 + 4 * 4 + 8 + 8)
            n = b.u32()
            sub = _Body(summary, b.pos, b.pos + n)
            b.take(n)
            b.done()
            out = {}
            while sub.pos < sub.end:
                cid = sub.u16()
                out[cid] = sub.u64()
            return out
        pos += 9 + length
    return None

"""Crash-safe writer of perception logs (MCAP, format in logs/README.md; DESIGN.md §10).

`LogWriter` builds the file from the `mcap` library's record types: self-contained zstd chunks
(each repeats the Schema and Channel records of its topics), the log's metadata twice, a
summary. A process killed at any instant leaves every closed chunk readable (`LogReader`
recovers them and says what was lost), and nothing is destroyed: a recording in progress is
``OUT.partial``, moved to ``OUT`` only when complete. `LogWriter`'s docstring has the layout
and the rules.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import os
import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO

import zstandard
from mcap import __version__ as MCAP_VERSION
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Message,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from robotlib.common.errors import BadInput
from robotlib.common.output_files import check_destination, commit_file
from robotlib.log import schema as S
from robotlib.log import topics as T

try:
    import fcntl
except ImportError:  # not POSIX: no lock; the partial file's name still guards it
    fcntl = None  # type: ignore[assignment]

PARTIAL_SUFFIX = ".partial"

MAGIC = bytes([137, 77, 67, 65, 80, 48, 13, 10])
LIBRARY = f"robotlib.log/{S.FORMAT_VERSION} mcap-python/{MCAP_VERSION}"
MAX_MESSAGE_BYTES = 16 * 1024 * 1024  # the reader caps a decompressed chunk at 64 MiB
ZSTD_LEVEL = 3
METADATA_COPIES = 2  # the Metadata record, written this many times in a row after the Header
RESERVED_METADATA = ("format_version", "library", "crc32")  # fields the writer sets itself


@dataclass(frozen=True)
class ChunkWritten:
    """Where a chunk ended up: its record spans [start_byte, end_byte) of the file."""

    start_byte: int
    end_byte: int
    n_messages: int
    messages_total: int  # messages in this chunk and all before it


class LogWriter:
    """Write a perception log message by message.

    >>> import tempfile, pathlib
    >>> from robotlib.log import topics
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "run.mcap"
    >>> with LogWriter(path, metadata={"scene": "default"}) as log:
    ...     log.write(topics.CONTROLLER_STATE, {"state": "idle"}, log_time_ns=0)
    >>> path.stat().st_size > 0
    True

    Parameters
    ----------
    path : the log file; it appears when the log is closed. Until then the recording is
        ``path.partial`` (`partial_path`). An existing file is refused unless ``overwrite``,
        and is replaced only by a complete log. Anything but a regular file (a symlink, a
        device, a FIFO) is refused.
    metadata : extra str -> str fields stored in the ``imitation-log`` metadata record.
    chunk_duration_s : close a chunk once it spans this much log time (seconds).
    chunk_bytes : close a chunk once its uncompressed records reach this size.
    fsync : also ``os.fsync`` after each chunk (survives power loss, not just a crash).
    staging : where the log is written until it is complete (default ``path.partial``), for
        a writer whose input is ``path.partial`` itself (`robotlib log recover`).

    The file is built from the `mcap` library's record types. Layout: magic, Header (profile
    ``imitation-log``), the Metadata record ``imitation-log`` (format version, the Header's library
    string, CRC of the header strings and fields) twice, byte for byte (`METADATA_COPIES`: one
    damaged copy loses nothing, even in a log cut off before its summary), then zstd Chunks, each
    followed by its MessageIndex records, then DataEnd (with the data-section CRC), the summary and
    the Footer. Every chunk is self-contained: it repeats the Schema and Channel records of the
    topics it carries, so any complete chunk can be read without the others.

    Crash safety: a chunk is closed when it spans ``chunk_duration_s`` of log time or reaches
    ``chunk_bytes``, and is then handed to the OS (``flush``; ``fsync=True`` also forces it to the
    disk). A process killed at any instant leaves every closed chunk readable; `LogReader` recovers
    them and says what was lost.

    Nothing is destroyed (robotlib.common.output_files): a recording in progress is
    ``OUT.partial``, beside ``OUT``, locked by the writing process; only a complete log (closed
    without an error) is moved to ``OUT``, in one rename, and only then does it replace an existing
    ``OUT`` (``overwrite``). After a kill ``OUT.partial`` is left, readable, for ``robotlib log
    recover OUT.partial OUT``; a new writer refuses to start while it is there. After an error in
    the with-block the partial log is closed properly and kept if it holds messages (removed if it
    holds none); ``OUT`` is left as it was.
    """

    def __init__(self, path: str | os.PathLike[str], *, metadata: Mapping[str, str] | None = None,
                 chunk_duration_s: float = 0.5, chunk_bytes: int = 4 * 1024 * 1024,
                 fsync: bool = False, overwrite: bool = False,
                 staging: str | os.PathLike[str] | None = None) -> None:
        if not chunk_duration_s > 0 or chunk_bytes < 1024:
            raise BadInput("chunk_duration_s must be > 0 and chunk_bytes >= 1024")
        extra = dict(metadata or {})
        for k, v in extra.items():
            if not isinstance(k, str) or not isinstance(v, str):
                raise BadInput(f"log metadata must map str to str, got {k!r}: {v!r}")
            if k in RESERVED_METADATA:
                raise BadInput(f"log metadata key {k!r} is reserved")
            try:
                k.encode("utf-8"), v.encode("utf-8")
            except UnicodeEncodeError:  # e.g. a file name that is not UTF-8
                raise BadInput(f"log metadata must be UTF-8 text, got {k!r}: {v!r}") from None
        self.path = check_destination(path, "file", overwrite=overwrite)
        self.partial_path = partial_path(self.path) if staging is None else Path(staging)
        self._overwrite = overwrite
        self._file: BinaryIO = _open_partial(self.partial_path)
        try:
            self._start(extra, chunk_duration_s, chunk_bytes, fsync)
        except BaseException:  # nothing written yet: nothing is left behind
            self._file.close()
            self.partial_path.unlink(missing_ok=True)
            raise

    def _start(self, extra: dict[str, str], chunk_duration_s: float, chunk_bytes: int,
               fsync: bool) -> None:
        self._chunk_ns = int(chunk_duration_s * 1e9)
        self._chunk_bytes = int(chunk_bytes)
        self._fsync = fsync
        self._cctx = zstandard.ZstdCompressor(level=ZSTD_LEVEL)
        self._crc = 0  # CRC-32 of the data section so far
        self._pos = 0
        self._closed = False
        self._sequence: dict[int, int] = {}
        self._counts: dict[int, int] = {}
        self._used: set[int] = set()
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self.chunks: list[ChunkWritten] = []
        self._n_messages = 0
        self._first_ns: int | None = None
        self._last_ns: int | None = None
        self._chunk_start: int  # the chunk state: set by _reset_chunk, here and after each flush
        self._chunk_end: int
        self._reset_chunk()

        fields = {"format_version": S.FORMAT_VERSION,
                  "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
                  **extra, "library": LIBRARY}
        fields["crc32"] = S.metadata_crc(S.PROFILE, LIBRARY, fields)
        self._emit(MAGIC)
        b = RecordBuilder()
        Header(profile=S.PROFILE, library=LIBRARY).write(b)
        self._emit(b.end())
        Metadata(name=S.METADATA_NAME, metadata=fields).write(b)
        data = b.end()
        for _ in range(METADATA_COPIES):
            self._metadata_indexes.append(MetadataIndex(self._pos, len(data), S.METADATA_NAME))
            self._emit(data)
        self._file.flush()

    # --- public API -------------------------------------------------------------------

    @property
    def messages_written(self) -> int:
        return self._n_messages

    def write(self, topic: str, message: Mapping[str, Any], log_time_ns: int) -> None:
        """Check ``message`` against the topic's schema and append it at ``log_time_ns``.

        Log times are integer nanoseconds and must not decrease. A frame message carries its
        YUYV bytes under ``data``.
        """
        if self._closed:
            raise BadInput("the log is closed")
        T.topic(topic)
        if not isinstance(log_time_ns, int) or isinstance(log_time_ns, bool) \
                or not 0 <= log_time_ns < 2**63:
            raise BadInput(f"log_time_ns must be an int in [0, 2^63), got {log_time_ns!r}")
        if self._last_ns is not None and log_time_ns < self._last_ns:
            raise BadInput(f"log times must not decrease: {log_time_ns} after {self._last_ns}")
        data = S.encode_message(topic, message)
        if len(data) > MAX_MESSAGE_BYTES:
            raise BadInput(f"{topic}: a message of {len(data)} bytes exceeds "
                           f"{MAX_MESSAGE_BYTES}")
        if self._chunk_n and (log_time_ns - self._chunk_start >= self._chunk_ns
                              or self._chunk_buf.count + len(data) > self._chunk_bytes):
            self.flush()
        cid = T.NAMES.index(topic) + 1
        if cid not in self._chunk_channels:
            self._define(cid)
        seq = self._sequence.get(cid, 0)
        self._sequence[cid] = seq + 1
        self._chunk_index.setdefault(cid, []).append((log_time_ns, self._chunk_buf.count))
        Message(channel_id=cid, log_time=log_time_ns, data=data, publish_time=log_time_ns,
                sequence=seq).write(self._chunk_buf)
        if not self._chunk_n:
            self._chunk_start = log_time_ns
        self._chunk_n += 1
        self._chunk_end = log_time_ns
        self._counts[cid] = self._counts.get(cid, 0) + 1
        self._n_messages += 1
        self._first_ns = log_time_ns if self._first_ns is None else self._first_ns
        self._last_ns = log_time_ns

    def flush(self) -> None:
        """Close the open chunk (if it has messages) and hand it to the OS."""
        if not self._chunk_n:
            return
        raw = self._chunk_buf.end()
        comp = self._cctx.compress(raw)
        chunk = Chunk(compression="zstd", data=comp, message_start_time=self._chunk_start,
                      message_end_time=self._chunk_end, uncompressed_crc=zlib.crc32(raw),
                      uncompressed_size=len(raw))
        b = RecordBuilder()
        chunk.write(b)
        chunk_rec = b.end()
        start = self._pos
        self._emit(chunk_rec)
        index_start = self._pos
        offsets: dict[int, int] = {}
        for cid, entries in sorted(self._chunk_index.items()):
            offsets[cid] = index_start + b.count
            MessageIndex(channel_id=cid, records=entries).write(b)
        index_rec = b.end()
        self._emit(index_rec)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=self._chunk_start, message_end_time=self._chunk_end,
            chunk_start_offset=start, chunk_length=len(chunk_rec),
            message_index_offsets=offsets, message_index_length=len(index_rec),
            compression="zstd", compressed_size=len(comp), uncompressed_size=len(raw)))
        self._file.flush()
        if self._fsync:
            os.fsync(self._file.fileno())
        self.chunks.append(ChunkWritten(start, start + len(chunk_rec), self._chunk_n,
                                        self._n_messages))
        self._reset_chunk()

    def close(self) -> None:
        """Finish the log (last chunk, data-section CRC, summary, footer) and move it to `path`.

        Raises BadInput, keeping the finished log in `partial_path`, if `path` cannot take it
        (it appeared meanwhile without ``overwrite``, or became a symlink or a device).
        """
        if self._closed:
            return
        self._finish()
        commit_file(self.partial_path, self.path, overwrite=self._overwrite)
        if self._fsync:
            _fsync_dir(self.path.parent)

    def abandon(self) -> Path | None:
        """Finish the log in `partial_path` without moving it to `path` (after a failed run).

        A log with messages is kept there (returned), for inspection or `robotlib log
        recover`; one without messages is removed (None).
        """
        if self._closed:
            return self.partial_path if self.partial_path.exists() else None
        self._finish()
        if self._n_messages:
            return self.partial_path
        self.partial_path.unlink(missing_ok=True)
        return None

    def discard(self) -> None:
        """Close and delete the partial log; `path` is left as it was."""
        if not self._closed:
            self._closed = True
            self._file.close()
        self.partial_path.unlink(missing_ok=True)

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is None:
            self.close()
        else:  # a failed run never replaces a log; what it wrote is kept beside it
            with contextlib.suppress(Exception):
                self.abandon()

    # --- internals --------------------------------------------------------------------

    def _finish(self) -> None:
        try:
            self.flush()
            b = RecordBuilder()
            DataEnd(data_section_crc=self._crc).write(b)
            self._emit(b.end())
            self._write_summary()
            self._file.flush()
            if self._fsync:
                os.fsync(self._file.fileno())
        finally:
            self._closed = True
            self._file.close()  # also releases the lock

    def _emit(self, data: bytes) -> None:
        self._file.write(data)
        self._crc = zlib.crc32(data, self._crc)
        self._pos += len(data)

    def _reset_chunk(self) -> None:
        self._chunk_buf = RecordBuilder()
        self._chunk_index: dict[int, list[tuple[int, int]]] = {}
        self._chunk_channels: set[int] = set()
        self._chunk_n = 0
        self._chunk_start = 0
        self._chunk_end = 0

    def _schema_record(self, cid: int) -> Schema:
        topic = T.NAMES[cid - 1]
        return Schema(id=cid, name=T.BY_NAME[topic].schema_name, encoding=T.SCHEMA_ENCODING,
                      data=T.BY_NAME[topic].schema_bytes())

    def _channel_record(self, cid: int) -> Channel:
        topic = T.NAMES[cid - 1]
        return Channel(id=cid, topic=topic, message_encoding=T.BY_NAME[topic].encoding,
                       schema_id=cid, metadata={})

    def _define(self, cid: int) -> None:
        self._schema_record(cid).write(self._chunk_buf)
        self._channel_record(cid).write(self._chunk_buf)
        self._chunk_channels.add(cid)
        self._used.add(cid)

    def _write_summary(self) -> None:
        summary_start = self._pos
        b = RecordBuilder()
        groups: list[SummaryOffset] = []

        def group(opcode: Opcode, records: list[Any]) -> None:
            if not records:
                return
            begin = b.count
            for r in records:
                r.write(b)
            groups.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + begin,
                                        group_length=b.count - begin))

        used = sorted(self._used)
        group(Opcode.SCHEMA, [self._schema_record(c) for c in used])
        group(Opcode.CHANNEL, [self._channel_record(c) for c in used])
        group(Opcode.STATISTICS, [Statistics(
            message_count=self._n_messages, schema_count=len(used), channel_count=len(used),
            attachment_count=0, metadata_count=len(self._metadata_indexes),
            chunk_count=len(self._chunk_indexes),
            message_start_time=self._first_ns or 0, message_end_time=self._last_ns or 0,
            channel_message_counts=dict(sorted(self._counts.items())))])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        offsets_start = summary_start + b.count
        for g in groups:
            g.write(b)
        summary = b.end()
        crc = zlib.crc32(summary)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offsets_start),
                         crc)
        self._file.write(summary)
        self._pos += len(summary)
        Footer(summary_start=summary_start, summary_offset_start=offsets_start,
               summary_crc=crc).write(b)
        self._file.write(b.end() + MAGIC)


def partial_path(path: str | os.PathLike[str]) -> Path:
    """Where a recording to ``path`` is written until it is complete: ``path.partial``."""
    p = Path(path)
    return p.with_name(p.name + PARTIAL_SUFFIX)


def _open_partial(partial: Path) -> BinaryIO:
    """Create the partial log exclusively and lock it; refuse a live or left-over one."""
    check_destination(partial, "file")
    flags = os.O_RDWR | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(partial, flags, 0o666)
    except FileExistsError:
        if _locked(partial):
            raise BadInput(f"{partial} is being recorded by another process") from None
        final = partial.with_name(partial.name[:-len(PARTIAL_SUFFIX)])
        raise BadInput(f"{partial} is left from an interrupted recording: recover it "
                       f"(robotlib log recover {partial} {final}) or delete it") from None
    if fcntl is not None:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    return os.fdopen(fd, "wb")


def _locked(path: Path) -> bool:
    """True if another process holds the writer's lock on ``path``."""
    if fcntl is None:
        return False
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)
    return False


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)

"""What a damaged or cut-off perception log lost, and why (DESIGN.md §10).

`LostData` is one damaged stretch the reader (`robotlib.log.reader`) stepped over and what it
held; `Recovery` is all of it, with what was read. While the reader scans, `LostStretch`
collects a stretch, `KeptChunk` a chunk it kept, and `SequenceAccount` counts the messages
lost from the writer's per-channel sequence numbers (and the summary's statistics, where the
summary is intact).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from robotlib.log import topics as T


@dataclass(frozen=True)
class LostData:
    """One damaged stretch of a log that the reader stepped over, and what it held.

    Times are absolute log times (ns). ``messages`` and ``frames`` are None where they cannot
    be known (the stretch runs to the end of a file without an intact summary, or the
    writer did not number its messages one by one).
    """

    start_byte: int  # the stretch is bytes [start_byte, end_byte) of the file
    end_byte: int
    reason: str
    after_ns: int | None  # the last message read before it; None: none before
    before_ns: int | None  # the first message read after it; None: none after
    messages: int | None  # messages lost in it
    frames: tuple[int, int] | None  # camera frames lost: sequence numbers [first, end)
    by_topic: tuple[tuple[str, int], ...] = ()  # messages lost per topic, where known

    @property
    def n_frames(self) -> int | None:
        return None if self.frames is None else self.frames[1] - self.frames[0]

    def describe(self, log_start_ns: int | None = None) -> str:
        what = "an unknown number of messages" if self.messages is None else \
            f"{self.messages} message{'s' * (self.messages != 1)}"
        if self.frames is not None and self.n_frames:
            a, b = self.frames
            what += f" (camera frames {a}-{b - 1})" if b - a > 1 else f" (camera frame {a})"
        elif self.frames is None and self.messages is None:
            what += " (camera frames unknown)"
        where = f"bytes {self.start_byte}-{self.end_byte}"
        if log_start_ns is not None and self.after_ns is not None:
            where += f", after {(self.after_ns - log_start_ns) / 1e9:.3f} s"
        return f"lost {what} at {where}: {self.reason}"


@dataclass(frozen=True)
class Recovery:
    """What a damaged or cut-off log lost, and why (None on `LogInfo` for a whole log).

    ``lost`` lists the stretches stepped over, in file order; ``problems`` the damage that
    cost no message (a damaged summary, footer, index record or data-section CRC).
    """

    file_bytes: int
    lost: tuple[LostData, ...]
    problems: tuple[str, ...]
    messages_read: int
    frames_read: int
    last_log_time_ns: int | None  # the last message read, absolute
    log_start_ns: int | None = None

    @property
    def messages_lost(self) -> int | None:
        """Messages lost in all stretches; None if any count is unknown."""
        counts = [x.messages for x in self.lost]
        return None if None in counts else sum(c or 0 for c in counts)

    @property
    def frames_lost(self) -> int | None:
        """Camera frames lost in all stretches; None if any count is unknown."""
        counts = [x.n_frames for x in self.lost]
        return None if None in counts else sum(c or 0 for c in counts)

    @property
    def frame_numbers_lost(self) -> tuple[int, ...] | None:
        """The sequence numbers of the lost camera frames; None if unknown."""
        if any(x.frames is None for x in self.lost):
            return None
        return tuple(i for x in self.lost if x.frames for i in range(*x.frames))

    @property
    def stopped_at_byte(self) -> int:
        """Where the first damage starts (the whole file if only the summary is damaged)."""
        return self.lost[0].start_byte if self.lost else self.file_bytes

    @property
    def reason(self) -> str:
        return "; ".join([x.reason for x in self.lost] + list(self.problems))

    @property
    def last_log_time_s(self) -> float | None:
        """The last recovered message's time, in seconds from the log start."""
        if self.last_log_time_ns is None or self.log_start_ns is None:
            return None
        return (self.last_log_time_ns - self.log_start_ns) / 1e9

    def describe(self) -> str:
        """One line: what was read, what was lost where, and why."""
        parts = [x.describe(self.log_start_ns) for x in self.lost[:3]]
        if len(self.lost) > 3:
            parts.append(f"and {len(self.lost) - 3} more damaged stretches")
        if not self.lost:
            parts.append("no message lost, but " + "; ".join(self.problems))
        frames = f" ({self.frames_read} camera frames)" if self.frames_read else ""
        return f"recovered {self.messages_read} messages{frames}; " + "; ".join(parts)

    def to_json(self) -> dict[str, Any]:
        """The record as plain JSON (for ``log info --json`` and metrics.json)."""
        return {
            "messages_read": self.messages_read, "frames_read": self.frames_read,
            "messages_lost": self.messages_lost, "frames_lost": self.frames_lost,
            "stopped_at_byte": self.stopped_at_byte, "last_log_time_s": self.last_log_time_s,
            "problems": list(self.problems),
            "lost": [{"start_byte": x.start_byte, "end_byte": x.end_byte, "reason": x.reason,
                      "after_s": _rel(x.after_ns, self.log_start_ns),
                      "before_s": _rel(x.before_ns, self.log_start_ns),
                      "messages": x.messages, "frames": None if x.frames is None
                      else list(x.frames), "by_topic": dict(x.by_topic)} for x in self.lost],
            "describe": self.describe(),
        }


def _rel(t_ns: int | None, start_ns: int | None) -> float | None:
    return None if t_ns is None or start_ns is None else (t_ns - start_ns) / 1e9


@dataclass(eq=False)  # each stretch is itself: compared by identity
class LostStretch:
    """A lost stretch while the scan runs (frozen into `LostData` at the end).

    ``content`` is set for a chunk that was read intact but not kept (out of order, or a
    repeat): the sequence numbers it holds per channel, as ranges [first, end).
    """

    start_byte: int
    end_byte: int
    reason: str
    after_ns: int | None
    before_ns: int | None = None
    counts: dict[int, int] = field(default_factory=dict)  # channel -> messages lost here
    frames: tuple[int, int] | None = None
    unknown: bool = False  # some channel's loss here cannot be counted
    frames_unknown: bool = False
    content: dict[int, tuple[int, int]] | None = None

    def freeze(self, topic_of: dict[int, str]) -> LostData:
        frames = None if self.frames_unknown else (self.frames or (0, 0))
        by_topic = tuple((topic_of.get(c, _topic_name(c)), n)
                         for c, n in sorted(self.counts.items()) if n)
        return LostData(self.start_byte, self.end_byte, self.reason, self.after_ns,
                        self.before_ns, None if self.unknown else sum(self.counts.values()),
                        frames, by_topic)

    def credit(self, cid: int, spans: list[tuple[int, int]]) -> None:
        """Count the sequence numbers ``spans`` of channel ``cid`` as lost here."""
        n = sum(b - a for a, b in spans)
        if not n:
            return
        self.counts[cid] = self.counts.get(cid, 0) + n
        if cid == _FRAME_CID:
            lo, hi = min(a for a, _ in spans), max(b for _, b in spans)
            if self.frames is not None:
                lo, hi = min(lo, self.frames[0]), max(hi, self.frames[1])
            if hi - lo != self.counts[cid]:  # not one run of frame numbers
                self.frames_unknown = True
            self.frames = (lo, hi)

    def mark_unknown(self, cid: int) -> None:
        self.unknown = True
        self.frames_unknown |= cid == _FRAME_CID


def _topic_name(cid: int) -> str:
    return T.NAMES[cid - 1] if 1 <= cid <= len(T.NAMES) else f"channel {cid}"


_FRAME_CID = T.NAMES.index(T.FRAME) + 1  # the writer's channel ids: topic index + 1


def _subtract(spans: list[tuple[int, int]], cut: tuple[int, int]
              ) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """``spans`` without ``cut``, and the parts of ``spans`` inside ``cut``."""
    rest, inside = [], []
    c0, c1 = cut
    for a, b in spans:
        if b <= c0 or a >= c1:
            rest.append((a, b))
            continue
        if a < c0:
            rest.append((a, c0))
        if b > c1:
            rest.append((c1, b))
        inside.append((max(a, c0), min(b, c1)))
    return rest, inside


@dataclass
class KeptChunk:
    """A chunk the scan kept: where it is, its times, its sequence numbers per channel."""

    start_byte: int
    end_byte: int
    first_ns: int
    last_ns: int
    seqs: dict[int, tuple[int, int]]  # channel -> [first, end)


class SequenceAccount:
    """The one account of what a log lost, from the writer's per-channel sequence numbers.

    The writer numbers each channel's messages 0, 1, 2, ... The scan reports, in file order,
    every chunk it kept (`kept`) and every stretch it stepped over (`lost`); `finish` then
    finds each channel's missing numbers (the gaps between the chunks kept, the numbers
    before the first and, with the summary's intact statistics, after the last) and
    charges them: to the intact chunk that held them but was not kept (out of order or a
    repeat: its content is known); else to the one damaged stretch between the chunks around
    the gap (exact), or to the several there (then unknown each); and where no stretch lies
    between them, to a new stretch: a chunk missing from the file, which is reported and
    counted too. ``log info``, ``log recover`` and every reader of `Recovery` see this count.
    """

    def __init__(self, data_start: int = 0) -> None:
        self.events: list[KeptChunk | LostStretch] = []
        self.data_start = data_start  # where the data section's records begin
        self.reliable = True

    def kept(self, chunk: KeptChunk) -> None:
        self.events.append(chunk)

    def lost(self, x: LostStretch) -> None:
        self.events.append(x)

    def last_seq(self, cid: int) -> int:
        """The last sequence number of ``cid`` kept so far (-1: none)."""
        for e in reversed(self.events):
            if isinstance(e, KeptChunk) and cid in e.seqs:
                return e.seqs[cid][1] - 1
        return -1

    def finish(self, totals: dict[int, int] | None, end_byte: int) -> list[LostStretch]:
        """Charge every missing message; return all stretches in file order (new ones too).

        ``totals`` are the summary's per-channel counts (None: not intact); ``end_byte`` is
        where the data section ends (for a stretch missing after the last chunk).
        """
        events = self.events
        stretches = [e for e in events if isinstance(e, LostStretch)]
        if not self.reliable:  # not numbered one by one: nothing can be counted
            for x in stretches:
                x.unknown = x.frames_unknown = True
            return stretches
        kept = [(i, e) for i, e in enumerate(events) if isinstance(e, KeptChunk)]
        exact = [x for x in stretches if x.content is not None]
        added: dict[int, LostStretch] = {}  # event index -> the missing stretch before it
        channels = {c for _, e in kept for c in e.seqs}
        channels |= set(totals or {})
        channels |= {c for x in exact for c in x.content or {}}
        for cid in sorted(channels):
            runs = [(i, e.seqs[cid]) for i, e in kept if cid in e.seqs]
            gaps: list[tuple[int, int, int, int]] = []  # (first, end, event lo, event hi)
            prev_end, prev_i = 0, -1
            for i, (a, b) in runs:
                if a > prev_end:
                    gaps.append((prev_end, a, prev_i, i))
                prev_end, prev_i = b, i
            if totals is not None and totals.get(cid, 0) > prev_end:
                gaps.append((prev_end, totals[cid], prev_i, len(events)))
            claimed: list[tuple[int, int]] = []  # numbers charged to an intact chunk
            for x in exact:
                if x.content is None or cid not in x.content:
                    continue
                spans = [x.content[cid]]
                for r in [r for _, r in runs] + claimed:
                    spans, _ = _subtract(spans, r)
                x.credit(cid, spans)
                claimed += spans
            for a, b, lo, hi in gaps:
                spans = [(a, b)]
                for r in claimed:
                    spans, _ = _subtract(spans, r)
                if not spans:
                    continue
                between = [e for e in events[lo + 1:hi]
                           if isinstance(e, LostStretch) and e.content is None]
                if len(between) == 1:
                    between[0].credit(cid, spans)
                elif between:
                    for x in between:
                        x.mark_unknown(cid)
                else:
                    if hi not in added:
                        added[hi] = self._missing(lo, hi, end_byte)
                    added[hi].credit(cid, spans)
            if totals is None and runs:  # a channel's tail is unknown if anything is lost after
                for e in events[runs[-1][0] + 1:]:
                    if isinstance(e, LostStretch) and e.content is None:
                        e.mark_unknown(cid)
        out: list[LostStretch] = []
        for i, e in enumerate(events):
            if i in added:
                out.append(added[i])
            if isinstance(e, LostStretch):
                out.append(e)
        if len(events) in added:
            out.append(added[len(events)])
        return out

    def _missing(self, lo: int, hi: int, end_byte: int) -> LostStretch:
        """A stretch for messages missing between kept chunks ``lo`` and ``hi`` (event
        indices) where the file holds no damaged stretch: a chunk is not in the file."""
        before = self.events[lo] if lo >= 0 else None
        after = self.events[hi] if hi < len(self.events) else None
        # the missing chunk was somewhere in the bytes between the intact chunks around it
        # (its record damaged past recognition, e.g. its opcode, and skipped as unknown)
        start = before.end_byte if isinstance(before, KeptChunk) else self.data_start
        at = after.start_byte if isinstance(after, KeptChunk) else end_byte
        where = "before the first chunk" if before is None else \
            "after the last chunk" if after is None else "between two intact chunks"
        return LostStretch(start, at, f"messages are missing {where}, in bytes {start} to {at} "
                           "(a chunk not found there: unrecognisable, removed, or another "
                           "chunk written in its place)",
                     before.last_ns if isinstance(before, KeptChunk) else None,
                     after.first_ns if isinstance(after, KeptChunk) else None)

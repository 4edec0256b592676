"""Plot of a perception log's contents: messages per topic over time, chunks, and any loss."""

from __future__ import annotations

from pathlib import Path

from robotlib.log.reader import LogReader


def plot_timeline(reader: LogReader, out_png: str | Path) -> Path:
    """One row per topic with a tick per message, chunk spans shaded; saved as PNG."""
    from matplotlib.figure import Figure

    info = reader.info
    t0 = info.start_ns or 0
    topics = [t.topic for t in info.topics]
    times: dict[str, list[float]] = {t: [] for t in topics}
    for m in reader.messages():
        times[m.topic].append((m.log_time_ns - t0) / 1e9)
    fig = Figure(figsize=(10, 1.2 + 0.45 * max(len(topics), 1)), dpi=100)
    ax = fig.subplots()
    for i, ch in enumerate(info.chunks):
        ax.axvspan((ch.start_ns - t0) / 1e9, (ch.end_ns - t0) / 1e9,
                   color="0.85" if i % 2 else "0.92", lw=0)
    for row, topic in enumerate(topics):
        ax.plot(times[topic], [row] * len(times[topic]), "|", ms=9, mew=1.0)
    ax.set_yticks(range(len(topics)), [f"{t} ({len(times[t])})" for t in topics])
    ax.set_ylim(-0.7, len(topics) - 0.3)
    ax.invert_yaxis()
    ax.set_xlabel("log time from the start (s); shaded bands are chunks")
    title = f"{info.path.name}: {info.message_count} messages, {len(info.chunks)} chunks"
    if info.recovery is not None:
        rec = info.recovery
        for x in rec.lost:  # the time between the messages read around each damaged stretch
            lo = (x.after_ns - t0) / 1e9 if x.after_ns is not None else 0.0
            hi = (x.before_ns - t0) / 1e9 if x.before_ns is not None else info.duration_s
            ax.axvspan(lo, hi, color="tab:red", alpha=0.25, lw=0, zorder=0)
            ax.axvline(lo, color="tab:red", lw=1.5, ls="--", zorder=0)
            ax.annotate("lost" if x.before_ns is not None else "data stops",
                        (lo, len(topics) - 0.5), color="tab:red", xytext=(4, 0),
                        textcoords="offset points", va="bottom", ha="left")
        lost = "?" if rec.messages_lost is None else str(rec.messages_lost)
        title += f" - RECOVERED, {lost} messages lost in {len(rec.lost)} damaged stretches"
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    out = Path(out_png)
    fig.savefig(out)
    return out

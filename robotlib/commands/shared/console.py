"""What the imitation commands show on the console: progress bars (`Bar`), the run's summary
(`summary_table`, `report`), and the live stream to a station (`Publisher`).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from robotlib.pipeline.run_plots import program_of_several

if TYPE_CHECKING:
    from robotlib.pipeline.job import Hooks, Report


class Bar:
    """A progress bar on stderr, made on the first report (the total is known only then):
    ``bar(done, total)`` for frames, ``bar.step(t, q)`` for the control steps (no total)."""

    def __init__(self, desc: str) -> None:
        self.desc = desc
        self.bar: Any = None

    def _made(self, total: int, unit: str) -> Any:
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=self.desc, unit=unit, file=sys.stderr,
                            leave=False, disable=None)  # none where stderr is no terminal
        return self.bar

    def __call__(self, done: int, total: int) -> None:
        self._made(total, "frame").update(1)
        if total and done >= total:
            self.close()

    def step(self, t: float, q: NDArray[np.float64]) -> None:
        self._made(0, "frame").update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def summary_table(m: dict[str, Any]) -> str:
    """The run's headline figures, for the terminal."""
    p, r, d = (m["perception"]["stick_error_deg"], m["reproduction"]["stick_error_deg"],
               m["drawing"])

    def f(x: float | None) -> str:
        return "-" if x is None else f"{x:6.2f}"

    rows = [
        "                      upper   lower  overall   (mean angle error, deg)",
        f"perception          {f(p['upper']['mean'])}  {f(p['lower']['mean'])}  "
        f"{f(p['overall']['mean'])}",
        f"reproduction        {f(r['upper']['mean'])}  {f(r['lower']['mean'])}  "
        f"{f(r['overall']['mean'])}",
        f"drawing: demonstrator '{d['demo_class']}', robot '{d['robot_class']}', "
        f"shape error {f(d['shape_error'])}, closure {f(d['closure'])}",
        f"  shape error of the perceived drawing part {f(d.get('perceived_shape_error'))}, "
        f"of the ink against the planned pen path {f(d.get('plan_shape_error'))}",
        *([f"program: demonstrator {d['program_text']}; robot {d.get('robot_program_text')}"]
          if program_of_several(d.get("program")) else []),
        f"inverse vs closed form: RMS {f(m['inverse']['joint_error_deg']['rms'])} deg; "
        f"frames {m['frames']['with_figure']}/{m['frames']['demonstration']} perceived",
    ]
    hits = m.get("execution", {}).get("collisions")
    if hits is not None:
        rows.append(f"collisions (links against the board or the body): {hits['count']}"
                    + (f", first at {hits['first_time_s']:.2f} s, max {hits['max_force_n']:.1f} "
                       f"N, links {', '.join(hits['links'])}" if hits["count"] else ""))
    return "\n".join(rows)


def report(*bars: Bar) -> Report:
    """Close the bars, then print the summary (and why nothing was drawn, if so)."""

    def show(m: dict[str, Any]) -> None:
        for bar in bars:
            bar.close()
        print(summary_table(m))
        reason = m["drawing"].get("no_drawing_reason")
        if reason is not None:
            print(f"nothing was drawn: {reason} (metrics.json: drawing.no_drawing_reason)",
                  file=sys.stderr)
    return show


def hooks(watching: str = "watching") -> Hooks:
    """Progress bars (``watching``: what the first one says) and the summary, for a run on
    the console."""
    from robotlib.pipeline.job import Hooks

    first, executing = Bar(watching), Bar("executing")
    return Hooks(first, executing.step, report(first, executing), wrote)


def wrote(out: Path, names: Sequence[str]) -> None:
    print(f"wrote {out}: {', '.join(names)}")


class Publisher:
    """The live stream to a station as a sink, open while in a ``with`` block."""

    def __init__(self, port: int) -> None:
        from robotlib.stream import Publisher as Stream

        self.pub = Stream(port, queue_size=4096)
        if not self.pub.wait_connected(5.0):
            print(f"no station is listening on 127.0.0.1:{port} yet; streaming anyway "
                  "(messages are dropped until one connects)", file=sys.stderr)

    def __enter__(self) -> Publisher:
        return self

    def __exit__(self, *exc: object) -> None:
        self.pub.close(flush_timeout_s=10.0)
        st = self.pub.stats
        print(f"stream: published {st.published}, sent {st.sent}, dropped {st.dropped}")

    def write(self, topic: str, message: Any, log_time_ns: int) -> None:
        self.pub.publish(topic, message, log_time_ns)

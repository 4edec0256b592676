"""The imitation plugin: joint targets and measured joints over time, and the post-processing.

DESIGN.md §7, thesis Fig. 4.22. Per joint, against time: the per-frame joint targets as logged
(``/robot/joint_targets``, dots), their moving average (option ``window``, default 5) and the
equally spaced targets taken from it (every ``spacing`` frames, default 5, and the last; large
dots), recomputed here with the main job's own steps (`robotlib.pipeline.smooth`,
`robotlib.pipeline.targets`), and the joints reached (``/robot/joint_state``, line). A log
that carries the controller's plan instead (all targets at one instant, as ``robotlib imitate``
writes them) shows the targets as they are, spread over the execution that follows. The text
gives the RMS gap between the last measured joints and the last target.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.log import topics
from robotlib.pipeline.smooth import WINDOW, moving_average
from robotlib.pipeline.targets import target_indices
from station import draw
from station.plugins import Plugin, View
from station.protocol import Message

MAX_POINTS = 5000  # history kept per topic


def _positive_int(options: Mapping[str, str], key: str, default: int) -> int:
    raw = options.get(key, str(default))
    try:
        value = int(raw)
    except ValueError:
        raise BadInput(f"option {key} must be a positive integer, got {raw!r}") from None
    if value < 1:
        raise BadInput(f"option {key} must be a positive integer, got {value}")
    return value


class Imitation(Plugin):
    name = "imitation"
    title = "imitation: joint targets, smoothing, equal-interval targets, measured joints"
    topics = (topics.JOINT_TARGETS, topics.JOINT_STATE, topics.CONTROLLER_STATE)

    def setup(self) -> None:
        self.window = _positive_int(self.options, "window", WINDOW)
        if self.window % 2 == 0:
            raise BadInput(f"option window must be odd (a centred average), got {self.window}")
        self.spacing = _positive_int(self.options, "spacing", 5)
        self.names: tuple[str, ...] = ()
        self.t0: int | None = None
        self.targets: list[tuple[float, list[float]]] = []
        self.measured: list[tuple[float, list[float]]] = []
        self.state = "unknown"

    def _t(self, ns: int) -> float:
        if self.t0 is None:
            self.t0 = ns
        return (ns - self.t0) / 1e9

    def consume(self, message: Message) -> None:
        d = message.data
        t = self._t(message.log_time_ns)
        if message.topic == topics.CONTROLLER_STATE:
            self.state = d["state"] + (f" ({d['detail']})" if d.get("detail") else "")
            return
        names = tuple(d["names"])
        if not self.names:
            self.names = names
        if names != self.names:
            return  # another arm's joints: not this view's
        hist = self.targets if message.topic == topics.JOINT_TARGETS else self.measured
        hist.append((t, [float(v) for v in d["positions_rad"]]))
        del hist[:-MAX_POINTS]

    @staticmethod
    def _arrays(hist: list[tuple[float, list[float]]], k: int
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        if not hist:
            return np.zeros(0), np.zeros((0, k))
        return np.array([h[0] for h in hist]), np.array([h[1] for h in hist])

    def is_plan(self) -> bool:
        """True when the targets came as one burst (the controller's post-processed plan, all
        logged at about one time: much denser than one per 15 fps frame) rather than one per
        frame."""
        n = len(self.targets)
        if n < 3:
            return False
        span_s = self.targets[-1][0] - self.targets[0][0]
        return span_s < 0.25 * (n - 1) / 15.0

    def render(self) -> View:
        k = len(self.names)
        if not k:
            return View(draw.placeholder(720, 480, "no joint targets or states yet"),
                        "no joints")
        tt, target = self._arrays(self.targets, k)
        tm, meas = self._arrays(self.measured, k)
        plan = self.is_plan()
        if plan:  # spread the planned targets over the execution that follows them
            after = tm[tm >= tt.max()] if len(tm) else tm
            lo, hi = (after.min(), after.max()) if len(after) >= 2 else \
                (tt.max(), tt.max() + len(tt) / 15.0)
            tt = np.linspace(lo, hi, len(tt))
        smooth = moving_average(target, self.window) if len(target) else target
        idx = target_indices(smooth, step=self.spacing)
        cols, pw, ph = 2, 380, 210
        rows = (k + 1) // 2
        img = draw.canvas(rows * ph + 42, cols * pw)
        for j, name in enumerate(self.names):
            if plan:
                series = [draw.Series(tt, np.degrees(target[:, j]), (0, 0, 0),
                                      "planned targets (logged)", marker=True, marker_px=3)]
            else:
                series = [
                    draw.Series(tt, np.degrees(target[:, j]), (255, 150, 60),
                                "targets (per frame)", marker=True),
                    draw.Series(tt, np.degrees(smooth[:, j]), (0, 150, 0),
                                f"moving average ({self.window})", thickness=2),
                    draw.Series(tt[idx], np.degrees(smooth[idx, j]), (0, 0, 0),
                                f"targets every {self.spacing}", marker=True, marker_px=4),
                ]
            series.append(draw.Series(tm, np.degrees(meas[:, j]), (30, 60, 220), "measured",
                                      thickness=2))
            x0, y0 = (j % cols) * pw, (j // cols) * ph
            draw.plot(img, (x0, y0, pw, ph), series, title=name, xlabel="t (s) from start",
                      ylabel="deg", legend=j == 0)
        gap = ""
        if len(tt) and len(tm):
            err = np.degrees(meas[-1] - target[-1])
            gap = f"; measured - last target: RMS {float(np.sqrt(np.mean(err ** 2))):.1f} deg"
        head = (f"{len(tt)} planned targets, shown spread over {tt[0]:.2f}-{tt[-1]:.2f} s"
                if plan else f"{len(tt)} targets, {len(idx)} after spacing")
        line1 = f"{head}, {len(tm)} joint states"
        line2 = f"controller: {self.state}{gap}"
        draw.text(img, line1[:110], (8, rows * ph + 16), 0.42)
        draw.text(img, line2[:110], (8, rows * ph + 34), 0.42)
        return View(img, f"{line1}; {line2}")

"""The raw-image plugin: the latest camera frame (YUV422 -> RGB), enlarged, with its time."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robotlib.log import topics
from station import draw
from station.plugins import Plugin, View
from station.protocol import Message
from vision.frame import YUV422Frame


def frame_rgb(message: Message) -> NDArray[np.uint8]:
    """A camera-frame message -> RGB (H, W, 3) uint8."""
    d = message.data
    return YUV422Frame.from_bytes(d["data"], d["width_px"], d["height_px"]).to_rgb()


class RawImage(Plugin):
    """The latest camera frame as the robot saw it."""

    name = "raw"
    title = "raw camera image"
    topics = (topics.FRAME,)

    def setup(self) -> None:
        self._last: Message | None = None
        self._first_ns: int | None = None

    def consume(self, message: Message) -> None:
        self._last = message
        if self._first_ns is None:
            self._first_ns = message.log_time_ns

    def render(self) -> View:
        if self._last is None:
            return View(draw.placeholder(640, 480, "no camera frame yet"), "no frame")
        d = self._last.data
        start = self.log_start_ns if self.log_start_ns is not None else self._first_ns
        t_s = (self._last.log_time_ns - (start or 0)) / 1e9
        caption = (f"frame {d['seq']}  {d['width_px']}x{d['height_px']}  t={t_s:.2f} s  "
                   f"camera {d['camera']['name']}")
        img = draw.with_caption(draw.fit(frame_rgb(self._last), 2 * d["width_px"]), caption)
        return View(img, caption)

"""The vision tester: the class image with the blobs' ellipses and the marker labels.

Thesis §4.2 (Cerberus's vision tester). The frame is classified with a colour table and shown
in the classes' display colours: by default the product's own table
(``robotlib/models/colour-table-default.npz``, the one `robotlib imitate` perceives with), or
option ``table=PATH``; ``table=none`` shows the frame dimmed instead. The ellipses come from
the log's ``/vision/blobs`` and the markers (labelled S, E, W) from ``/vision/markers``; where
the log has none and a table is used, the product's vision chain finds them here
(`robotlib.pipeline.marker_step.MarkerFinder`, whole frames).
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import cv2
import numpy as np

from robotlib.common.errors import BadInput
from robotlib.log import topics
from robotlib.pipeline.marker_step import MarkerFinder
from station import draw
from station.plugins import Plugin, View
from station.plugins.raw import frame_rgb
from station.protocol import Message
from vision import table_file
from vision.colour_table import DEFAULT_CLASSES, ColourTable
from vision.frame import YUV422Frame

SCALE = 2
_JOINTS = (("shoulder", "S"), ("elbow", "E"), ("wrist", "W"))


@functools.lru_cache(maxsize=4)
def _load_table(path: str, mtime_ns: int) -> ColourTable:
    """A colour table, loaded once per file version (a seek makes the plugin afresh)."""
    return table_file.load(path)


def colour_table(option: str | None) -> ColourTable | None:
    """The table of the ``table`` option: None for "none", the product's default table when
    the option is absent or "default", else the file it names (BadInput if unreadable)."""
    from robotlib.models import DEFAULT_COLOUR_TABLE

    if option is not None and option.strip().lower() == "none":
        return None
    path = Path(DEFAULT_COLOUR_TABLE if option in (None, "", "default") else option)
    if not path.is_file():
        if option in (None, "", "default"):
            return None  # an installation without trained models: the frame, dimmed
        raise BadInput(f"option table: colour table {path} not found")
    return _load_table(str(path), path.stat().st_mtime_ns)


class VisionTester(Plugin):
    """Class image, blob ellipses and marker labels of the latest frame."""

    name = "vision"
    title = "vision tester: class image, blob ellipses, markers"
    topics = (topics.FRAME, topics.BLOBS, topics.MARKERS)

    def setup(self) -> None:
        self.table = colour_table(self.options.get("table"))
        self.finder = None if self.table is None else MarkerFinder(self.table, track=False)
        classes = self.table.classes if self.table else DEFAULT_CLASSES
        self._colours = {c.name: c.display_rgb for c in classes}
        self._names = [c.name for c in classes]
        self._frame: Message | None = None
        self._blobs: list[dict] = []
        self._markers: dict | None = None

    def consume(self, message: Message) -> None:
        if message.topic == topics.FRAME:
            self._frame = message
            self._blobs, self._markers = [], None
        elif message.topic == topics.BLOBS:
            self._blobs = list(message.data["blobs"])
        else:
            self._markers = message.data

    def _base(self) -> tuple[np.ndarray, list[dict], dict | None, str]:
        """The image shown, the blobs and markers drawn on it (the log's, else found here),
        and a summary of the classes."""
        assert self._frame is not None
        d = self._frame.data
        if self.table is None or self.finder is None:
            rgb = (frame_rgb(self._frame).astype(np.float32) * 0.55 + 60).astype(np.uint8)
            return (rgb, self._blobs, self._markers,
                    "no colour table (option table=PATH): frame dimmed")
        frame = YUV422Frame.from_bytes(d["data"], d["width_px"], d["height_px"])
        classes = self.finder.class_image(frame)
        blobs, markers = self._blobs, self._markers
        if not blobs or markers is None:
            seen = self.finder.find(frame, full=True)
            if not blobs:
                blobs = [{"colour": self._names[b.colour], "centre_px": list(b.centre_px),
                          "area_px": b.area_px, "orientation_rad": b.orientation_rad,
                          "major_px": b.major_axis_px, "minor_px": b.minor_axis_px}
                         for b in seen.blobs]
            if markers is None:
                markers = {j: None if m is None else
                           {"u_px": m.centre_px[0], "v_px": m.centre_px[1], "area_px": m.area_px}
                           for j, m in ((j, seen.markers.marker(j)) for j, _ in _JOINTS)}
        counts = np.bincount(classes.ravel(), minlength=len(self._names))
        share = ", ".join(f"{n} {100 * c / classes.size:.1f}%"
                          for n, c in zip(self._names, counts, strict=True) if c and n != "none")
        return self.table.colourise(classes), blobs, markers, f"classes: {share or 'none'}"

    def _colour_name(self, colour: str) -> str:
        """A blob's colour: a class name, or a class index written as digits."""
        if colour.isdigit() and int(colour) < len(self._names):
            return self._names[int(colour)]
        return colour

    def render(self) -> View:
        if self._frame is None:
            return View(draw.placeholder(640, 480, "no camera frame yet"), "no frame")
        base, blobs, markers, summary = self._base()
        img = np.ascontiguousarray(draw.fit(base, SCALE * base.shape[1]))
        lines = [summary, f"{len(blobs)} blobs"]
        for b in blobs:
            u, v = (SCALE * c for c in b["centre_px"])
            a = max(1, round(SCALE * b["major_px"] / 2))
            bb = max(1, round(SCALE * b["minor_px"] / 2))
            ang = -math.degrees(b["orientation_rad"])  # counter-clockwise on screen
            colour = self._colours.get(self._colour_name(b["colour"]), (255, 0, 255))
            cv2.ellipse(img, (round(u), round(v)), (a, bb), ang, 0, 360, (0, 0, 0), 3,
                        cv2.LINE_AA)
            cv2.ellipse(img, (round(u), round(v)), (a, bb), ang, 0, 360, colour, 1, cv2.LINE_AA)
        if markers is not None:
            seen = []
            for joint, letter in _JOINTS:
                m = markers.get(joint)
                if m is None:
                    seen.append(f"{joint} occluded")
                    continue
                u, v = round(SCALE * m["u_px"]), round(SCALE * m["v_px"])
                cv2.drawMarker(img, (u, v), (255, 255, 255), cv2.MARKER_CROSS, 14, 2)
                draw.text(img, letter, (u + 7, v - 7), 0.6, (0, 0, 0), 3)
                draw.text(img, letter, (u + 7, v - 7), 0.6, (255, 255, 255), 1)
                seen.append(f"{joint} ({m['u_px']:.0f}, {m['v_px']:.0f})")
            lines.append("markers: " + ", ".join(seen))
        d = self._frame.data
        cap = f"frame {d['seq']}: " + "; ".join(lines[1:])
        return View(draw.with_caption(img, cap[:110]), "\n".join(lines))

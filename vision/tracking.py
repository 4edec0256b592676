"""Marker windows tracked from frame to frame: classify and label only there, RoboCup style.

Once a frame's three markers are known, each marker's blob is looked for in the next frame only
in a window around it: its bounding box moved by the marker's last displacement (constant
velocity) and widened by a margin that grows with the speed. Inside the windows the thesis's
method runs unchanged: one colour-table lookup per pixel (`vision.lookup`), 8-connected
components and their equal-moment ellipses (`vision.blobs.component_blobs`), the marker rules
(`vision.markers.find_markers`). A window never guesses: `WindowTracker.find` uses the tracked
blobs only when they give exactly what the whole frame would, else says why not (its docstring
has the cases and the guard that proves it) and the caller classifies the whole frame.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vision.blobs import Blob, blob_of_component
from vision.lookup import (
    COMP_AREA,
    COMP_TOUCHES,
    COMP_WINDOW,
    chroma_any,
    component_sizes,
    find_in_windows,
)
from vision.markers import JOINTS, OK, Markers, find_markers

#: Why a frame was not tracked (`WindowTracker.find`), besides registration and a marker lost
#: in the previous frame.
LOST, AMBIGUOUS, EDGE, OUTSIDE = "lost", "ambiguous", "edge", "outside"

MARGIN_PX = 6  # window margin around the predicted bounding box at rest (pixels)
MARGIN_PER_SPEED = 0.5  # extra margin per pixel of displacement per frame
GROW_PX = 8  # a window with a component on its edge is tried again this much wider (pixels)
MAX_HITS = 256  # more guard hits than this in a frame: classify the whole frame
MAX_COMPONENTS = 256  # more components than this in the windows: classify the whole frame
GUARD_SAFETY = 1.05  # the guard's bound (exact) must stay this far below the area that matters


def guard_area_px(step: int, min_aspect: float) -> float:
    """The largest area of a blob with aspect >= ``min_aspect`` that scanning every ``step``-th
    row can miss (`WindowTracker`). 0 for ``step`` 1.

    >>> round(guard_area_px(5, 0.4), 1)
    52.9
    """
    h = step - 1
    return h * math.sqrt(3.0 * (h - 1) ** 2 + 1.0) / min_aspect if h > 0 else 0.0


def guard_step(area_px: float, min_aspect: float) -> int:
    """The largest row step whose `guard_area_px`, times `GUARD_SAFETY`, is below ``area_px``."""
    step = 1
    while step < 64 and GUARD_SAFETY * guard_area_px(step + 1, min_aspect) < area_px:
        step += 1
    return step


@dataclass(frozen=True)
class Track:
    """Where each joint's marker was (JOINTS order): its blob's bounding box (u0, v0, w, h),
    centre (u, v), area, and displacement since the frame before (px per frame)."""

    bbox_px: tuple[tuple[int, int, int, int], ...]
    centre_px: tuple[tuple[float, float], ...]
    area_px: tuple[int, ...]
    velocity_px: tuple[tuple[float, float], ...]

    @classmethod
    def start(cls, blobs: Sequence[Blob], before: Track | None = None) -> Track:
        """The track of the chosen blobs (one per joint); velocities from ``before`` if given."""
        centres = tuple(b.centre_px for b in blobs)
        if before is None:
            vel = tuple((0.0, 0.0) for _ in blobs)
        else:
            vel = tuple((c[0] - p[0], c[1] - p[1])
                        for c, p in zip(centres, before.centre_px, strict=True))
        return cls(tuple(b.bbox_px for b in blobs), centres, tuple(b.area_px for b in blobs), vel)

    def windows(self, width_px: int, height_px: int) -> list[tuple[int, int, int, int]]:
        """Per joint the window ``x0, y0, x1, y1`` (ends exclusive, x0 and x1 even) inside the
        frame, empty when the marker is predicted outside it."""
        out = []
        for (u0, v0, w, h), (du, dv) in zip(self.bbox_px, self.velocity_px, strict=True):
            m = MARGIN_PX + math.ceil(MARGIN_PER_SPEED * math.hypot(du, dv))
            su, sv = round(du), round(dv)
            x0 = max(0, u0 + su - m) & ~1
            y0 = max(0, v0 + sv - m)
            end = u0 + su + w + m
            x1 = max(min(width_px, end + (end & 1)), x0)
            y1 = max(min(height_px, v0 + sv + h + m), y0)
            out.append((x0, y0, x1, y1))
        return out


@dataclass(frozen=True)
class Tracked:
    """`WindowTracker.find`'s answer: the blobs (by colour, then decreasing area), the markers
    and the next track; or None and why. With the seconds spent on lookups (windows, guard,
    flood fills) and on labelling and ellipses."""

    blobs: tuple[Blob, ...] | None
    markers: Markers | None
    track: Track | None
    reason: str = OK
    scan_step: int = 0
    lookup_s: float = 0.0
    blobs_s: float = 0.0
    windows: tuple[tuple[int, int, int, int], ...] = ()  # (x0, y0, x1, y1) per joint


class WindowTracker:
    """Blobs of the marker colours in tracked windows (`WindowTracker`).

    Parameters
    ----------
    lut, bits : the colour table (`vision.colour_table.ColourTable`'s ``lut`` and ``bits``).
    colour_index : joint -> class index of its marker colour (distinct colours).
    min_area_px, min_aspect, ambiguity_ratio : the marker rules (`vision.markers`).

    A window never guesses. The tracked blobs are used only when they give exactly what the whole
    frame would; otherwise `WindowTracker.find` says why not, and the caller classifies the whole
    frame (DESIGN.md §6, thesis §4.6.1). The cases:

    - ``"lost"``, ``"ambiguous"``: a window's own rules fail (no plausible blob, or a second
      plausible one at least ``ambiguity_ratio`` times the largest);
    - ``"edge"``: a component of a window's colour touches the window's edge inside the frame, so
      it may go on outside it;
    - ``"outside"``: the guard (below) found a blob of a marker colour outside its window that may
      matter (large and round enough), or more candidates than it checks.

    **The guard.** The marker of a joint changes, or becomes ambiguous, only if somewhere a
    *plausible* blob of its colour (aspect >= ``min_aspect``) has at least ``ambiguity_ratio``
    times the marker's area. Every frame, every ``step``-th row of the whole frame is classified; a
    blob that none of these rows crosses is at most ``step - 1`` rows high, and a plausible blob
    that low has a bounded area, `guard_area_px` (its row variance is at most ``(h - 1)^2 / 4 +
    1/12``, its column variance at least ``(n / h)^2 / 12``, so ``aspect <= h sqrt(3 (h - 1)^2 + 1)
    / n``). The step is chosen so that this bound stays below ``ambiguity_ratio`` times the
    smallest marker area: such a blob cannot change the markers. A scanned pixel of a marker colour
    outside its window is checked by a flood fill of its component, stopped as soon as it reaches
    ``ambiguity_ratio`` times the marker's area: a component smaller than that is sensor noise that
    cannot matter; a larger one sends the frame to the full classification.
    """

    def __init__(self, lut: NDArray[np.uint8], bits: int, colour_index: dict[str, int],
                 min_area_px: int, min_aspect: float, ambiguity_ratio: float) -> None:
        self.lut = lut
        self.bits = bits
        self.colour_index = dict(colour_index)
        self.classes = np.array([colour_index[j] for j in JOINTS], dtype=np.uint8)
        if len(set(self.classes.tolist())) != len(JOINTS):
            raise ValueError("window tracking needs a distinct colour per marker")
        self.min_area_px = min_area_px
        self.min_aspect = min_aspect
        self.ambiguity_ratio = ambiguity_ratio
        self.any_chroma = chroma_any(lut, bits, self.classes)
        self._hits = np.zeros((MAX_HITS, 3), dtype=np.int64)
        self._comps = np.zeros((MAX_COMPONENTS, 12), dtype=np.int64)
        self._order = [int(k) for k in np.argsort(self.classes, kind="stable")]
        self._row0 = 0
        self._steps: dict[int, int] = {}  # guard_step by the smallest marker area
        self._stamp = np.zeros((0, 0), dtype=np.int64)  # flood fill's visited marks
        self._mark = 0

    def warm_up(self) -> None:
        """Compile the window labelling and the guard's flood fill (or load them from numba's
        cache, some milliseconds each) now, on a small blank frame, not inside the first frame
        that needs them."""
        blank = np.zeros((8, 8, 2), dtype=np.uint8)
        find_in_windows(blank, self.lut, self.bits, np.array([[0, 0, 2, 2]] * 3, np.int64),
                        self.classes, 1, 0, self.any_chroma, self._hits, self._comps)
        component_sizes(blank, self.lut, self.bits, np.zeros((1, 3), np.int64), self.classes,
                        np.ones(3, np.int64), np.zeros((8, 8), np.int64), 1)

    def _components(self, data: NDArray[np.uint8], windows: NDArray[np.int64],
                    classes: NDArray[np.uint8], step: int) -> tuple[list[list[int]] | None, int]:
        n, n_hits = find_in_windows(data, self.lut, self.bits, windows, classes, step,
                                    self._row0, self.any_chroma, self._hits, self._comps)
        return (None if n < 0 else self._comps[:n].tolist()), n_hits

    def find(self, data: NDArray[np.uint8], track: Track) -> Tracked:
        """The marker colours' blobs and the markers of frame ``data`` ((H, W, 2) YUYV), from
        the windows of ``track``; or why the whole frame must be classified."""
        t0 = time.perf_counter()
        height, width = data.shape[0], data.shape[1]
        boxes = track.windows(width, height)
        if any(x1 <= x0 or y1 <= y0 for x0, y0, x1, y1 in boxes):
            return Tracked(None, None, None, LOST)  # a marker left the frame
        smallest = min(track.area_px)
        step = self._steps.get(smallest)
        if step is None:
            step = self._steps[smallest] = guard_step(self.ambiguity_ratio * smallest,
                                                      self.min_aspect)
        # the scanned rows move from frame to frame, so a blob between them is seen soon
        self._row0 = (self._row0 + 1) % step
        comps, n_hits = self._components(data, np.array(boxes, dtype=np.int64), self.classes,
                                         step)
        if comps is not None and any(row[COMP_TOUCHES] for row in comps):
            # a component on a window's edge: once more, those windows widened
            grow = {row[COMP_WINDOW] for row in comps if row[COMP_TOUCHES]}
            boxes = [(max(0, x0 - GROW_PX), max(0, y0 - GROW_PX), min(width, x1 + GROW_PX),
                      min(height, y1 + GROW_PX)) if k in grow else (x0, y0, x1, y1)
                     for k, (x0, y0, x1, y1) in enumerate(boxes)]
            comps, n_hits = self._components(data, np.array(boxes, dtype=np.int64),
                                             self.classes, step)
        t1 = time.perf_counter()
        if comps is None or any(row[COMP_TOUCHES] for row in comps):
            return Tracked(None, None, None, EDGE, step, t1 - t0)
        per_joint: list[list[Blob]] = [[] for _ in JOINTS]
        for row in comps:
            if row[COMP_AREA] >= self.min_area_px:
                k = row[COMP_WINDOW]
                per_joint[k].append(blob_of_component(row, int(self.classes[k])))
        for blobs in per_joint:
            blobs.sort(key=lambda b: -b.area_px)  # stable: first-pixel order among equals
        t2 = time.perf_counter()
        times = (t1 - t0, t2 - t1)
        found = [b for k in self._order for b in per_joint[k]]
        m = find_markers(found, self.colour_index, self.min_area_px, self.min_aspect,
                         self.ambiguity_ratio)
        if m.status != OK:
            return Tracked(None, None, None, LOST if "missing" in m.joint_status else AMBIGUOUS,
                           step, *times)
        chosen = [next(b for b in per_joint[k] if b.centre_px == mk.centre_px)
                  for k, mk in enumerate((m.shoulder, m.elbow, m.wrist)) if mk is not None]
        areas = [b.area_px for b in chosen]
        if GUARD_SAFETY * guard_area_px(step, self.min_aspect) >= (self.ambiguity_ratio
                                                                    * min(areas)):
            # a marker shrank: the scan was too coarse for it; scan again, finer
            t3 = time.perf_counter()
            step = guard_step(self.ambiguity_ratio * min(areas), self.min_aspect)
            again, n_hits = self._components(data, np.array(boxes, dtype=np.int64),
                                             self.classes, step)
            times = (times[0] + time.perf_counter() - t3, times[1])
            if again != comps:
                return Tracked(None, None, None, OUTSIDE, step, *times)
        if n_hits:
            t3 = time.perf_counter()
            clear = self._hits_clear(data, n_hits, chosen)
            times = (times[0] + time.perf_counter() - t3, times[1])
            if not clear:
                return Tracked(None, None, None, OUTSIDE, step, *times)
        return Tracked(tuple(found), m, Track.start(chosen, track), OK, step, *times,
                       windows=tuple(boxes))

    def _hits_clear(self, data: NDArray[np.uint8], n_hits: int, chosen: Sequence[Blob]) -> bool:
        """Whether every guard hit lies in a component too small to change the markers."""
        if n_hits > len(self._hits):
            return False
        h, w = data.shape[0], data.shape[1]
        if self._stamp.shape != (h, w):
            self._stamp = np.zeros((h, w), dtype=np.int64)
            self._mark = 0
        self._mark += 1
        limits = np.array([max(1, math.ceil(self.ambiguity_ratio * b.area_px)) for b in chosen],
                          dtype=np.int64)
        hits = self._hits[:n_hits]
        sizes = component_sizes(data, self.lut, self.bits, hits, self.classes, limits,
                                self._stamp, self._mark)
        return bool(np.all(sizes < limits[hits[:, 2]]))

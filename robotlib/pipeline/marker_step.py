"""Steps 2 to 4 of DESIGN.md §3, the one vision chain of the product: a YUV422 frame -> the
blobs of the marker colours -> the shoulder, elbow and wrist markers.

`MarkerFinder(table).find(frame)` gives a `MarkerObservation` (blobs, `vision.markers.Markers`,
stage times); every user of markers runs it: the main job, the replay, the benchmark, the fuzzy
perception and the station's vision tester. A marker is each joint's largest plausible blob
(`MarkerRules`), or why there is none (missing, ambiguous), never guessed (thesis §4.6.1,
DESIGN.md §6). A whole frame is classified and labelled in one pass (`vision.lookup.label_frame`);
between whole frames only windows around the markers before are (`vision.tracking`), with the
same answer. `class_image` gives the class image the chain never writes, for display.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from vision.blobs import Blob, blob_of_component
from vision.colour_table import ColourTable
from vision.frame import YUV422Frame
from vision.lookup import COMP_AREA, COMP_WINDOW, label_frame
from vision.markers import JOINTS, Markers, find_markers, marker_colour_index
from vision.tracking import Track, WindowTracker

MIN_AREA_PX = 4  # smaller components are sensor noise, not markers (pixels)


@dataclass(frozen=True)
class MarkerRules:
    """What makes a blob a marker (see `vision.markers`)."""

    min_area_px: int = MIN_AREA_PX
    min_aspect: float = 0.4  # minor/major axis: markers are spheres, so roughly round
    ambiguity_ratio: float = 0.5  # a second blob this large (vs the first) makes it ambiguous


def markers(found: Sequence[Blob], colour_index: Mapping[str, int],
            rules: MarkerRules = MarkerRules()) -> Markers:
    """Each joint's marker among the blobs (see the module doc)."""
    return find_markers(found, colour_index, rules.min_area_px, rules.min_aspect,
                        rules.ambiguity_ratio)


@dataclass(frozen=True)
class StageTimes:
    """Seconds spent in each vision stage of one frame."""

    lookup_s: float
    blobs_s: float
    markers_s: float

    @property
    def total_s(self) -> float:
        return self.lookup_s + self.blobs_s + self.markers_s


#: Room for this many components of the marker colours in a whole frame (more: made room for).
FRAME_COMPONENTS = 1024

#: Why a frame was classified whole (`MarkerObservation.full_frame`), besides the tracker's own
#: reasons (`vision.tracking`: lost, ambiguous, edge, outside).
FIRST = "first"  # no track yet: the first frame, or the one after `MarkerFinder.reset`
ASKED = "asked"  # the caller asked for it (registration)
UNTRACKED = "untracked"  # the previous frame's markers were incomplete (a marker was lost)
OFF = "off"  # tracking is switched off


@dataclass(frozen=True, eq=False)
class MarkerObservation:
    """Steps 2-4's outputs for one frame. ``full_frame`` says why the whole frame was
    classified, "" when it was not (tracked: only the windows were)."""

    blobs: tuple[Blob, ...]
    markers: Markers
    times: StageTimes
    full_frame: str = ""
    windows: tuple[tuple[int, int, int, int], ...] = ()  # tracked: (x0, y0, x1, y1) per joint

    @property
    def tracked(self) -> bool:
        return not self.full_frame


@dataclass
class TrackingCounts:
    """Frames found by the tracker, and frames classified whole, by reason."""

    tracked: int = 0
    full_frame: dict[str, int] = field(default_factory=dict)

    @property
    def frames(self) -> int:
        return self.tracked + sum(self.full_frame.values())

    @property
    def lost(self) -> int:
        """Full frames that tracking would have avoided had it held: every reason but the first
        frame, the frames asked for whole, and tracking switched off."""
        return sum(n for r, n in self.full_frame.items() if r not in (FIRST, ASKED, OFF))

    def as_dict(self) -> dict[str, object]:
        return {"frames": self.frames, "tracked": self.tracked, "lost": self.lost,
                "full_frame": dict(sorted(self.full_frame.items()))}


class MarkerFinder:
    """Steps 2-4 on a frame: class image, blobs of the marker colours, markers.

    With ``track`` (the default) the markers are looked for only in windows tracked from the
    frames before (`vision.tracking`), whose answer is always the one the whole frame would
    give; the whole frame is classified at the first frame, when asked (``find(frame,
    full=True)``, as at registration) and whenever the tracker cannot vouch for its answer.
    `counts` says how often and why.
    """

    def __init__(self, table: ColourTable, rules: MarkerRules = MarkerRules(),
                 track: bool = True) -> None:
        self.table = table
        self.rules = rules
        self.colour_index = marker_colour_index(table.class_names)
        self.colours = tuple(sorted(set(self.colour_index.values())))
        self.track = track and len(self.colours) == len(JOINTS)
        self.tracker = WindowTracker(
            table.lut, table.bits, self.colour_index, rules.min_area_px, rules.min_aspect,
            rules.ambiguity_ratio) if self.track else None
        self.counts = TrackingCounts()
        self._classes = np.array(self.colours, dtype=np.uint8)  # the marker colours, in order
        self._comps = np.zeros((FRAME_COMPONENTS, 12), dtype=np.int64)  # `label_frame`'s rows
        self._track: Track | None = None
        self._started = False

    def reset(self) -> None:
        """Forget the track (a new demonstration); the counts stay."""
        self._track = None
        self._started = False

    def warm_up(self) -> None:
        """Run the whole-frame labelling once on a small blank frame and warm the tracker up
        (compiles the lookups, or loads them from numba's cache) without touching the track or
        the counts."""
        self._full(YUV422Frame(np.zeros((16, 16, 2), dtype=np.uint8)))
        if self.tracker is not None:
            self.tracker.warm_up()

    def class_image(self, frame: YUV422Frame) -> NDArray[np.uint8]:
        """The (H, W) class image of a frame (step 2 alone, which `find` never writes)."""
        return self.table.classify(frame)

    def _full(self, frame: YUV422Frame) -> MarkerObservation:
        """The whole frame in one pass: each pixel looked up once, the marker colours labelled
        as they are classified (`vision.lookup.label_frame`): the blobs that OpenCV's
        components give on the class image (tests/blob_oracle.py), without the class image."""
        t0 = time.perf_counter()
        data = frame.data
        n = label_frame(data, self.table.lut, self.table.bits, self._classes, self._comps)
        if n < 0:  # more components than room (a storm of noise): room for one per pixel
            self._comps = np.zeros((data.shape[0] * data.shape[1], 12), dtype=np.int64)
            n = label_frame(data, self.table.lut, self.table.bits, self._classes, self._comps)
        t1 = time.perf_counter()
        per_colour: list[list[Blob]] = [[] for _ in self.colours]
        min_area = self.rules.min_area_px
        for row in self._comps[:n].tolist():
            if row[COMP_AREA] >= min_area:
                k = row[COMP_WINDOW]
                per_colour[k].append(blob_of_component(row, self.colours[k]))
        for found_k in per_colour:
            found_k.sort(key=lambda b: -b.area_px)  # stable: first-pixel order among equals
        found = tuple(b for found_k in per_colour for b in found_k)
        t2 = time.perf_counter()
        m = markers(found, self.colour_index, self.rules)
        t3 = time.perf_counter()
        return MarkerObservation(found, m, StageTimes(t1 - t0, t2 - t1, t3 - t2))

    def find(self, frame: YUV422Frame, full: bool = False) -> MarkerObservation:
        """The frame's blobs and markers, timed: from the tracked windows, or from the whole
        frame (``full``, or when the tracker cannot vouch for its windows)."""
        t0 = time.perf_counter()
        if self.tracker is None:
            reason = OFF
        elif full:
            reason = ASKED
        elif self._track is None:
            reason = UNTRACKED if self._started else FIRST
        else:
            got = self.tracker.find(frame.data, self._track)
            if got.blobs is not None and got.markers is not None:
                self._track = got.track
                self.counts.tracked += 1
                t1 = time.perf_counter()
                return MarkerObservation(got.blobs, got.markers, StageTimes(
                    got.lookup_s, got.blobs_s, (t1 - t0) - got.lookup_s - got.blobs_s),
                    windows=got.windows)
            reason = got.reason
        t1 = time.perf_counter()
        seen = self._full(frame)
        self._started = True
        self.counts.full_frame[reason] = self.counts.full_frame.get(reason, 0) + 1
        if self.tracker is not None:
            self._track = _track_of(seen, self.colour_index, self.rules, self._track)
        spent = seen.times
        t2 = time.perf_counter()
        # the failed tracking attempt is counted in the markers stage
        return replace(seen, full_frame=reason, times=StageTimes(
            spent.lookup_s, spent.blobs_s, (t2 - t0) - spent.lookup_s - spent.blobs_s))


def _track_of(seen: MarkerObservation, colour_index: Mapping[str, int], rules: MarkerRules,
              before: Track | None) -> Track | None:
    """The track of a whole frame's markers, or None if one is not known."""
    m = seen.markers
    if not m.complete:
        return None
    chosen = []
    for joint in JOINTS:
        mk = m.marker(joint)
        assert mk is not None  # complete
        chosen.append(next(b for b in seen.blobs if b.colour == colour_index[joint]
                           and b.centre_px == mk.centre_px))
    return Track.start(chosen, before)

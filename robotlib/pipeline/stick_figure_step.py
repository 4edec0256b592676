"""Step 5 of DESIGN.md §3: the stick figure of each frame, from one of several sources.

Requires: `Observation` records in frame order, the first ``n_register`` of them the
registration (the arm stretched out in the image plane, thesis Fig. 4.13).
Provides: one `PerceivedFrame` per observation.

`PERCEPTION` registers every perception variant of the product; `SOURCES` holds the ones that
give a stick figure, chosen by name: ``perspective`` and ``thesis`` (the vision chain,
`robotlib.pipeline.marker_step.MarkerFinder`, then our perspective or the thesis's orthographic
method) and ``oracle`` (the simulator's true figure, in place of vision). `bridge_gaps` then
fills short runs of frames without a figure, with status ``interpolated``.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.motion.world_frame import reach_elbow
from robotlib.pipeline.marker_step import MarkerFinder, MarkerObservation
from robotlib.pipeline.records import (
    INTERPOLATED,
    LOST,
    ORACLE,
    REGISTERING,
    Observation,
    PerceivedFrame,
)
from robotlib.registry import Registry
from vision import perspective
from vision.camera import Camera
from vision.colour_table import ColourTable
from vision.estimate import StickFigureEstimator, WristRay
from vision.markers import Markers
from vision.orthographic import OrthographicEstimator
from vision.perspective import PerspectiveEstimator
from vision.stick_figure import direction_to_rq, stick_directions

#: Longest run of frames without a figure that `bridge_gaps` fills, at the thesis's 15 fps.
MAX_GAP_FRAMES = 3
#: The same span in time, for other camera rates (`max_gap_frames`).
MAX_GAP_S = MAX_GAP_FRAMES / 15.0


def max_gap_frames(fps: float) -> int:
    """The longest gap `bridge_gaps` fills at a camera rate: `MAX_GAP_S` in frames (3 at 15
    fps, 6 at 30).

    >>> max_gap_frames(15.0), max_gap_frames(30.0)
    (3, 6)
    """
    return int(round(MAX_GAP_S * fps))

#: Frames `bridge_gaps` neither fills nor bridges across: the registration, and frames a
#: damaged log lost (no truth there to measure a filled figure against).
_NOT_BRIDGED = (REGISTERING, LOST)

_NO_FIGURE = np.full(4, np.nan)
_NO_FIGURE.setflags(write=False)


class StickFigureSource(ABC):
    """Observations in frame order -> perceived frames."""

    needs_frames: ClassVar[bool]  # whether `perceive` needs camera frames (else ground truth)

    def __init__(self, n_register: int = 10) -> None:
        if int(n_register) != n_register or n_register < 1:
            raise BadInput(f"registration needs at least one frame, got {n_register}")
        self.n_register = int(n_register)

    def markers(self, observation: Observation) -> MarkerObservation | None:
        """Steps 2-4 of the next frame: its markers (None for a source that sees none)."""
        return None

    @abstractmethod
    def figure(self, observation: Observation, seen: MarkerObservation | None,
               seconds: float = 0.0) -> PerceivedFrame:
        """Step 5 of the next frame, from its markers (``seconds``: what finding them
        cost)."""

    def perceive(self, observation: Observation) -> PerceivedFrame:
        """The next frame's markers and figure."""
        t0 = time.perf_counter()
        seen = self.markers(observation)
        return self.figure(observation, seen, time.perf_counter() - t0)

    def lost(self, observation: Observation) -> PerceivedFrame:
        """A frame the log lost: a registration frame still counts as one (without a figure),
        any later one has status ``lost``."""
        if observation.index < self.n_register:
            return PerceivedFrame(_NO_FIGURE, REGISTERING)
        return PerceivedFrame(_NO_FIGURE, LOST)

    def segment_lengths(self) -> tuple[float, float] | None:
        """The upper and lower arm's lengths as registered (in the estimator's units: only
        their ratio is known), or None where nothing was registered."""
        return None

    def upper_directions(self, markers: Markers) -> NDArray[np.float64]:
        """The upper arm's possible directions (K, 3) from a frame's shoulder and elbow
        (`StickFigureEstimator.upper_directions`); K = 0 where the source cannot tell."""
        return np.zeros((0, 3))

    def wrist_ray(self, markers: Markers) -> WristRay | None:
        """A frame's shoulder point and wrist ray where the elbow is hidden
        (`StickFigureEstimator.wrist_ray`); None where the source cannot tell."""
        return None


class VisionSource(StickFigureSource):
    """The vision chain and a stick-figure estimator. The first ``n_register`` frames register
    (status ``registering``, each frame classified whole); the estimator registers on the
    complete ones among them. After that the markers are tracked (`MarkerFinder`; how often it
    fell back to the whole frame: ``finder.counts``)."""

    needs_frames = True

    def __init__(self, table: ColourTable,
                 estimator: Callable[[Camera | None, int], StickFigureEstimator],
                 n_register: int = 10, warm_up: Callable[[], None] | None = None) -> None:
        super().__init__(n_register)
        self.finder = MarkerFinder(table)
        # compile (or load) the lookups and the estimator's step now, not inside a frame
        self.finder.warm_up()
        if warm_up is not None:
            warm_up()
        self._make_estimator = estimator
        self.estimator: StickFigureEstimator | None = None
        self._camera: Camera | None = None
        self._pending: list[Markers | None] = []  # None: a registration frame the log lost
        self.last: MarkerObservation | None = None  # the last frame's steps 2-4 (timed)

    def markers(self, observation: Observation) -> MarkerObservation:
        if observation.frame is None:
            raise BadInput(f"frame {observation.index}: vision needs a camera frame")
        # the whole frame while registering, then the tracked windows (`MarkerFinder`)
        seen = self.finder.find(observation.frame, full=self.estimator is None)
        self.last = seen
        return seen

    def figure(self, observation: Observation, seen: MarkerObservation | None,
               seconds: float = 0.0) -> PerceivedFrame:
        if seen is None:
            raise BadInput(f"frame {observation.index}: vision needs the frame's markers")
        t0 = time.perf_counter()
        m = seen.markers
        if self._camera is None:
            self._camera = observation.camera  # the registration's camera
        if self.estimator is None:
            self._register(m)
            return PerceivedFrame(_NO_FIGURE, REGISTERING, seconds + time.perf_counter() - t0,
                                  m, seen.blobs)
        figure, status = self.estimator.estimate(m)
        stick = _NO_FIGURE if figure is None else figure.as_array()
        return PerceivedFrame(stick, status, seconds + time.perf_counter() - t0, m, seen.blobs)

    def lost(self, observation: Observation) -> PerceivedFrame:
        if self.estimator is None:
            self._register(None)
            return PerceivedFrame(_NO_FIGURE, REGISTERING)
        return PerceivedFrame(_NO_FIGURE, LOST)

    def _register(self, markers: Markers | None) -> None:
        """One more registration frame; after the last one, register on the complete ones."""
        self._pending.append(markers)
        if len(self._pending) == self.n_register:
            good = [p for p in self._pending if p is not None and p.complete]
            if not good:
                raise BadInput("registration failed: no frame of the first "
                               f"{self.n_register} shows all three markers")
            self.estimator = self._make_estimator(self._camera, len(good)).register(good)

    def upper_directions(self, markers: Markers) -> NDArray[np.float64]:
        if self.estimator is None:
            return np.zeros((0, 3))
        return self.estimator.upper_directions(markers)

    def wrist_ray(self, markers: Markers) -> WristRay | None:
        return None if self.estimator is None else self.estimator.wrist_ray(markers)

    def segment_lengths(self) -> tuple[float, float] | None:
        reg = None if self.estimator is None else self.estimator.registration_
        if reg is None:
            return None
        # the perspective method's lengths (registration units), else the thesis's pixels
        return reg.length if all(np.isfinite(reg.length)) else reg.lmax_px


class OracleSource(StickFigureSource):
    """The ground truth as perception: registration frames first, then the true figures."""

    needs_frames = False

    def figure(self, observation: Observation, seen: MarkerObservation | None = None,
               seconds: float = 0.0) -> PerceivedFrame:
        if observation.index < self.n_register:
            return PerceivedFrame(_NO_FIGURE, REGISTERING)
        if observation.truth is None:
            raise BadInput("--perception oracle needs the ground truth, and this run has none")
        return PerceivedFrame(np.array(observation.truth.stick, dtype=float), ORACLE)


def _perspective(camera: Camera | None, n: int) -> StickFigureEstimator:
    if camera is None:
        raise BadInput("the perspective method needs the camera model of the frames")
    return PerspectiveEstimator(camera, n_register=n)


def _orthographic(camera: Camera | None, n: int) -> StickFigureEstimator:
    return OrthographicEstimator(n_register=n)


@dataclass(frozen=True)
class PerceptionSpec:
    """A perception variant (`PERCEPTION`): whether it reads camera frames (and so needs a
    colour table) or the simulator's truth in their place, and what it is."""

    needs_frames: bool
    about: str


@dataclass(frozen=True)
class SourceSpec(PerceptionSpec):
    """A perception variant the main job runs (`SOURCES`): its stick-figure source's factory
    from (the colour table or None, registration frames)."""

    build: Callable[[ColourTable | None, int], StickFigureSource]


def _vision(estimator: Callable[[Camera | None, int], StickFigureEstimator],
            warm_up: Callable[[], None] | None = None
            ) -> Callable[[ColourTable | None, int], StickFigureSource]:
    def build(table: ColourTable | None, n: int) -> StickFigureSource:
        if table is None:
            raise BadInput("vision needs a colour table")
        return VisionSource(table, estimator, n, warm_up)
    return build


#: Every perception variant of the product; the fuzzy perception registers its own
#: (`robotlib.fuzzy.perception`) and shares ``oracle``.
PERCEPTION: Registry[PerceptionSpec] = Registry("perception method", {
    "perspective": SourceSpec(True, "vision, perspective method (ours)",
                              _vision(_perspective, perspective.warm_up)),
    "thesis": SourceSpec(True, "vision, the thesis's orthographic method", _vision(_orthographic)),
    "oracle": SourceSpec(False, "the simulator's truth in place of vision (the true figure; "
                         "for the fuzzy imitation, the renderer's labels)",
                         lambda table, n: OracleSource(n)),
})
#: The variants that give a stick figure, the ones the main job runs.
SOURCES: Registry[SourceSpec] = PERCEPTION.of_type("perception method", SourceSpec)


def _slerp(a: NDArray[np.float64], b: NDArray[np.float64], w: float) -> NDArray[np.float64]:
    """Unit vector w of the way from a to b along the great circle."""
    cos = float(np.clip(a @ b, -1.0, 1.0))
    ang = np.arccos(cos)
    if ang < 1e-9:
        return a
    return (np.sin((1 - w) * ang) * a + np.sin(w * ang) * b) / np.sin(ang)


def _hand_on_ray(ray: WristRay, hand_guess: NDArray[np.float64], upper_guess: NDArray[np.float64],
                 reach: float) -> NDArray[np.float64] | None:
    """The segment directions (2, 3) whose wrist is on ``ray`` at ``reach`` from the shoulder
    (the root nearest ``hand_guess``, relative to the shoulder), the elbow on the side of
    ``upper_guess``; None where the ray passes further than ``reach`` from the shoulder."""
    o = ray.origin - ray.shoulder
    b = float(ray.direction @ o)
    disc = b * b - (float(o @ o) - reach * reach)
    if disc < 0:
        return None
    roots = [t for t in (-b - np.sqrt(disc), -b + np.sqrt(disc)) if t > 0]
    if not roots:
        return None
    hands = [ray.origin + t * ray.direction - ray.shoulder for t in roots]
    hand = min(hands, key=lambda h: float(np.linalg.norm(h - hand_guess)))
    elbow, hand = reach_elbow(hand[None], upper_guess[None], ray.lengths)
    upper = elbow[0] / np.linalg.norm(elbow[0])
    lower = hand[0] - elbow[0]
    return np.array([upper, lower / np.linalg.norm(lower)])


def bridge_gaps(frames: Sequence[PerceivedFrame], max_gap: int = MAX_GAP_FRAMES,
                upper: Callable[[Markers], NDArray[np.float64]] | None = None,
                wrist: Callable[[Markers], WristRay | None] | None = None
                ) -> tuple[PerceivedFrame, ...]:
    """Fill runs of frames without a figure between frames with one, where at most
    ``max_gap`` of them are guessed (neither segment measured), and at most twice that in all.

    Each segment's direction is interpolated through the frames with a figure on both sides:
    with two on each side (or two on one), a cubic (or quadratic) through them, component by
    component, normalised; with one on each, along the great circle between them. A gap in a
    fast curve (a circle drawn in ten frames) follows the curve instead of cutting its chord.
    A filled frame keeps its markers and blobs and gets status ``interpolated``. Longer gaps,
    gaps at either end, the registration frames and frames a damaged log lost stay as they are.

    Where a filled frame still shows the shoulder and the elbow (the wrist hidden, often by
    the body), ``upper`` (the estimator's `upper_directions`) gives the upper arm's possible
    directions from them, and the one nearest the interpolated direction replaces it: only the
    forearm is then interpolated, and the frame counts as measured, not guessed. The hand
    crossing in front of the body hides the wrist from a camera behind the demonstrator for
    four frames at 15 fps (UTD-MHAD s4's triangle and cross, a11_s4_t4, a8_s4_t4); a gap left
    unbridged is no better off, since the path level's reader then joins its ends by a chord
    (`robotlib.gesture.segment.prepare_path`). On the 111 UTD-MHAD clips' true figures (gaps
    of 4 and 6 frames cut anywhere in the performed frames, `tools/gap_fill_error.py`) the
    hand bridged this way is 8 and 12 cm from the truth on average, the chord 16 and 23 cm.

    Where it shows the shoulder and the wrist (the elbow hidden: the upper arm points away
    from a camera behind the demonstrator, and the elbow passes behind the torso), ``wrist``
    (the estimator's `wrist_ray`) gives the wrist marker's ray: the hand is put on it at its
    distance from the shoulder interpolated across the gap (a distance changes slowly where a
    direction does not), and the elbow where the two segments reach it, on the side of the
    interpolated elbow. Such a frame's hand is measured, not guessed: over the s1 swipes of
    UTD-MHAD in the world frame it is 2.5 cm from the truth on average (at most 5.5), against
    20 cm for the interpolated hand.
    """
    if int(max_gap) != max_gap or max_gap < 0:
        raise BadInput(f"max_gap must be an integer >= 0, got {max_gap}")
    out = list(frames)
    n = len(out)

    def ray_of(k: int) -> WristRay | None:
        m = out[k].markers
        if wrist is None or m is None or m.elbow is not None:
            return None
        return wrist(m)

    def upper_of(k: int) -> NDArray[np.float64] | None:
        m = out[k].markers
        if upper is None or m is None:
            return None
        options = upper(m)
        return options if len(options) else None

    t = 0
    while t < n:
        if out[t].has_figure or out[t].status in _NOT_BRIDGED:
            t += 1
            continue
        start = t
        while t < n and not out[t].has_figure and out[t].status not in _NOT_BRIDGED:
            t += 1
        end = t  # the first frame after the gap (or n)
        if start == 0 or end == n or end - start > 2 * max_gap or not out[start - 1].has_figure \
                or not out[end].has_figure:
            continue
        rays = [ray_of(k) for k in range(start, end)]
        uppers = [upper_of(k) for k in range(start, end)]
        if sum(r is None and u is None for r, u in zip(rays, uppers, strict=True)) > max_gap:
            continue
        known = [i for i in (start - 2, start - 1) if i >= 0 and out[i].has_figure] + [
            i for i in (end, end + 1) if i < n and out[i].has_figure]
        if len(known) >= 3:
            dirs = np.array([stick_directions(out[i].stick) for i in known])  # (K, 2, 3)
            fit = np.polynomial.polynomial.polyfit(np.array(known, dtype=float),
                                                   dirs.reshape(len(known), 6),
                                                   len(known) - 1)
        a, b = stick_directions(out[start - 1].stick), stick_directions(out[end].stick)
        measured = 0
        for k, ray, options in zip(range(start, end), rays, uppers, strict=True):
            w = (k - start + 1) / (end - start + 1)
            if len(known) >= 3:
                d = np.polynomial.polynomial.polyval(float(k), fit).reshape(2, 3)
                d = d / np.linalg.norm(d, axis=1, keepdims=True)
            else:
                d = np.array([_slerp(a[s], b[s], w) for s in range(2)])
            if options is not None:
                d[0] = options[int(np.argmax(options @ d[0]))]
                measured += 1
            if ray is not None:
                l1, l2 = ray.lengths
                reach = (1 - w) * np.linalg.norm(l1 * a[0] + l2 * a[1]) \
                    + w * np.linalg.norm(l1 * b[0] + l2 * b[1])
                on_ray = _hand_on_ray(ray, l1 * d[0] + l2 * d[1], d[0], float(reach))
                if on_ray is not None:
                    d, measured = on_ray, measured + 1
            stick = np.concatenate([direction_to_rq(d[0]), direction_to_rq(d[1])])
            out[k] = replace(out[k], stick=stick, status=INTERPOLATED)
        if end - start - measured > max_gap:  # the rays missed: too much of it was guessed
            out[start:end] = frames[start:end]
    return tuple(out)

"""Stick-figure estimation from marker centres: what both methods share (DESIGN.md §4).

Both start with a **registration**: the mean of the first ``n_register`` (10) frames in which the
demonstrator holds the arm stretched out in the image plane, q = 0 (thesis Fig. 4.13, errata in
DESIGN.md §9). Then each frame's markers give a stick figure, or None with the reason. The
methods are subclasses of `StickFigureEstimator` (its docstring lists the status strings), one
per module: `vision.orthographic.OrthographicEstimator`, the thesis's (§4.6.1, eqs. 4.1-4.6
corrected), and `vision.perspective.PerspectiveEstimator`, ours, through the camera model, with
the depth ambiguity resolved by `vision.depth_branch`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from vision.markers import JOINTS, Markers
from vision.stick_figure import StickFigure

OK = "ok"
FLAG_RAY_MISSED = "ray_missed"
FLAG_CLIPPED = "clipped"
FLAG_TOUCHING = "touching"


@dataclass(frozen=True)
class WristRay:
    """A frame's shoulder point and its wrist marker's ray, in V and registration units: the
    wrist is at ``origin + t * direction`` for some t > 0, ``lengths`` (upper, lower arm) from
    the shoulder along the arm."""

    shoulder: NDArray[np.float64]  # (3,)
    origin: NDArray[np.float64]  # (3,) the camera's optical centre
    direction: NDArray[np.float64]  # (3,) unit
    lengths: tuple[float, float]


@dataclass(frozen=True)
class Registration:
    """What registration learnt; units: px for the thesis method, registration units (the
    registered plane at distance 1 ahead of the camera) for the perspective one, whose fields
    are NaN for the thesis method."""

    n_frames: int
    lmax_px: tuple[float, float]  # thesis: upper, lower arm pixel length
    length: tuple[float, float]  # perspective: l1, l2
    plane_offset: float  # perspective: registered plane x_V = camera x + plane_offset
    range_reg: tuple[float, float, float]  # perspective: distance camera -> marker, by joint
    area_reg_px: tuple[float, float, float]  # mean blob area by joint
    directions: tuple[tuple[float, float, float], tuple[float, float, float]]  # unit, in V
    log_area_sd: tuple[float, float, float]  # spread of ln(area) used by the area cue


def centres(m: Markers) -> NDArray[np.float64]:
    """(3, 2) marker centres (u, v) in JOINTS order; every marker must be known."""
    return np.array([getattr(m, j).centre_px for j in JOINTS], dtype=float)


def unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    n = math.sqrt(float(v @ v))
    if not math.isfinite(n) or n == 0:
        raise BadInput("two markers coincide: a segment has no direction")
    return v / n


def float2(values: Iterable[float]) -> tuple[float, float]:
    a, b = (float(x) for x in values)  # exactly two, or ValueError
    return a, b


def float3(values: Iterable[float]) -> tuple[float, float, float]:
    a, b, c = (float(x) for x in values)  # exactly three, or ValueError
    return a, b, c


class StickFigureEstimator(ABC):
    """Markers per frame -> (StickFigure | None, status). Stateful: call `register` first.

    Parameters
    ----------
    n_register : int
        Frames averaged at registration (10, thesis Fig. 4.13).
    min_log_area_sd : float
        Floor of the ln(area) spread recorded at registration (used by the perspective
        method's area cue).

    Status strings returned with each frame:

    - ``"ok"``;
    - flags joined by ``"+"`` when the figure is usable but qualified: ``"ray_missed"``
      (perspective: closest point used), ``"clipped"`` (thesis: L > Lmax, so q was clipped to 0),
      ``"touching"`` (two marker discs touch in the image, so one may be partly hidden:
      `Markers.touching`), e.g. ``"clipped+touching"``;
    - ``"missing"`` or ``"ambiguous"`` with figure None: a marker is not known (the detail is in
      `Markers.describe`).
    """

    method: ClassVar[str]

    def __init__(self, n_register: int = 10, min_log_area_sd: float = 0.03) -> None:
        if int(n_register) != n_register or n_register < 1:
            raise BadInput(f"n_register must be a positive integer, got {n_register}")
        self.n_register = int(n_register)
        self.min_log_area_sd = float(min_log_area_sd)
        self.registration_: Registration | None = None

    # --- registration -----------------------------------------------------------------------
    def register(self, frames: Sequence[Markers]) -> StickFigureEstimator:
        """Learn the registration from the first ``n_register`` frames (all markers needed)."""
        frames = list(frames)[: self.n_register]
        if len(frames) < self.n_register:
            raise BadInput(f"registration needs {self.n_register} frames, got {len(frames)}")
        for k, m in enumerate(frames):
            if not m.complete:
                raise BadInput(f"registration frame {k} lacks a marker ({m.describe()})")
        pix = np.array([centres(m) for m in frames])  # (n, 3, 2)
        areas = np.array([[getattr(m, j).area_px for j in JOINTS] for m in frames], dtype=float)
        if not np.all(np.isfinite(areas) & (areas > 0)):
            raise BadInput("registration: every marker needs a positive blob area")
        lmax = np.linalg.norm(np.diff(pix, axis=1), axis=2).mean(axis=0)
        if np.any(lmax <= 0):
            raise BadInput("registration: two markers coincide in the image")
        length, offset, ranges, dirs = self._register_geometry(pix)
        dirs = np.array([unit(d) for d in dirs])
        self.registration_ = Registration(
            len(frames), (float(lmax[0]), float(lmax[1])), length, offset, ranges,
            float3(areas.mean(axis=0)),
            (float3(dirs[0]), float3(dirs[1])),
            float3(np.maximum(np.log(areas).std(axis=0), self.min_log_area_sd)),
        )
        self.reset()
        return self

    @abstractmethod
    def _register_geometry(self, pix: NDArray[np.float64]) -> tuple[
            tuple[float, float], float, tuple[float, float, float], NDArray[np.float64]]:
        """From the registration frames' centres (n, 3, 2): (segment lengths, plane offset,
        marker ranges, mean segment directions (2, 3) in V, not yet unit)."""

    @abstractmethod
    def reset(self) -> None:
        """Forget the temporal history (keep the registration)."""

    # --- per frame --------------------------------------------------------------------------
    def estimate(self, markers: Markers) -> tuple[StickFigure | None, str]:
        """One frame's markers -> (stick figure or None, status); the statuses are the class's."""
        reg = self.registration_
        if reg is None:
            raise BadInput("the stick-figure estimator is not registered: call register() first")
        s, e, w = markers.shoulder, markers.elbow, markers.wrist  # JOINTS order
        if s is None or e is None or w is None:
            return None, markers.status
        flags = []
        if markers.touching:
            flags.append(FLAG_TOUCHING)
        # per frame: plain floats and one small array each (this runs at the camera's rate)
        uv = [*s.centre_px, *e.centre_px, *w.centre_px]
        if not all(math.isfinite(x) for x in uv):
            raise BadInput("marker centres must be finite")
        pix = np.array(uv, dtype=float).reshape(3, 2)
        areas = np.array([s.area_px, e.area_px, w.area_px], dtype=float)
        dirs, flag = self._directions(pix, areas, reg)
        if flag:
            flags.append(flag)
        return StickFigure.from_directions(dirs[0], dirs[1]), "+".join(flags) or OK

    def wrist_ray(self, markers: Markers) -> WristRay | None:
        """For a frame whose elbow is not seen: the shoulder's point and the wrist marker's ray
        (`WristRay`), or None where the method cannot place them (this one, or the shoulder or
        the wrist not seen). The temporal filter is neither read nor updated."""
        return None

    def upper_directions(self, markers: Markers) -> NDArray[np.float64]:
        """The upper arm's possible unit directions (K, 3) in V from the shoulder and elbow
        markers alone, for a frame whose wrist is not seen: K = 0 where the method cannot
        tell (this one, or a marker missing); the perspective method gives both depth
        branches. The temporal filter is neither read nor updated."""
        return np.zeros((0, 3))

    @abstractmethod
    def _directions(self, pix: NDArray[np.float64], areas: NDArray[np.float64],
                    reg: Registration) -> tuple[NDArray[np.float64], str | None]:
        """One frame's centres (3, 2) and areas (3,) -> unit directions (2, 3) in V, and a
        status flag or None."""

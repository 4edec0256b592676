"""Perception providers: camera frames -> per-frame stick figures, or the ground truth.

`VisionPerception` is the thesis's chain (DESIGN.md §3): colour table -> class image -> blobs
-> markers -> stick figure, by the thesis's orthographic method or our perspective one.
`oracle_perception` feeds the demonstrator's true stick figure in its place (a ground-truth
provider plugged in where the vision pipeline is), to separate perception error from the
inverse model's and the execution's.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vision.blobs import Blob, find_blobs
from vision.camera import Camera
from vision.colour_table import ColourTable
from vision.estimate import StickFigureEstimator
from vision.frame import YUV422Frame
from vision.markers import Markers, find_markers, marker_colour_index

PERCEPTION_METHODS = ("perspective", "thesis", "oracle")


@dataclass(frozen=True)
class PerceivedFrame:
    """One frame's perception: the markers (None for the oracle), the figure or NaN, status."""

    markers: Markers | None
    stick: NDArray[np.float64]  # (4,), NaN when no figure
    status: str
    seconds: float  # time spent perceiving this frame
    blobs: tuple[Blob, ...] = ()  # the marker colours' blobs


class VisionPerception:
    """The vision pipeline over a frame sequence whose first frames are the registration."""

    def __init__(self, table: ColourTable, method: str, camera: Camera,
                 n_register: int = 10) -> None:
        self.table = table
        self.colour_index = marker_colour_index(table.class_names)
        self.estimator = StickFigureEstimator(method=method, camera=camera,
                                              n_register=n_register)
        self.n_register = n_register
        self._pending: list[Markers] = []
        self._colours = sorted(set(self.colour_index.values()))

    def blobs_and_markers(self, frame: YUV422Frame) -> tuple[list[Blob], Markers]:
        blobs = find_blobs(self.table.classify(frame), colours=self._colours)
        return blobs, find_markers(blobs, self.colour_index)

    def perceive(self, frame: YUV422Frame) -> PerceivedFrame:
        """One frame in order. The first ``n_register`` frames register (status
        ``registering``); the estimator registers on the complete ones among them."""
        t0 = time.perf_counter()
        blobs, m = self.blobs_and_markers(frame)
        if len(self._pending) < self.n_register:
            self._pending.append(m)
            if len(self._pending) == self.n_register:
                good = [p for p in self._pending if p.complete]
                if not good:
                    from vision.errors import BadInput

                    raise BadInput("registration failed: no frame of the first "
                                   f"{self.n_register} shows all three markers")
                self.estimator.n_register = len(good)
                self.estimator.register(good)
            return PerceivedFrame(m, np.full(4, np.nan), "registering",
                                  time.perf_counter() - t0, tuple(blobs))
        figure, status = self.estimator.estimate(m)
        stick = figure.as_array() if figure is not None else np.full(4, np.nan)
        return PerceivedFrame(m, stick, status, time.perf_counter() - t0, tuple(blobs))


def oracle_perception(true_stick: NDArray[np.float64], n_register: int = 10
                      ) -> list[PerceivedFrame]:
    """The ground truth as perception: registration frames first, then the true figures."""
    out = []
    for i, s in enumerate(np.asarray(true_stick, dtype=float)):
        if i < n_register:
            out.append(PerceivedFrame(None, np.full(4, np.nan), "registering", 0.0))
        else:
            out.append(PerceivedFrame(None, s.copy(), "oracle", 0.0))
    return out

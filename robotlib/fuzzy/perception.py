"""What the imitator perceives of the actor: blob features of its three markers (thesis §4.5.1).

Pipeline per frame (DESIGN.md §3, §6): rendered RGB -> YUV422 frame with sensor noise ->
colour table (a GRNN trained on this scene's rendered frames, labelled from PyBullet's
segmentation buffer) -> class image -> blobs (the main job's steps, `robotlib.pipeline.classify`
and `robotlib.pipeline.blobs`) -> for each marker
colour the largest blob -> features. The ``oracle`` mode replaces the colour table by the
segmentation labels themselves (perfect pixel classification), to separate colour-table error
from learning error.

Features per marker (the thesis's "center, area and orientation"), 6 numbers:
``present`` (1 if a blob was found), the centre ``u / W`` and ``v / H``, ``sqrt(area) / W``
(a length, so that it scales like the centre), and the orientation as ``e cos 2θ, e sin 2θ``
with the eccentricity ``e = 1 - minor / major``: the doubled angle removes the wrap at ±90°,
and the factor e silences the orientation of a near-round blob, which is noise. A marker not
seen in a frame keeps its last seen centre, area and orientation, with ``present = 0``.

The networks' inputs (`select_inputs`): by default presence, centre and area; the orientation is
recorded but left out. The markers are spheres, so a marker blob's orientation only says how the
limb's cylinders cut it; on the ERS-210 -> ERS-210 scene, adding it raised the validation error
(oracle perception, 400 steps: J3 RMS 0.07 -> 0.09-0.12 of the range over several network
sizes). ``inputs="centre-area-orientation"`` puts it back, as in the thesis.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from robotlib.backends.camera_sensor import NoiseModel, to_frame
from robotlib.backends.world import RenderedView
from robotlib.common.errors import BadInput
from robotlib.pipeline.blobs import MIN_AREA_PX, blobs
from robotlib.pipeline.classify import classify
from vision.colour_table import DEFAULT_CLASSES, ColourTable
from vision.table_training import train_colour_table

MODES = ("colour-table", "oracle")
INPUTS = {"centre-area": (0, 1, 2, 3), "centre-area-orientation": (0, 1, 2, 3, 4, 5)}
FEATURES_PER_MARKER = 6
FEATURE_NAMES = ("present", "u", "v", "sqrt_area", "e_cos2theta", "e_sin2theta")
ROLES = ("shoulder", "elbow", "wrist")
SENSOR_NOISE = NoiseModel(2.0, 2.0)  # standard deviations of the Y and U/V noise, code values


class Perceiver:
    """Class images and marker features from rendered views.

    Parameters
    ----------
    colours : the marker colours in order (shoulder, elbow, wrist), e.g. green, red, yellow.
    mode : "colour-table" or "oracle".
    rng : the source of sensor noise.
    """

    def __init__(self, colours: Sequence[str], mode: str, rng: np.random.Generator) -> None:
        if mode not in MODES:
            raise BadInput(f"perception mode is one of {', '.join(MODES)}, got {mode!r}")
        self.class_names = tuple(c.name for c in DEFAULT_CLASSES)
        for c in colours:
            if c not in self.class_names:
                raise BadInput(f"unknown marker colour {c!r}")
        self.colour_index = tuple(self.class_names.index(c) for c in colours)
        self.mode = mode
        self.rng = rng
        self.table: ColourTable | None = None

    def fit(self, views: Sequence[RenderedView], seed: int) -> Perceiver:
        """Train the colour table on labelled views (no-op in oracle mode)."""
        if self.mode == "colour-table":
            frames = [to_frame(v.rgb, self.rng, SENSOR_NOISE) for v in views]
            masks = [v.class_labels(self.class_names) for v in views]
            self.table = train_colour_table(frames, masks, seed=seed,
                                           provenance={"source": "fuzzy scene renders"})
        return self

    def classes(self, view: RenderedView) -> NDArray[np.uint8]:
        """The (H, W) class image of a view."""
        if self.mode == "oracle":
            return view.class_labels(self.class_names)
        if self.table is None:
            raise BadInput("the colour table is not trained: call fit() first")
        frame = to_frame(view.rgb, self.rng, SENSOR_NOISE)
        return classify(frame, self.table)

    def features(self, view: RenderedView) -> NDArray[np.float64]:
        """(3 * 6,) features of one view; NaN in place of a missing marker's measurements."""
        return marker_features(self.classes(view), self.colour_index)


def marker_features(classes: NDArray[np.uint8], colour_index: Sequence[int],
                    min_area_px: int = MIN_AREA_PX) -> NDArray[np.float64]:
    """Features of the largest blob of each colour, (len(colour_index) * 6,).

    A colour without a blob gives ``present = 0`` and NaN measurements (see `fill_missing`).
    """
    h, w = classes.shape
    found = blobs(classes, colour_index, min_area_px)
    out = np.full((len(colour_index), FEATURES_PER_MARKER), np.nan)
    out[:, 0] = 0.0
    for k, c in enumerate(colour_index):
        mine = [b for b in found if b.colour == c]  # sorted by decreasing area
        if not mine:
            continue
        b = mine[0]
        e = 1.0 - b.aspect
        th = 2.0 * b.orientation_rad
        out[k] = (1.0, b.centre_px[0] / w, b.centre_px[1] / h, np.sqrt(b.area_px) / w,
                  e * np.cos(th), e * np.sin(th))
    return out.reshape(-1)


def select_inputs(features: NDArray[np.float64], inputs: str) -> NDArray[np.float64]:
    """The network inputs among the (N, 3 * 6) features: ``inputs`` is a key of `INPUTS`."""
    if inputs not in INPUTS:
        raise BadInput(f"inputs is one of {', '.join(INPUTS)}, got {inputs!r}")
    x = np.asarray(features, dtype=float)
    if x.ndim != 2 or x.shape[1] % FEATURES_PER_MARKER:
        raise BadInput(f"features are (N, 6 k), got shape {x.shape}")
    cols = [m * FEATURES_PER_MARKER + c for m in range(x.shape[1] // FEATURES_PER_MARKER)
            for c in INPUTS[inputs]]
    return x[:, cols]


def fill_missing(features: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, F) features with NaNs -> each NaN replaced by the last seen value (0 before any)."""
    x = np.array(features, dtype=float)
    if x.ndim != 2:
        raise BadInput(f"features are (N, F), got shape {x.shape}")
    last = np.zeros(x.shape[1])
    for i in range(len(x)):
        row = x[i]
        gap = np.isnan(row)
        row[gap] = last[gap]
        last = row.copy()
    return x


__all__ = ["FEATURE_NAMES", "FEATURES_PER_MARKER", "INPUTS", "MODES", "Perceiver",
           "fill_missing", "marker_features", "select_inputs"]

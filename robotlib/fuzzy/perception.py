"""What the imitator perceives of the actor: features of its three markers' blobs (thesis §4.5.1).

`Perceiver(colours, mode, rng)` turns rendered views into features, frame by frame, through the
product's one vision chain (`robotlib.pipeline.marker_step.MarkerFinder`, whole frames). The
mode is a variant of `robotlib.pipeline.stick_figure_step.PERCEPTION` (`MODES`): ``colour-table``
(registered here) reads the noisy camera frame with a colour table trained on the scene's own
renders (`fit`); ``oracle`` reads the renderer's segmentation labels instead (`truth_frame`).
Per marker colour, the largest blob gives 6 features (`FEATURE_NAMES`): present, centre u / W
and v / H, sqrt(area) / W, and the orientation as e cos 2θ, e sin 2θ (e = 1 - minor / major).
`fill_missing` carries a lost marker's last values; `select_inputs` picks the networks'
inputs (`INPUTS`; why the orientation is left out by default: the README).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from robotlib.backends.camera_sensor import NoiseModel, to_frame
from robotlib.backends.world import RenderedView
from robotlib.common.errors import BadInput
from robotlib.pipeline.marker_step import MIN_AREA_PX, MarkerFinder, MarkerRules
from robotlib.pipeline.stick_figure_step import PERCEPTION, PerceptionSpec
from vision.blobs import Blob
from vision.colour_table import DEFAULT_CLASSES, ColourClass, ColourTable
from vision.frame import YUV422Frame
from vision.markers import MARKER_COLOURS
from vision.table_training import train_colour_table

PERCEPTION.register("colour-table", PerceptionSpec(
    True, "vision, the marker blobs' features (the fuzzy imitation; no stick figure)"))
#: The perception variants the fuzzy imitation runs (`PERCEPTION` says what each is).
MODES = ("colour-table", "oracle")
INPUTS = {"centre-area": (0, 1, 2, 3), "centre-area-orientation": (0, 1, 2, 3, 4, 5)}
FEATURES_PER_MARKER = 6
FEATURE_NAMES = ("present", "u", "v", "sqrt_area", "e_cos2theta", "e_sin2theta")
ROLES = ("shoulder", "elbow", "wrist")
SENSOR_NOISE = NoiseModel(2.0, 2.0)  # standard deviations of the Y and U/V noise, code values


class Perceiver:
    """Marker features from rendered views, through the vision chain.

    Parameters
    ----------
    colours : the marker colours in order (shoulder, elbow, wrist), e.g. green, red, yellow.
    mode : one of `MODES`.
    rng : the source of sensor noise.
    """

    def __init__(self, colours: Sequence[str], mode: str, rng: np.random.Generator) -> None:
        if mode not in MODES:
            raise BadInput(f"perception mode is one of {', '.join(MODES)}, got {mode!r}")
        self.class_names = tuple(c.name for c in DEFAULT_CLASSES)
        for c in colours:
            if c not in MARKER_COLOURS.values():
                raise BadInput(f"{c!r} is not a marker colour "
                               f"({', '.join(MARKER_COLOURS.values())})")
        self.colour_index = tuple(self.class_names.index(c) for c in colours)
        self.mode = mode
        self.vision = PERCEPTION[mode].needs_frames
        self.rng = rng
        self.table: ColourTable | None = None
        self.finder = None if self.vision else MarkerFinder(truth_table(DEFAULT_CLASSES),
                                                            track=False)

    def fit(self, views: Sequence[RenderedView], seed: int) -> Perceiver:
        """Train the colour table on labelled views (no-op in oracle mode)."""
        if self.vision:
            frames = [to_frame(v.rgb, self.rng, SENSOR_NOISE) for v in views]
            masks = [v.class_labels(self.class_names) for v in views]
            self.table = train_colour_table(frames, masks, seed=seed,
                                           provenance={"source": "fuzzy scene renders"})
            self.finder = MarkerFinder(self.table, track=False)
        return self

    def frame(self, view: RenderedView) -> YUV422Frame:
        """The frame the chain reads: the camera's, with sensor noise, or the labels' own."""
        if not self.vision:
            return truth_frame(view.class_labels(self.class_names))
        if self.finder is None:
            raise BadInput("the colour table is not trained: call fit() first")
        return to_frame(view.rgb, self.rng, SENSOR_NOISE)

    def features(self, view: RenderedView) -> NDArray[np.float64]:
        """(3 * 6,) features of one view; NaN in place of a missing marker's measurements."""
        frame = self.frame(view)
        assert self.finder is not None  # `frame` checked it
        found = self.finder.find(frame, full=True).blobs
        return blob_features(found, self.colour_index, frame.width_px, frame.height_px)


def truth_table(classes: Sequence[ColourClass]) -> ColourTable:
    """The colour table that reads a `truth_frame` back to its classes exactly."""
    bits = max(1, (len(classes) - 1).bit_length())
    index = np.arange(1 << (3 * bits))
    luma = index >> (2 * bits)
    lut = np.where(luma < len(classes), luma, 0).astype(np.uint8)
    return ColourTable(lut, bits, tuple(classes), provenance={"source": "segmentation labels"})


def truth_frame(classes: NDArray[np.uint8], n_classes: int = len(DEFAULT_CLASSES)
                ) -> YUV422Frame:
    """A class image (H, W) as the frame that `truth_table` reads back: class k as luma k
    (in the table's bits), no chroma."""
    c = np.asarray(classes)
    if c.ndim != 2 or c.dtype != np.uint8 or (c.size and int(c.max()) >= n_classes):
        raise BadInput(f"a class image is (H, W) uint8 below {n_classes}, got {c.dtype} "
                       f"{c.shape}")
    shift = 8 - max(1, (n_classes - 1).bit_length())
    data = np.zeros((*c.shape, 2), dtype=np.uint8)
    data[..., 0] = c << shift
    return YUV422Frame(data)


def marker_features(classes: NDArray[np.uint8], colour_index: Sequence[int],
                    min_area_px: int = MIN_AREA_PX) -> NDArray[np.float64]:
    """Features (len(colour_index) * 6,) of the largest blob of each colour of a class image
    (of `DEFAULT_CLASSES`), found by the vision chain on its `truth_frame`."""
    finder = MarkerFinder(truth_table(DEFAULT_CLASSES), MarkerRules(min_area_px=min_area_px),
                          track=False)
    h, w = np.shape(classes)
    return blob_features(finder.find(truth_frame(classes), full=True).blobs, colour_index, w, h)


def blob_features(found: Sequence[Blob], colour_index: Sequence[int], width_px: int,
                  height_px: int) -> NDArray[np.float64]:
    """Features of the largest of ``found`` of each colour, (len(colour_index) * 6,).

    A colour without a blob gives ``present = 0`` and NaN measurements (see `fill_missing`).
    """
    out = np.full((len(colour_index), FEATURES_PER_MARKER), np.nan)
    out[:, 0] = 0.0
    for k, c in enumerate(colour_index):
        mine = [b for b in found if b.colour == c]
        if not mine:
            continue
        b = max(mine, key=lambda b: b.area_px)  # the first of the largest
        e = 1.0 - b.aspect
        th = 2.0 * b.orientation_rad
        out[k] = (1.0, b.centre_px[0] / width_px, b.centre_px[1] / height_px,
                  np.sqrt(b.area_px) / width_px, e * np.cos(th), e * np.sin(th))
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
           "blob_features", "fill_missing", "marker_features", "select_inputs", "truth_frame",
           "truth_table"]

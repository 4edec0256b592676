"""The vision benchmark: the product's vision chain per frame beside OpenCV baselines, and the
accuracy of each against the renderer's ground truth.

`run_vision_bench` times the chain `robotlib imitate` runs (whole frames while registering,
then tracked windows) on the three default figures as the robot's camera sees them, beside two
OpenCV baselines given every advantage the chain has (the tight one, `tight_baseline`, and the
first one), and scores colour, blob and stick accuracy. Its docstring says how the frames are
made, what each side does and how it is timed; `robotlib bench vision` prints the result and
the README (vision at the camera's rate) has the figures. Nothing here asserts a time.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import cv2
import numpy as np
from numpy.typing import NDArray

from robotlib.bench.tight_baseline import DOES as TIGHT_BASELINE_DOES
from robotlib.bench.tight_baseline import (
    TightBaselineFinder,
    fit_yuv_thresholds,
    percentile_boxes,
)
from robotlib.log import topics
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.demonstration import demonstration
from robotlib.pipeline.marker_step import MarkerFinder, MarkerRules
from robotlib.pipeline.records import Observation
from robotlib.pipeline.stick_figure_step import SOURCES, VisionSource
from robotlib.training.colour_table import marker_precision_recall
from vision.blobs import Blob, component_blobs
from vision.camera import Camera
from vision.colour_table import ColourTable
from vision.estimate import StickFigureEstimator
from vision.frame import YUV422Frame
from vision.markers import JOINTS, MARKER_COLOURS, Markers, find_markers, marker_colour_index
from vision.perspective import PerspectiveEstimator
from vision.stick_figure import stick_error_deg

FIGURES = ("hline", "vline", "circle")
PIPELINE_DOES = ("the product's chain (robotlib.pipeline.stick_figure_step.VisionSource, "
                 "perspective): numba GRNN colour-table lookup of the YUYV words and run-based "
                 "labelling with moments in one pass, whole frames while registering, then "
                 "tracked windows with the guard's row scan; marker rules; stick figure")
TIGHT_DOES = TIGHT_BASELINE_DOES
OLD_DOES = ("the first baseline, kept to show what Python glue costs beside OpenCV's work: "
            "cv2.cvtColor YUYV->BGR->YCrCb of each colour's window (six conversions a tracked "
            "frame), cv2.inRange on YCrCb boxes, cv2.connectedComponentsWithStats, then the "
            "project's per-blob Python (vision.blobs.component_blobs, one cv2.moments and a "
            "Blob per component) and vision.markers.find_markers")
TRAIN_SEED_OFFSET = 5000  # the baseline's training frames: another seed than the test frames'
TRAIN_FRAMES = 24
STAGES = ("lookup", "blobs", "markers", "stick_figure")


@dataclass
class BenchFrames:
    frames: list[YUV422Frame]
    labels: list[np.ndarray]
    truth_centres: np.ndarray  # (N, 3, 2) projected true marker centres, px
    true_stick: np.ndarray  # (N, 4)
    drawing: np.ndarray  # (N,) frames of a figure (not registration / transition)
    registration: list[tuple[int, int]]  # (start, n) of each figure's registration frames
    cameras: list[Camera]  # each frame's camera
    phases: list[str]

    def figures(self) -> list[tuple[int, int, int]]:
        """(start, n_register, end) of each figure's frames."""
        out = []
        for k, (start, n) in enumerate(self.registration):
            end = self.registration[k + 1][0] if k + 1 < len(self.registration) else len(
                self.frames)
            out.append((start, n, end))
        return out


def render_bench_frames(table: ColourTable, seed: int = 0, quiet: bool = False,
                        figures: Sequence[str] = FIGURES, max_frames: int | None = None,
                        noise_sigma: float | None = None) -> BenchFrames:
    """The figures rendered as the robot sees them, with their ground truth (each figure's
    first ``max_frames`` frames if given; sensor noise ``noise_sigma`` on Y and U/V, default
    the camera's)."""
    from tqdm import tqdm

    from robotlib.backends.camera_sensor import DEFAULT_NOISE, NoiseModel, sense
    from robotlib.backends.scene import default_scene
    from robotlib.backends.world import DEMONSTRATOR, open_world
    from robotlib.robots import load_robot

    noise = DEFAULT_NOISE if noise_sigma is None else NoiseModel(noise_sigma, noise_sigma)

    rng = np.random.default_rng(seed)
    frames: list[YUV422Frame] = []
    labels: list[np.ndarray] = []
    centres: list[list[np.ndarray]] = []
    sticks: list[np.ndarray] = []
    drawing: list[bool] = []
    regs: list[tuple[int, int]] = []
    cameras: list[Camera] = []
    phases: list[str] = []
    scene = default_scene()
    names = load_robot("demonstrator").arm("right").joint_names
    spec = load_robot(scene.robot).description.cameras["top"]
    with open_world(scene) as world:
        for figure in figures:
            demo = demonstration(ImitationConfig(figure=figure, seed=seed))
            regs.append((len(frames), demo.motion.registration_frames))
            n = demo.n_frames if max_frames is None else min(demo.n_frames, max_frames)
            for i in tqdm(range(n), desc=f"rendering {figure}", file=sys.stderr,
                          leave=False, disable=quiet or None):
                world.pose(DEMONSTRATOR, dict(zip(names, demo.demo_q[i], strict=True)))
                seen = sense(world.render(), spec, rng, noise)
                view, camera = seen.view, seen.camera
                cameras.append(camera)
                frames.append(seen.frame)
                labels.append(view.class_labels(table.class_names))
                centres.append([camera.project(view.marker_positions[j])[0] for j in JOINTS])
                sticks.append(demo.true_stick[i])
                drawing.append(bool(demo.drawing[i]))
                phases.append(demo.phase(i))
    return BenchFrames(frames, labels, np.array(centres), np.array(sticks), np.array(drawing),
                       regs, cameras, phases)


# --- the baseline ------------------------------------------------------------------------------

Thresholds = dict[str, tuple[NDArray[np.uint8], NDArray[np.uint8]]]


def fit_thresholds(frames: Sequence[YUV422Frame], labels: Sequence[np.ndarray],
                   class_names: Sequence[str]) -> Thresholds:
    """Per joint, the 1st..99th percentile box of its marker colour's labelled pixels in
    OpenCV's YCrCb of the frames (the way a person sets inRange thresholds from calibration
    images), in OpenCV's channel order (Y, Cr, Cb)."""
    return percentile_boxes(frames, labels, class_names, _ycrcb, 1.0)


def _ycrcb(data: NDArray[np.uint8]) -> NDArray:
    return cv2.cvtColor(cv2.cvtColor(data, cv2.COLOR_YUV2BGR_YUYV), cv2.COLOR_BGR2YCrCb)


class BaselineFinder:
    """inRange + connected components (`run_vision_bench` says how), in the windows it is given."""

    def __init__(self, thresholds: Thresholds, colour_index: dict[str, int],
                 rules: MarkerRules | None = None) -> None:
        self.thresholds = [thresholds[j] for j in JOINTS]
        self.colour_index = colour_index
        self.colours = [colour_index[j] for j in JOINTS]
        self.order = [int(k) for k in np.argsort(self.colours, kind="stable")]
        self.rules = MarkerRules() if rules is None else rules

    def masks(self, data: NDArray[np.uint8]) -> list[NDArray]:
        """The whole frame's mask (255 inside the box) of each joint's colour."""
        ycc = _ycrcb(data)
        return [cv2.inRange(ycc, lo, hi) for lo, hi in self.thresholds]

    def find(self, data: NDArray[np.uint8], windows: Sequence[tuple[int, int, int, int]] = ()
             ) -> tuple[tuple[Blob, ...], Markers]:
        per_joint: list[list[Blob]] = []
        if windows:
            for (x0, y0, x1, y1), (lo, hi), c in zip(windows, self.thresholds, self.colours,
                                                     strict=True):
                mask = cv2.inRange(_ycrcb(data[y0:y1, x0:x1]), lo, hi)
                n, labels, stats, _ = cv2.connectedComponentsWithStats(
                    mask, connectivity=8, ltype=cv2.CV_32S)
                per_joint.append(component_blobs(labels, stats, n, c, self.rules.min_area_px,
                                                 x0, y0))
        else:
            for mask, c in zip(self.masks(data), self.colours, strict=True):
                bx, by, bw, bh = cv2.boundingRect(mask)
                if bw == 0 or bh == 0:
                    per_joint.append([])
                    continue
                n, labels, stats, _ = cv2.connectedComponentsWithStats(
                    mask[by:by + bh, bx:bx + bw], connectivity=8, ltype=cv2.CV_32S)
                per_joint.append(component_blobs(labels, stats, n, c, self.rules.min_area_px,
                                                 bx, by))
        found = tuple(b for k in self.order for b in per_joint[k])
        r = self.rules
        return found, find_markers(found, self.colour_index, r.min_area_px, r.min_aspect,
                                   r.ambiguity_ratio)

    def markers(self, data: NDArray[np.uint8],
                windows: Sequence[tuple[int, int, int, int]] = ()) -> Markers:
        return self.find(data, windows)[1]


# --- runs ----------------------------------------------------------------------------------------

#: OpenCV's worker threads while the baselines run: one, as the pipeline runs on one core (on
#: this 2-core machine, shared, the tight baseline on 60 circle frames took median 0.20 ms a
#: frame with 1 thread against 0.22 with OpenCV's default of 2: its windows are too small to
#: split).
OPENCV_THREADS = 1


@contextmanager
def opencv_threads(n: int) -> Iterator[None]:
    """OpenCV with ``n`` worker threads inside the block, as it was after."""
    before = cv2.getNumThreads()
    cv2.setNumThreads(n)
    try:
        yield
    finally:
        cv2.setNumThreads(before)


@dataclass
class FrameRecord:
    """One timed frame of a pass."""

    seconds: float
    stages_s: tuple[float, float, float, float]  # lookup, blobs, markers, stick figure
    markers: Markers
    stick: NDArray[np.float64]
    full_frame: str  # why it was classified whole, "" when tracked
    windows: tuple[tuple[int, int, int, int], ...]
    cold: bool  # the first frame after its figure's registration


#: Bytes written between frames by a flushed pass: more than this machine's caches, as the
#: renderer's work between two frames of the job is.
FLUSH_BYTES = 16 << 20


def run_pipeline(table: ColourTable, bench: BenchFrames, method: str = "perspective",
                 flush: NDArray[np.uint8] | None = None
                 ) -> tuple[list[FrameRecord], dict[str, Any]]:
    """One pass of the product's chain over the figures; the records and the tracking counts.
    With ``flush``, a buffer written through (one byte per cache line) before each frame."""
    out: list[FrameRecord] = []
    counts: dict[str, Any] = {"frames": 0, "tracked": 0, "lost": 0}
    full: dict[str, int] = {}
    for start, n_reg, end in bench.figures():
        source = SOURCES[method].build(table, n_reg)
        assert isinstance(source, VisionSource)  # a vision method
        for i in range(start, end):
            obs = Observation(i - start, bench.phases[i], bench.frames[i], bench.cameras[i])
            if flush is not None:
                flush[::64] += 1
            p = source.perceive(obs)
            seen = source.last
            assert seen is not None  # perceive sets it
            t = seen.times
            out.append(FrameRecord(p.seconds, (t.lookup_s, t.blobs_s, t.markers_s,
                                               max(p.seconds - t.total_s, 0.0)),
                                   seen.markers, p.stick, seen.full_frame, seen.windows,
                                   i == start + n_reg))
        c = source.finder.counts.as_dict()
        for k in ("frames", "tracked", "lost"):
            counts[k] += c[k]
        for r, v in source.finder.counts.full_frame.items():
            full[r] = full.get(r, 0) + v
    counts["full_frame"] = dict(sorted(full.items()))
    return out, counts


class MarkerBaseline(Protocol):
    """A baseline's markers of a frame, in the windows given (the whole frame without)."""

    colours: list[int]

    def markers(self, data: NDArray[np.uint8],
                windows: Sequence[tuple[int, int, int, int]] = ()) -> Markers: ...

    def masks(self, data: NDArray[np.uint8]) -> list[NDArray[np.uint8]]: ...


def run_baseline(finder: MarkerBaseline, bench: BenchFrames, windows_of: Sequence[
        tuple[tuple[int, int, int, int], ...]]) -> list[FrameRecord]:
    """One pass of the baseline with the pipeline's windows of each frame."""
    out: list[FrameRecord] = []
    nan = np.full(4, np.nan)
    for start, n_reg, end in bench.figures():
        est: StickFigureEstimator | None = None
        pending: list[Markers] = []
        for i in range(start, end):
            t0 = time.perf_counter()
            m = finder.markers(bench.frames[i].data, windows_of[i])
            t1 = time.perf_counter()
            stick = nan
            if est is None:
                pending.append(m)
                if len(pending) == n_reg:
                    good = [q for q in pending if q.complete]
                    if good:
                        est = PerspectiveEstimator(bench.cameras[start], n_register=len(good))
                        est.register(good)
            else:
                fig, _ = est.estimate(m)
                if fig is not None:
                    stick = fig.as_array()
            t2 = time.perf_counter()
            out.append(FrameRecord(t2 - t0, (t1 - t0, 0.0, 0.0, t2 - t1), m, stick,
                                   "" if windows_of[i] else "whole", windows_of[i],
                                   i == start + n_reg))
    return out


# --- measures ------------------------------------------------------------------------------------

def centre_errors(markers: Sequence[Markers], truth_centres: np.ndarray) -> NDArray[np.float64]:
    """Distance (px) of every known marker's centre from the true projected centre."""
    err = []
    for m, truth in zip(markers, truth_centres, strict=True):
        for j, joint in enumerate(JOINTS):
            mk = m.marker(joint)
            if mk is not None:
                err.append(float(np.hypot(*(np.array(mk.centre_px) - truth[j]))))
    return np.array(err)


def _centre_summary(err: NDArray[np.float64]) -> dict[str, Any]:
    if err.size == 0:
        return {"median": None, "p95": None, "markers": 0}
    return {"median": float(np.median(err)), "p95": float(np.percentile(err, 95)),
            "markers": int(err.size)}


def stick_errors(records: Sequence[FrameRecord], bench: BenchFrames) -> dict[str, Any]:
    """Mean angle error (deg) per segment over the figure frames with a perceived figure."""
    sticks = np.array([r.stick for r in records])
    ok = bench.drawing & np.all(np.isfinite(sticks), axis=1)
    if not ok.any():
        return {"upper": None, "lower": None, "frames": 0}
    e = stick_error_deg(sticks[ok], bench.true_stick[ok])
    return {"upper": float(e[:, 0].mean()), "lower": float(e[:, 1].mean()),
            "frames": int(ok.sum())}


def _ms(values: Sequence[float]) -> dict[str, float]:
    a = 1e3 * np.asarray(values, dtype=float)
    return {"median": float(np.median(a)), "p95": float(np.percentile(a, 95)),
            "mean": float(a.mean())}


def in_loop_cost(seed: int = 0) -> dict[str, Any]:
    """``timing`` of a `robotlib imitate` run of the circle (default noise, no log written)."""
    from robotlib.pipeline.job import imitate

    with tempfile.TemporaryDirectory(prefix="bench-in-loop-") as tmp:
        m = imitate(ImitationConfig(figure="circle", seed=seed), Path(tmp) / "run",
                    write_log=False)
    return dict(m["timing"])


def hide_marker(frame: YUV422Frame, label: NDArray[np.uint8], cls: int) -> YUV422Frame:
    """The frame with one class's pixels (and a 3-pixel ring: chroma bleeds) painted grey, as
    if something passed in front of that marker."""
    mask = cv2.dilate((label == cls).astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
    data = frame.data.copy()
    data[mask, 0] = 90
    data[mask, 1] = 128
    return YUV422Frame(data)


#: Frames the elbow's marker is hidden in `tracking_robustness`, from the figure's middle.
HIDDEN_FRAMES = 5
ROBUST_NOISE_SIGMA = 10.0


def tracking_robustness(table: ColourTable, seed: int = 0) -> dict[str, Any]:
    """Tracking on the circle with sensor noise sigma 10, then the same frames with the elbow's
    marker hidden for 5 frames in the middle of the figure: frames tracked and classified
    whole (by reason), and ``wrong_markers``, the frames whose markers are not the whole
    frame's (a wrong marker accepted; 0 is the rule); for the hidden marker, the frames it was
    hidden and the first frame tracked again."""
    noisy = render_bench_frames(table, seed + 1, quiet=True, figures=("circle",),
                                noise_sigma=ROBUST_NOISE_SIGMA)
    _, n_reg, end = noisy.figures()[0]
    mid = (n_reg + end) // 2
    hidden = range(mid, mid + HIDDEN_FRAMES)
    elbow = table.class_index(MARKER_COLOURS["elbow"])
    cases = {"noise_10": noisy.frames,
             "elbow_hidden_5": [hide_marker(f, lab, elbow) if i in hidden else f
                                for i, (f, lab) in enumerate(zip(noisy.frames, noisy.labels,
                                                                 strict=True))]}
    out: dict[str, Any] = {}
    for name, frames in cases.items():
        finder = MarkerFinder(table)
        tracked = [finder.find(f, full=i < n_reg) for i, f in enumerate(frames)]
        whole_frame = MarkerFinder(table, track=False)  # every frame classified whole
        whole = [whole_frame.find(f) for f in frames]
        out[name] = {**finder.counts.as_dict(), "wrong_markers": sum(
            a.markers != b.markers for a, b in zip(tracked, whole, strict=True))}
        if name == "elbow_hidden_5":
            again = next((i for i in range(hidden.stop, len(frames)) if tracked[i].tracked),
                         None)
            out[name] |= {"hidden": [hidden.start, hidden.stop - 1], "tracked_again": again,
                          "elbow_missing_while_hidden": all(
                              tracked[i].markers.elbow is None for i in hidden)}
    return out


def run_vision_bench(table: ColourTable, seed: int = 0, repeats: int = 5, quiet: bool = False,
                     bench: BenchFrames | None = None, train: BenchFrames | None = None,
                     in_loop: bool = True, robustness: bool = True) -> dict[str, Any]:
    """Speed and accuracy of the pipeline and the baselines (the README's vision section says
    what each side does, with its figures); ``bench`` and ``train`` replace the rendered test
    and training frames (the tests pass a few).

    The test frames are the three default figures as the robot's camera sees them; the
    baselines' colour boxes are fitted on training frames of their own (seed ``seed +
    TRAIN_SEED_OFFSET``), never on the test frames. Frames are timed one by one over
    ``repeats`` passes (median and p95 of all; cold: the first frame after registration).
    ``in_loop`` is the perception time of a `robotlib imitate` run of the circle, beside
    ``job_mean`` (the same mean over the bench's circle frames) and ``in_loop_median`` beside
    ``job_median``; ``flushed`` repeats the passes with the caches evicted between frames, what
    a renderer on the perceiving core costs. Nothing here asserts a time.
    """
    if bench is None:
        bench = render_bench_frames(table, seed, quiet)
    if train is None:
        from robotlib.training.labelled_frames import labelled_frames

        lf = list(labelled_frames(TRAIN_FRAMES, seed + TRAIN_SEED_OFFSET, table.class_names))
        train_frames, train_labels = [f.frame for f in lf], [f.mask for f in lf]
    else:
        train_frames, train_labels = train.frames, train.labels
    n = len(bench.frames)
    colour_index = marker_colour_index(table.class_names)
    baseline = TightBaselineFinder(fit_yuv_thresholds(train_frames, train_labels,
                                                      table.class_names), colour_index)
    old = BaselineFinder(fit_thresholds(train_frames, train_labels, table.class_names),
                         colour_index)

    # passes: the pipeline, then each baseline with the pipeline's windows of the same frames
    pipe_passes: list[list[FrameRecord]] = []
    base_passes: list[list[FrameRecord]] = []
    old_passes: list[list[FrameRecord]] = []
    counts: dict[str, Any] = {}
    for r in range(max(int(repeats), 1)):
        rec, c = run_pipeline(table, bench)
        pipe_passes.append(rec)
        if r == 0:
            counts = c
        windows = [x.windows for x in rec]
        with opencv_threads(OPENCV_THREADS):
            base_passes.append(run_baseline(baseline, bench, windows))
            old_passes.append(run_baseline(old, bench, windows))
    # the same passes with the caches flushed between frames, as the job's renderer does
    buffer = np.zeros(FLUSH_BYTES, dtype=np.uint8)
    flushed = [x for _ in range(max(int(repeats), 1))
               for x in run_pipeline(table, bench, flush=buffer)[0]]
    first = pipe_passes[0]
    pipe_all = [x for p in pipe_passes for x in p]
    base_all = [x for p in base_passes for x in p]
    pipe_ms = _ms([x.seconds for x in pipe_all])
    base_ms = _ms([x.seconds for x in base_all])
    old_ms = _ms([x.seconds for p in old_passes for x in p])
    stage_mean = {s: float(np.mean([x.stages_s[k] for x in pipe_all])) * 1e3
                  for k, s in enumerate(STAGES)}
    total = sum(stage_mean.values())
    stages = {s: {"mean": stage_mean[s],
                  "median": float(np.median([x.stages_s[k] for x in pipe_all])) * 1e3,
                  "share": stage_mean[s] / total if total > 0 else 0.0}
              for k, s in enumerate(STAGES)}
    tracked = [x.seconds for x in pipe_all if not x.full_frame]
    whole = [x.seconds for x in pipe_all if x.full_frame]
    circle = [k for k, f in enumerate(FIGURES) if k < len(bench.registration) and f == "circle"]
    job_mean = job_mean_flushed = job_median = None
    if circle:
        start, n_reg, end = bench.figures()[circle[0]]
        job_mean = float(np.mean([[x.seconds for x in p[start:end]] for p in pipe_passes])) * 1e3
        job_median = float(np.median([[x.seconds for x in p[start + n_reg:end]]
                                      for p in pipe_passes])) * 1e3
        m = len(bench.frames)
        job_mean_flushed = float(np.mean([x.seconds for k, x in enumerate(flushed)
                                          if start <= k % m < end])) * 1e3
    ms: dict[str, Any] = {
        "pipeline": pipe_ms["median"],
        "pipeline_p95": pipe_ms["p95"],
        "pipeline_mean": pipe_ms["mean"],
        "cold": float(np.median([x.seconds for x in pipe_all if x.cold])) * 1e3
        if any(x.cold for x in pipe_all) else None,
        "tracked": float(np.median(tracked)) * 1e3 if tracked else None,
        "full_frame": float(np.median(whole)) * 1e3 if whole else None,
        "baseline": base_ms["median"],
        "baseline_p95": base_ms["p95"],
        "baseline_mean": base_ms["mean"],
        "old_baseline": old_ms,
        # each side's split of a frame: markers (every vision step before the stick figure)
        # and the stick figure, median ms over all frames
        "split": {who: {"markers": float(np.median([x.stages_s[0] + x.stages_s[1]
                                                     + x.stages_s[2] for p in passes
                                                     for x in p])) * 1e3,
                        "stick_figure": float(np.median([x.stages_s[3] for p in passes
                                                         for x in p])) * 1e3}
                  for who, passes in (("pipeline", pipe_passes), ("baseline", base_passes),
                                      ("old_baseline", old_passes))},
        "stages": stages,
        # each frame's fastest pass: what the frame costs when no other process preempted it
        # in one of the passes (this machine's other jobs); not the figures above
        "undisturbed": {
            "pipeline": _ms(np.min([[x.seconds for x in p] for p in pipe_passes], axis=0)),
            "baseline": _ms(np.min([[x.seconds for x in p] for p in base_passes], axis=0)),
            "old_baseline": _ms(np.min([[x.seconds for x in p] for p in old_passes],
                                       axis=0))},
        "flushed": {**_ms([x.seconds for x in flushed]), "stages": {
            s: float(np.median([x.stages_s[k] for x in flushed])) * 1e3
            for k, s in enumerate(STAGES)}},
        "job_mean": job_mean,
        "job_mean_flushed": job_mean_flushed,
        "job_median": job_median,
        "in_loop": None,
        "in_loop_median": None,
    }
    if in_loop:
        timing = in_loop_cost(seed)
        ms["in_loop"] = float(timing["perception_ms_per_frame"])
        ms["in_loop_timing"] = timing
        spread = timing.get("perception_ms") or {}
        ms["in_loop_median"] = spread.get("median")
        if job_mean and job_mean_flushed:
            ms["in_loop_ratio"] = ms["in_loop"] / job_mean
            ms["in_loop_ratio_flushed"] = ms["in_loop"] / job_mean_flushed
        if job_median and ms["in_loop_median"]:
            ms["in_loop_ratio_median"] = ms["in_loop_median"] / job_median

    # accuracy: the classifier on whole frames, the tracked markers, the stick figures
    colour = marker_precision_recall(table.class_names, [table.classify(f) for f in bench.frames],
                                     bench.labels)
    base_colour = _mask_precision_recall(baseline, bench)
    old_colour = _mask_precision_recall(old, bench)
    thesis, _ = run_pipeline(table, bench, "thesis")
    robust = tracking_robustness(table, seed) if robustness else None
    return {
        "frames": n,
        "repeats": len(pipe_passes),
        "machine": {"cpus": os.cpu_count(), "load_avg": list(os.getloadavg()),
                    "opencv_threads_baselines": OPENCV_THREADS},
        "ms_per_frame": ms,
        "ratio": ms["pipeline"] / ms["baseline"],
        "ratio_p95": ms["pipeline_p95"] / ms["baseline_p95"],
        "ratio_old_baseline": ms["pipeline"] / old_ms["median"],
        "does": {"pipeline": PIPELINE_DOES, "baseline": TIGHT_DOES,
                 "old_baseline": OLD_DOES},
        "colour": colour,
        "blob_centre_error_px": _centre_summary(centre_errors([x.markers for x in first],
                                                              bench.truth_centres)),
        "stick_error_deg": {"thesis": stick_errors(thesis, bench),
                            "perspective": stick_errors(first, bench)},
        "tracking": counts,
        "tracking_robustness": robust,
        "baseline_accuracy": {
            **_baseline_accuracy(base_colour, base_passes[0], baseline.thresholds, "yuv", bench),
            "fitted_on": f"{len(train_frames)} training frames (random poses), not the test "
                         "frames",
        },
        "old_baseline_accuracy": _baseline_accuracy(old_colour, old_passes[0], old.thresholds,
                                                    "ycrcb", bench),
    }


def _baseline_accuracy(colour: dict[str, Any], first_pass: list[Any],
                       thresholds: Sequence[tuple[NDArray[Any], NDArray[Any]]], space: str,
                       bench: BenchFrames) -> dict[str, Any]:
    """A baseline's accuracy: colour, blob centres and stick figure on its first pass, and the
    colour boxes it used (``space``: the colour space they are in)."""
    return {
        "colour": colour,
        "blob_centre_error_px": _centre_summary(centre_errors(
            [x.markers for x in first_pass], bench.truth_centres)),
        "stick_error_deg": {"perspective": stick_errors(first_pass, bench)},
        "thresholds": {j: {f"lo_{space}": lo.tolist(), f"hi_{space}": hi.tolist()}
                       for j, (lo, hi) in zip(JOINTS, thresholds, strict=True)},
    }


def _mask_precision_recall(baseline: MarkerBaseline, bench: BenchFrames) -> dict[str, Any]:
    """Per-pixel precision and recall of the baseline's whole-frame masks against the labels."""
    out = {}
    for k, joint in enumerate(JOINTS):
        c = baseline.colours[k]
        tp = fp = fn = 0
        for f, lab in zip(bench.frames, bench.labels, strict=True):
            mask = baseline.masks(f.data)[k] > 0
            tp += int((mask & (lab == c)).sum())
            fp += int((mask & (lab != c)).sum())
            fn += int((~mask & (lab == c)).sum())
        out[MARKER_COLOURS[joint]] = {"precision": tp / max(tp + fp, 1),
                                      "recall": tp / max(tp + fn, 1)}
    return out


def run_log_bench(table: ColourTable, seed: int = 0) -> dict:
    """Reading a log (decompress and decode) and reading plus perceiving, frames per second."""
    from robotlib.log import CameraFrame, LogReader
    from robotlib.log.bench import read_speed

    read_fps = read_speed(n_frames=300, seed=seed)
    with tempfile.TemporaryDirectory(prefix="bench-") as tmp:
        from robotlib.pipeline.messages import open_log
        from robotlib.pipeline.watch import watch

        config = ImitationConfig(figure="circle", seed=seed)
        log = Path(tmp) / "circle.mcap"
        with open_log(log, config) as writer:
            watch(config, writer)
        best = 0.0
        for _ in range(3):
            t0 = time.perf_counter()
            count = 0
            vision = None
            with LogReader(log) as reader:
                for m in reader.messages([topics.FRAME]):
                    cf = CameraFrame.from_message(m.data)
                    frame = YUV422Frame.from_bytes(cf.data, cf.width_px, cf.height_px)
                    if vision is None:
                        vision = SOURCES["perspective"].build(table, 10)
                    vision.perceive(Observation(count, "", frame, cf.camera.to_camera()))
                    count += 1
            best = max(best, count / (time.perf_counter() - t0))
    return {"read_fps": read_fps, "read_and_perceive_fps": best,
            "read_and_perceive_frames": count}


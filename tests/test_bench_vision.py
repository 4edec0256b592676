"""The vision benchmark (robotlib/bench/vision.py) on a few rendered frames: every figure it
promises is there, and its accuracy numbers are those computed here, independently, on the
same frames. Times are reported, never asserted."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from robotlib.bench.tight_baseline import TightBaselineFinder, fit_yuv_thresholds, joint_marker
from robotlib.bench.vision import render_bench_frames, run_pipeline, run_vision_bench
from robotlib.commands.bench import vision_summary
from robotlib.models import load_colour_table
from robotlib.pipeline.marker_step import MarkerRules
from vision.blobs import component_blobs
from vision.markers import (
    AMBIGUOUS,
    JOINTS,
    MARKER_COLOURS,
    MISSING,
    OK,
    find_markers,
    marker_colour_index,
)


@pytest.fixture(scope="module")
def table():
    return load_colour_table()


@pytest.fixture(scope="module")
def frames(table):
    """Test frames: the first 16 of the horizontal line (10 registering); training frames for
    the baseline's thresholds: 6 of the vertical line, from another seed."""
    test = render_bench_frames(table, seed=0, quiet=True, figures=("hline",), max_frames=16)
    train = render_bench_frames(table, seed=7, quiet=True, figures=("vline",), max_frames=6)
    return test, train


@pytest.fixture(scope="module")
def result(table, frames):
    test, train = frames
    return run_vision_bench(table, bench=test, train=train, repeats=2, in_loop=False,
                            robustness=False)


def test_every_figure_is_reported(result) -> None:
    ms = result["ms_per_frame"]
    for key in ("pipeline", "pipeline_p95", "cold", "baseline", "baseline_p95", "tracked",
                "full_frame"):
        assert ms[key] > 0, key
    assert ms["pipeline_p95"] >= ms["pipeline"]
    assert 0 < ms["undisturbed"]["pipeline"]["median"] <= ms["pipeline"] * 1.0001
    assert ms["flushed"]["median"] > 0 and set(ms["flushed"]["stages"]) == set(ms["stages"])
    assert set(ms["stages"]) == {"lookup", "blobs", "markers", "stick_figure"}
    assert sum(s["share"] for s in ms["stages"].values()) == pytest.approx(1.0)
    # the stages add up to the frame's time
    assert sum(s["mean"] for s in ms["stages"].values()) == pytest.approx(ms["pipeline_mean"],
                                                                          rel=1e-6)
    assert "in_loop" in ms and ms["in_loop"] is None  # not asked for here
    assert result["ratio"] == pytest.approx(ms["pipeline"] / ms["baseline"])
    assert result["ratio_p95"] == pytest.approx(ms["pipeline_p95"] / ms["baseline_p95"])
    assert result["ratio_old_baseline"] == pytest.approx(ms["pipeline"]
                                                         / ms["old_baseline"]["median"])
    assert ms["old_baseline"]["p95"] >= ms["old_baseline"]["median"] > 0
    assert set(ms["split"]) == {"pipeline", "baseline", "old_baseline"}
    assert all(s["markers"] > 0 and s["stick_figure"] >= 0 for s in ms["split"].values())
    does = result["does"]
    assert "no colour conversion" in does["baseline"] and "np.bincount" in does["baseline"]
    assert "component_blobs" in does["old_baseline"] and "numba" in does["pipeline"]
    for who in (result, result["baseline_accuracy"], result["old_baseline_accuracy"]):
        for name in ("green", "red", "yellow"):
            assert 0 <= who["colour"][name]["precision"] <= 1
            assert 0 <= who["colour"][name]["recall"] <= 1
        assert set(who["blob_centre_error_px"]) >= {"median", "p95"}
    for method in ("thesis", "perspective"):
        assert set(result["stick_error_deg"][method]) >= {"upper", "lower"}
    tr = result["tracking"]
    assert tr["frames"] == result["frames"] == 16
    assert tr["full_frame"]["asked"] == 10 and tr["tracked"] + tr["lost"] == 6
    assert "pipeline median" in vision_summary(result)


def _precision_recall(pred: list[np.ndarray], labels: list[np.ndarray], c: int) -> tuple:
    tp = sum(int(np.sum((p == c) & (lab == c))) for p, lab in zip(pred, labels, strict=True))
    fp = sum(int(np.sum((p == c) & (lab != c))) for p, lab in zip(pred, labels, strict=True))
    fn = sum(int(np.sum((p != c) & (lab == c))) for p, lab in zip(pred, labels, strict=True))
    return tp / (tp + fp), tp / (tp + fn)


def test_pipeline_accuracy_is_that_of_the_same_frames(table, frames, result) -> None:
    test, _ = frames
    pred = [table.classify(f) for f in test.frames]
    for name in ("green", "red", "yellow"):
        p, r = _precision_recall(pred, test.labels, table.class_index(name))
        assert result["colour"][name]["precision"] == pytest.approx(p)
        assert result["colour"][name]["recall"] == pytest.approx(r)
    # blob centres: the whole frame's largest round blob of each colour against the truth
    err = []
    for f, truth in zip(pred, test.truth_centres, strict=True):
        for j, joint in enumerate(JOINTS):
            mask = (f == table.class_index(MARKER_COLOURS[joint])).astype(np.uint8)
            n, _, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
            k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
            err.append(float(np.hypot(*(cents[k] - truth[j]))))
    got = result["blob_centre_error_px"]
    assert got["markers"] == len(err)
    assert got["median"] == pytest.approx(np.median(err), abs=1e-9)
    assert got["p95"] == pytest.approx(np.percentile(err, 95), abs=1e-9)


def _yuv_masks(frames, lo, hi, c) -> list[np.ndarray]:
    """Class ``c`` where a pixel's Y and its pair's U and V are in the box, else 0."""
    out = []
    for f in frames:
        y = f.data[..., 0]
        u = np.repeat(f.data[:, 0::2, 1], 2, axis=1)
        v = np.repeat(f.data[:, 1::2, 1], 2, axis=1)
        inside = np.ones(y.shape, bool)
        for ch, a, b in zip((y, u, v), lo, hi, strict=True):
            inside &= (ch >= a) & (ch <= b)
        out.append(np.where(inside, c, 0))
    return out


def _old_baseline_masks(frames, lo: list[int], hi: list[int], c: int) -> list[np.ndarray]:
    """The first baseline's masks: YUYV -> BGR -> YCrCb, then ``cv2.inRange``."""
    lo_a, hi_a = np.array(lo, np.uint8), np.array(hi, np.uint8)
    masks = []
    for f in frames:
        ycc = cv2.cvtColor(cv2.cvtColor(f.data, cv2.COLOR_YUV2BGR_YUYV), cv2.COLOR_BGR2YCrCb)
        masks.append(np.where(cv2.inRange(ycc, lo_a, hi_a) > 0, c, 0))
    return masks


@pytest.mark.parametrize(("side", "space", "masks_of"), [
    ("baseline_accuracy", "yuv", _yuv_masks),
    ("old_baseline_accuracy", "ycrcb", _old_baseline_masks)])
def test_a_baselines_accuracy_is_that_of_its_thresholds(table, frames, result, side, space,
                                                        masks_of) -> None:
    test, _ = frames
    base = result[side]
    for joint in JOINTS:
        name = MARKER_COLOURS[joint]
        th = base["thresholds"][joint]
        c = table.class_index(name)
        p, r = _precision_recall(masks_of(test.frames, th[f"lo_{space}"], th[f"hi_{space}"], c),
                                 test.labels, c)
        assert base["colour"][name]["precision"] == pytest.approx(p)
        assert base["colour"][name]["recall"] == pytest.approx(r)
    assert base["blob_centre_error_px"]["markers"] > 0
    if side == "baseline_accuracy":
        assert "training frames" in base["fitted_on"]


def test_the_tight_baseline_finds_the_pipelines_markers(table, frames, result) -> None:
    """On the same frames in the same windows, every marker the pipeline finds the tight
    baseline finds too, within 0.5 px (measured: 0.17 px at most here, 0.29 on 60 circle
    frames; the two classify colour differently, so a marker's edge pixels differ), and it is
    as near the truth: its centre error median within 0.05 px of the pipeline's (here 0.099
    against 0.073)."""
    test, train = frames
    tight = TightBaselineFinder(fit_yuv_thresholds(train.frames, train.labels,
                                                   table.class_names),
                                marker_colour_index(table.class_names))
    records, _ = run_pipeline(table, test)
    found = 0
    for rec, frame in zip(records, test.frames, strict=True):
        got = tight.markers(frame.data, rec.windows)
        assert got.joint_status == rec.markers.joint_status
        for joint in JOINTS:
            a, b = rec.markers.marker(joint), got.marker(joint)
            if a is not None and b is not None:
                assert np.hypot(*np.subtract(a.centre_px, b.centre_px)) < 0.5
                found += 1
    assert found == 3 * len(test.frames)
    pipe, base = result["blob_centre_error_px"], result["baseline_accuracy"]["blob_centre_error_px"]
    assert base["markers"] == pipe["markers"]
    assert abs(base["median"] - pipe["median"]) < 0.05


def test_the_tight_baselines_two_mask_paths_agree(table, frames) -> None:
    """The whole frame's masks (one table per plane for all colours) are, pixel for pixel, the
    windows' (two inRange per colour) with the window the whole frame, and both are the YUV
    boxes' (computed here from each pixel's Y and its pair's U and V)."""
    test, train = frames
    thresholds = fit_yuv_thresholds(train.frames, train.labels, table.class_names)
    tight = TightBaselineFinder(thresholds, marker_colour_index(table.class_names))
    h, w = test.frames[0].data.shape[:2]
    for f in test.frames[::5]:
        whole = tight.masks(f.data)
        for k, joint in enumerate(JOINTS):
            lo, hi = thresholds[joint]
            want = _yuv_masks([f], lo.tolist(), hi.tolist(), 1)[0] > 0
            assert want.sum() > 20  # the marker is in the box
            np.testing.assert_array_equal(whole[k] > 0, want)
            np.testing.assert_array_equal(tight.window_mask(f.data, k, (0, 0, w, h)) > 0, want)
            # an odd window: the macropixel before it is read and cut off
            np.testing.assert_array_equal(tight.window_mask(f.data, k, (33, 7, 250, 201)) > 0,
                                          want[7:201, 33:250])


def _component_blob_markers(mask: np.ndarray, x_off: int, y_off: int) -> tuple:
    """The old baseline's way: one Blob per component, then vision.markers.find_markers."""
    rules = MarkerRules()
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8,
                                                           ltype=cv2.CV_32S)
    blobs = component_blobs(labels, stats, n, 1, rules.min_area_px, x_off, y_off)
    m = find_markers(blobs, {j: 1 for j in JOINTS}, rules.min_area_px, rules.min_aspect,
                     rules.ambiguity_ratio)
    return m.shoulder, m.joint_status[0]


def _disc(mask: np.ndarray, u: int, v: int, r: int) -> None:
    cv2.circle(mask, (u, v), r, 255, -1)


@pytest.mark.parametrize("case", ["one disc", "disc and specks", "two alike", "a bar first",
                                  "specks only", "empty", "random"])
def test_vectorised_marker_rules_are_those_of_the_blobs(case: str) -> None:
    """joint_marker (no Blob, no per-blob loop) chooses what component_blobs + find_markers
    choose on the same mask: the same status, the same centre to float rounding."""
    rng = np.random.default_rng(3)
    mask = np.zeros((40, 50), np.uint8)
    if case in ("one disc", "disc and specks", "two alike", "a bar first"):
        _disc(mask, 20, 18, 6)
    if case == "disc and specks":
        mask[2, 2] = mask[35, 45] = mask[36, 45] = 255
    if case == "two alike":
        _disc(mask, 40, 30, 5)  # 81 pixels beside 113: ambiguous
    if case == "a bar first":
        mask[34:38, 2:48] = 255  # the largest, but not round: the disc is the marker
    if case == "specks only":
        mask[5, 5] = mask[9, 9:11] = 255
    if case == "random":
        mask = np.where(rng.random((40, 50)) < 0.3, 255, 0).astype(np.uint8)
    want_marker, want_status = _component_blob_markers(mask, 7, 11)
    got_marker, got_status = joint_marker(mask, 7, 11, MarkerRules())
    assert got_status == want_status
    expected = {"one disc": OK, "disc and specks": OK, "two alike": AMBIGUOUS,
                "a bar first": OK, "specks only": MISSING, "empty": MISSING}
    assert got_status == expected.get(case, got_status)
    if want_marker is None:
        assert got_marker is None
    else:
        assert got_marker.area_px == want_marker.area_px
        assert got_marker.centre_px == pytest.approx(want_marker.centre_px, abs=1e-9)
        if case in ("one disc", "disc and specks", "a bar first"):
            assert got_marker.centre_px == pytest.approx((27.0, 29.0), abs=1e-9)


def test_tracking_robustness_accepts_no_wrong_marker_and_recovers() -> None:
    from robotlib.bench.vision import HIDDEN_FRAMES, tracking_robustness

    r = tracking_robustness(load_colour_table(), seed=0)
    for case in ("noise_10", "elbow_hidden_5"):
        assert r[case]["wrong_markers"] == 0
        assert r[case]["frames"] == r[case]["tracked"] + sum(r[case]["full_frame"].values())
    hid = r["elbow_hidden_5"]
    first, last = hid["hidden"]
    assert last - first + 1 == HIDDEN_FRAMES and hid["elbow_missing_while_hidden"]
    assert hid["lost"] >= HIDDEN_FRAMES  # every hidden frame is counted, none is tracked
    assert last < hid["tracked_again"] <= last + HIDDEN_FRAMES  # tracked again soon after
    assert r["noise_10"]["tracked"] >= 0.8 * (r["noise_10"]["frames"] - r["noise_10"][
        "full_frame"]["asked"])

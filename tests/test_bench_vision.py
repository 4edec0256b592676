"""The vision benchmark (robotlib/bench/vision.py) on a few rendered frames: every figure it
promises is there, and its accuracy numbers are those computed here, independently, on the
same frames. Times are reported, never asserted."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from robotlib.bench.vision import render_bench_frames, run_vision_bench
from robotlib.commands.bench import vision_summary
from robotlib.models import load_colour_table
from vision.markers import JOINTS, MARKER_COLOURS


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
    for who in (result, result["baseline_accuracy"]):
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


def test_baseline_accuracy_is_that_of_its_thresholds(table, frames, result) -> None:
    test, _ = frames
    base = result["baseline_accuracy"]
    for joint in JOINTS:
        name = MARKER_COLOURS[joint]
        th = base["thresholds"][joint]
        lo, hi = np.array(th["lo_ycrcb"], np.uint8), np.array(th["hi_ycrcb"], np.uint8)
        c = table.class_index(name)
        masks = []
        for f in test.frames:
            ycc = cv2.cvtColor(cv2.cvtColor(f.data, cv2.COLOR_YUV2BGR_YUYV),
                               cv2.COLOR_BGR2YCrCb)
            masks.append(np.where(cv2.inRange(ycc, lo, hi) > 0, c, 0))
        p, r = _precision_recall(masks, test.labels, c)
        assert base["colour"][name]["precision"] == pytest.approx(p)
        assert base["colour"][name]["recall"] == pytest.approx(r)
    assert base["blob_centre_error_px"]["markers"] > 0
    assert "training frames" in base["fitted_on"]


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

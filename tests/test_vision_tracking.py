"""Tracked marker windows (vision/tracking.py, vision/lookup.py): the same answer as the whole
frame, on rendered frames with heavy noise, a hidden marker and a distractor; the compiled
lookups and labelling against NumPy and OpenCV; the guard's bound."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotlib.bench.vision import hide_marker
from robotlib.models import load_colour_table
from robotlib.pipeline.marker_step import ASKED, UNTRACKED, MarkerFinder
from vision.blobs import central_moments, ellipse_from_mask
from vision.frame import YUV422Frame
from vision.lookup import (
    COMP_AREA,
    COMP_H,
    COMP_M01,
    COMP_M02,
    COMP_M10,
    COMP_M11,
    COMP_M20,
    COMP_TOUCHES,
    COMP_U0,
    COMP_V0,
    COMP_W,
    COMP_WINDOW,
    chroma_any,
    classify_full,
    find_in_windows,
    label_frame,
)
from vision.markers import AMBIGUOUS, MISSING, OK
from vision.tracking import LOST, OUTSIDE, guard_area_px, guard_step

N_REG = 10


@pytest.fixture(scope="module")
def table():
    return load_colour_table()


@pytest.fixture(scope="module")
def noisy(table):
    """The first 40 frames of the horizontal line (10 registering) with sensor noise 10."""
    from robotlib.bench.vision import render_bench_frames

    return render_bench_frames(table, seed=3, quiet=True, figures=("hline",), max_frames=40,
                               noise_sigma=10.0)


def _numpy_classify(frame: YUV422Frame, lut: np.ndarray, b: int) -> np.ndarray:
    """The colour table's lookup written with NumPy (the expression the compiled one replaced)."""
    h, w = frame.shape
    s = 8 - b
    m = np.uint32((1 << b) - 1)
    word = frame.data.reshape(h, 2 * w).view("<u4")
    chroma = (((word >> np.uint32(8 + s)) & m) << np.uint32(b)) | (word >> np.uint32(24 + s))
    out = np.empty((h, w), dtype=np.uint8)
    out[:, 0::2] = lut.take((((word >> np.uint32(s)) & m) << np.uint32(2 * b)) | chroma)
    out[:, 1::2] = lut.take((((word >> np.uint32(16 + s)) & m) << np.uint32(2 * b)) | chroma)
    return out


def test_compiled_lookup_is_the_numpy_lookup(table) -> None:
    rng = np.random.default_rng(0)
    for shape in ((240, 320), (7, 10), (1, 2)):
        frame = YUV422Frame(rng.integers(0, 256, (*shape, 2), dtype=np.uint8))
        assert np.array_equal(classify_full(frame.data, table.lut, table.bits),
                              _numpy_classify(frame, table.lut, table.bits))
        assert np.array_equal(table.classify(frame), _numpy_classify(frame, table.lut,
                                                                     table.bits))


def test_class_boxes_are_opencvs_bounding_rects(table, noisy) -> None:
    from vision.blobs import find_blobs
    from vision.lookup import classify_full_boxes

    for frame in noisy.frames[:5] + [YUV422Frame(np.zeros((6, 8, 2), np.uint8))]:
        classes, boxes = classify_full_boxes(frame.data, table.lut, table.bits,
                                             len(table.classes))
        assert np.array_equal(classes, table.classify(frame))
        for c in range(len(table.classes)):
            assert tuple(boxes[c]) == cv2.boundingRect((classes == c).view(np.uint8))
        assert find_blobs(classes, 4, [1, 2, 3], boxes) == find_blobs(classes, 4, [1, 2, 3])


def _frame_of_classes(classes: np.ndarray, table) -> YUV422Frame:
    """A frame whose pixel pairs each show one class (both pixels of a pair the same class)."""
    n = 1 << table.bits
    cube = table.lut.reshape(n, n, n)
    data = np.zeros((*classes.shape, 2), dtype=np.uint8)
    scale = 256 // n
    for c in np.unique(classes):
        y, u, v = np.argwhere(cube == c)[0] * scale + scale // 2
        rows, cols = np.nonzero(classes[:, 0::2] == c)
        data[rows, 2 * cols, 0] = data[rows, 2 * cols + 1, 0] = y
        data[rows, 2 * cols, 1] = u
        data[rows, 2 * cols + 1, 1] = v
    return YUV422Frame(data)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), density=st.floats(0.05, 0.6))
def test_window_components_are_opencv_components(seed: int, density: float) -> None:
    """Areas, boxes and moments of the run-based labelling equal cv2's connected components and
    moments on the same window, and the central moments are cv2's to the last bit."""
    table = load_colour_table()
    rng = np.random.default_rng(seed)
    green = table.class_index("green")
    pairs = rng.random((30, 20)) < density
    classes = np.where(np.repeat(pairs, 2, axis=1), green, 0).astype(np.uint8)
    frame = _frame_of_classes(classes, table)
    win = (4, 3, 34, 27)
    comps = np.zeros((512, 12), dtype=np.int64)
    n, _ = find_in_windows(frame.data, table.lut, table.bits, np.array([win]),
                           np.array([green], np.uint8), 0, 0,
                           chroma_any(table.lut, table.bits, np.array([green], np.uint8)),
                           np.zeros((1, 3), np.int64), comps)
    x0, y0, x1, y1 = win
    mask = (classes[y0:y1, x0:x1] == green).astype(np.uint8)
    k, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8,
                                                           ltype=cv2.CV_32S)
    assert n == k - 1
    ours = sorted(tuple(r) for r in comps[:n].tolist())
    theirs = []
    for j in range(1, k):
        u0, v0, w, h, area = (int(s) for s in stats[j])
        m = cv2.moments((labels[v0:v0 + h, u0:u0 + w] == j).astype(np.uint8), True)
        touches = (u0 == 0 or v0 == 0 or u0 + w == x1 - x0 or v0 + h == y1 - y0)
        theirs.append((0, area, u0 + x0, v0 + y0, w, h, int(m["m10"]), int(m["m01"]),
                       int(m["m20"]), int(m["m11"]), int(m["m02"]), int(touches)))
        row = next(r for r in ours if r[COMP_U0] == u0 + x0 and r[COMP_V0] == v0 + y0
                   and r[COMP_AREA] == area)
        mu = central_moments(*(float(row[c]) for c in (COMP_AREA, COMP_M10, COMP_M01,
                                                         COMP_M20, COMP_M11, COMP_M02)))
        assert mu == (m["mu20"], m["mu11"], m["mu02"])
    assert ours == sorted(theirs)
    assert all(r[COMP_WINDOW] == 0 and r[COMP_W] > 0 and r[COMP_H] > 0 for r in ours)
    assert {r[COMP_TOUCHES] for r in ours} <= {0, 1}


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), density=st.floats(0.05, 0.9))
def test_whole_frame_components_are_opencv_components_of_each_class(seed: int,
                                                                    density: float) -> None:
    """One pass over the whole frame labels the three marker colours as cv2 does each colour's
    mask on its own: touching pixels of two colours stay in two components."""
    table = load_colour_table()
    rng = np.random.default_rng(seed)
    colours = np.array([table.class_index(c) for c in ("green", "red", "yellow")], np.uint8)
    pairs = np.where(rng.random((24, 16)) < density, rng.choice(colours, (24, 16)), 0)
    classes = np.repeat(pairs, 2, axis=1).astype(np.uint8)
    frame = _frame_of_classes(classes, table)
    comps = np.zeros((1024, 12), dtype=np.int64)
    n = label_frame(frame.data, table.lut, table.bits, colours, comps)
    theirs = []
    for k, c in enumerate(colours):
        mask = (classes == c).astype(np.uint8)
        m, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8,
                                                               ltype=cv2.CV_32S)
        for j in range(1, m):
            u0, v0, w, h, area = (int(x) for x in stats[j])
            mo = cv2.moments((labels[v0:v0 + h, u0:u0 + w] == j).astype(np.uint8), True)
            theirs.append((k, area, u0, v0, w, h, int(mo["m10"]), int(mo["m01"]),
                           int(mo["m20"]), int(mo["m11"]), int(mo["m02"]), 0))
    assert n == len(theirs)
    assert sorted(tuple(r) for r in comps[:n].tolist()) == sorted(theirs)
    assert label_frame(frame.data, table.lut, table.bits, colours, comps[:n - 1]) == (
        -1 if n else 0)  # no room: said, not truncated


def test_a_whole_frame_gives_the_blobs_of_classify_then_blobs(table, noisy) -> None:
    """`MarkerFinder`'s one-pass whole frame = steps 2 and 3 (class image, then cv2's
    components per colour), to the last bit, also when it has to make room for more
    components than it planned. The order: by colour, then by decreasing area; among blobs of
    one area ours are in the raster order of their first pixel, cv2's in its own (by 2x2
    blocks), which no marker rule looks at (equal largest areas are ambiguous either way)."""
    from blob_oracle import blobs, classify_with_boxes

    finder = MarkerFinder(table, track=False)
    tight = MarkerFinder(table, track=False)
    tight._comps = tight._comps[:1]  # room for one component: it must make more
    for frame in noisy.frames[::4]:
        classes, boxes = classify_with_boxes(frame, table)
        want = blobs(classes, finder.colours, 4, boxes)
        assert len(want) > 3  # noise 10 leaves more blobs than markers
        for got in (finder.find(frame).blobs, tight.find(frame).blobs):
            assert [(b.colour, b.area_px) for b in got] == [(b.colour, b.area_px) for b in want]
            assert set(got) == set(want)
            first_pixel = [(b.colour, -b.area_px, b.bbox_px[1]) for b in got]
            assert first_pixel == sorted(first_pixel)


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 6), cols=st.integers(1, 40),
       density=st.floats(0.3, 1.0))
def test_guard_bound_holds_for_every_low_blob(seed: int, rows: int, cols: int,
                                              density: float) -> None:
    """A blob no more than ``step - 1`` rows high with aspect >= 0.4 has at most
    ``guard_area_px(step)`` pixels: the scan cannot miss a blob that matters."""
    rng = np.random.default_rng(seed)
    mask = (rng.random((rows, cols)) < density).astype(np.uint8)
    if not mask.any():
        return
    ys = np.flatnonzero(mask.any(axis=1))
    height = int(ys[-1] - ys[0] + 1)
    _, _, _, major, minor, area = ellipse_from_mask(mask)
    if minor / major >= 0.4:
        assert area <= guard_area_px(height + 1, 0.4)


def test_guard_step_follows_the_area() -> None:
    assert guard_step(1.0, 0.4) == 1 or guard_area_px(guard_step(1.0, 0.4), 0.4) < 1.0
    for area in (10.0, 60.0, 130.0, 500.0):
        step = guard_step(area, 0.4)
        assert guard_area_px(step, 0.4) < area <= 1.05 * guard_area_px(step + 1, 0.4)


def _run(finder: MarkerFinder, frames: list[YUV422Frame]) -> list:
    return [finder.find(f, full=i < N_REG) for i, f in enumerate(frames)]


def test_tracking_gives_the_whole_frames_markers_under_noise_10(table, noisy) -> None:
    tracked = _run(MarkerFinder(table), noisy.frames)
    whole = _run(MarkerFinder(table, track=False), noisy.frames)
    for i, (a, b) in enumerate(zip(tracked, whole, strict=True)):
        assert a.markers == b.markers, i
        if a.tracked:  # a tracked frame's blobs are the whole frame's, to the last bit
            assert set(a.blobs) <= set(b.blobs) and a.tracked
    n_after = len(noisy.frames) - N_REG
    assert sum(o.tracked for o in tracked) >= 0.8 * n_after


def test_a_marker_hidden_for_five_frames_is_lost_and_found_again(table, noisy) -> None:
    red = table.class_index("red")
    hidden = range(20, 25)
    frames = [hide_marker(f, lab, red) if i in hidden else f
              for i, (f, lab) in enumerate(zip(noisy.frames, noisy.labels, strict=True))]
    finder = MarkerFinder(table)
    tracked = _run(finder, frames)
    whole = _run(MarkerFinder(table, track=False), frames)
    for i, (a, b) in enumerate(zip(tracked, whole, strict=True)):
        assert a.markers == b.markers, i
    for i in hidden:
        assert tracked[i].markers.elbow is None
        assert tracked[i].markers.joint_status[1] == MISSING
        assert not tracked[i].tracked
    assert tracked[20].full_frame == LOST  # the window lost it
    assert {tracked[i].full_frame for i in range(21, 26)} == {UNTRACKED}
    assert all(o.tracked for o in tracked[26:30])  # tracked again from the frame after
    c = finder.counts
    assert c.full_frame[ASKED] == N_REG and c.lost >= 6
    assert c.as_dict()["lost"] == c.lost and c.frames == len(frames)


def test_a_second_marker_outside_the_windows_is_never_missed(table, noisy) -> None:
    """A copy of the wrist's marker far from its window makes the whole frame ambiguous; the
    tracker must say so too (through its guard), never keep its tracked wrist."""
    yellow = table.class_index("yellow")
    frames = list(noisy.frames)
    for i in (30, 31, 32):
        lab = noisy.labels[i]
        mask = cv2.dilate((lab == yellow).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        rows, cols = np.nonzero(mask)
        dy, dx = 40 - rows.min(), 20 - (cols.min() & ~1)  # to the top left, pairs kept whole
        data = frames[i].data.copy()
        c0, c1 = cols.min() & ~1, (cols.max() | 1) + 1
        r0, r1 = rows.min(), rows.max() + 1
        data[r0 + dy:r1 + dy, c0 + dx:c1 + dx] = frames[i].data[r0:r1, c0:c1]
        frames[i] = YUV422Frame(data)
    tracked = _run(MarkerFinder(table), frames)
    whole = _run(MarkerFinder(table, track=False), frames)
    for i, (a, b) in enumerate(zip(tracked, whole, strict=True)):
        assert a.markers == b.markers, i
    assert whole[30].markers.joint_status[2] == AMBIGUOUS
    assert tracked[30].full_frame == OUTSIDE
    assert tracked[29].tracked and tracked[30].markers.wrist is None
    assert all(o.markers.status == OK for o in tracked[33:36])

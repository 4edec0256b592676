"""Markers: the largest plausible blob per joint; missing and ambiguous are reported, gaps
bridged only up to MAX_GAP_FRAMES and flagged."""

from __future__ import annotations

import numpy as np
import pytest

from vision import DEFAULT_CLASSES, BadInput, Blob, Marker, Markers, bridge_gaps, find_markers
from vision.markers import MAX_GAP_FRAMES, marker_colour_index, markers_from_classes

INDEX = marker_colour_index([c.name for c in DEFAULT_CLASSES])


def blob(colour: int, u: float, v: float, area: int, aspect: float = 1.0) -> Blob:
    d = 2 * np.sqrt(area / np.pi)
    return Blob(colour, (u, v), area, 0.0, d / np.sqrt(aspect), d * np.sqrt(aspect), (0, 0, 1, 1))


def test_colour_index_follows_the_thesis() -> None:
    assert INDEX == {"shoulder": 1, "elbow": 2, "wrist": 3}  # green, red, yellow
    with pytest.raises(BadInput, match="'green' of the shoulder"):
        marker_colour_index(["none", "red", "yellow"])


def test_largest_plausible_blob_wins() -> None:
    blobs = [blob(1, 10, 10, 120), blob(1, 50, 50, 20),  # small second green: noise
             blob(2, 30, 12, 100), blob(2, 70, 70, 400, aspect=0.1),  # a red streak: implausible
             blob(3, 60, 15, 90)]
    m = find_markers(blobs, INDEX, min_area_px=10)
    assert m.status == "ok" and m.complete
    assert m.shoulder == Marker((10, 10), 120.0)
    assert m.elbow.centre_px == (30, 12)
    assert m.wrist.area_px == 90.0


def test_missing_and_ambiguous_markers_are_reported_not_guessed() -> None:
    blobs = [blob(1, 10, 10, 120), blob(3, 60, 15, 90), blob(3, 90, 15, 70)]
    m = find_markers(blobs, INDEX, min_area_px=10)
    assert m.elbow is None and m.wrist is None and m.shoulder is not None
    assert m.joint_status == ("ok", "missing", "ambiguous")
    assert m.status == "missing" and not m.complete
    assert m.describe() == "missing: elbow missing, wrist ambiguous"
    m2 = find_markers([blob(1, 1, 1, 50), blob(2, 5, 5, 50), blob(3, 9, 9, 9)], INDEX,
                      min_area_px=10)  # a yellow blob below the minimum area
    assert m2.joint_status == ("ok", "ok", "missing")


def test_markers_from_a_class_image() -> None:
    cls = np.zeros((60, 80), np.uint8)
    cls[10:20, 10:20] = 1
    cls[30:40, 30:40] = 2
    cls[30:38, 60:68] = 3
    cls[50:58, 60:68] = 3  # a second yellow of comparable size
    m = markers_from_classes(cls, INDEX, min_area_px=10)
    assert m.shoulder.centre_px == pytest.approx((14.5, 14.5))
    assert m.joint_status == ("ok", "ok", "ambiguous")
    empty = markers_from_classes(np.zeros((60, 80), np.uint8), INDEX)  # e.g. an all-black frame
    assert empty.joint_status == ("missing",) * 3


def seq(n: int, bad: set[int]) -> list[Markers]:
    out = []
    for t in range(n):
        el = None if t in bad else Marker((100.0 + 2 * t, 50.0 - t), 80.0 + t)
        st = "missing" if t in bad else "ok"
        out.append(Markers(Marker((10.0, 10.0), 100.0), el, Marker((5.0, 5.0), 90.0),
                           ("ok", st, "ok")))
    return out


def test_short_gaps_are_interpolated_and_flagged() -> None:
    frames = seq(10, {3, 4, 5})
    out = bridge_gaps(frames)
    for t in (3, 4, 5):
        assert out[t].elbow.centre_px == pytest.approx((100.0 + 2 * t, 50.0 - t))
        assert out[t].elbow.area_px == pytest.approx(80.0 + t)
        assert out[t].elbow.status == "interpolated"
        assert out[t].joint_status == ("ok", "interpolated", "ok")
        assert out[t].status == "interpolated"
    assert out[2] == frames[2] and out[6] == frames[6]


def test_long_gaps_and_gaps_at_the_ends_stay_missing() -> None:
    frames = seq(12, {2, 3, 4, 5} | {0} | {11})
    assert MAX_GAP_FRAMES == 3
    out = bridge_gaps(frames)
    assert all(out[t].elbow is None for t in (0, 2, 3, 4, 5, 11))
    assert out == frames
    assert bridge_gaps(frames, max_gap=4)[3].status == "interpolated"
    with pytest.raises(BadInput):
        bridge_gaps(frames, max_gap=-1)


def test_bad_arguments_are_bad_input() -> None:
    with pytest.raises(BadInput, match="no marker colour given for wrist"):
        find_markers([], {"shoulder": 1, "elbow": 2})
    with pytest.raises(BadInput, match="unknown joint"):
        seq(1, set())[0].marker("knee")


def test_touching_marker_discs_are_listed() -> None:
    r = np.sqrt(100 / np.pi)  # radius of a 100 px disc
    near = [blob(1, 50, 50, 100), blob(2, 50 + 2 * r + 0.5, 50, 100), blob(3, 120, 50, 100)]
    m = find_markers(near, INDEX, min_area_px=10)
    assert m.touching == ("shoulder", "elbow") and m.status == "ok"
    apart = [blob(1, 50, 50, 100), blob(2, 50 + 2 * r + 3.0, 50, 100), blob(3, 120, 50, 100)]
    assert find_markers(apart, INDEX, min_area_px=10).touching == ()

"""Markers: the largest plausible blob per joint; missing and ambiguous are reported."""

from __future__ import annotations

import numpy as np
import pytest
from blob_oracle import blobs as find_blobs

from robotlib.common.errors import BadInput
from robotlib.pipeline.marker_step import MarkerRules, markers
from vision import DEFAULT_CLASSES, Blob, Marker, Markers, find_markers
from vision.markers import marker_colour_index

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
    colours = sorted(INDEX.values())
    m = markers(find_blobs(cls, colours, 10), INDEX, MarkerRules(min_area_px=10))
    assert m.shoulder.centre_px == pytest.approx((14.5, 14.5))
    assert m.joint_status == ("ok", "ok", "ambiguous")
    empty = markers(find_blobs(np.zeros((60, 80), np.uint8), colours), INDEX)  # all-black frame
    assert empty.joint_status == ("missing",) * 3


def seq(n: int, bad: set[int]) -> list[Markers]:
    out = []
    for t in range(n):
        el = None if t in bad else Marker((100.0 + 2 * t, 50.0 - t), 80.0 + t)
        st = "missing" if t in bad else "ok"
        out.append(Markers(Marker((10.0, 10.0), 100.0), el, Marker((5.0, 5.0), 90.0),
                           ("ok", st, "ok")))
    return out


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

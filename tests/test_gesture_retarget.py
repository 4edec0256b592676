"""Placing strokes in a region of the robot's board: shape, direction and fit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotlib.common.errors import BadInput
from robotlib.gesture.retarget import Region, place_in_region


@settings(max_examples=50, deadline=None)
@given(w=st.floats(0.01, 2.0), h=st.floats(0.01, 2.0), cu=st.floats(-1, 1), cv=st.floats(-1, 1),
       ru=st.floats(0.05, 0.5), rv=st.floats(0.05, 0.5))
def test_placed_strokes_keep_their_shape_and_fill_the_region(w, h, cu, cv, ru, rv):
    strokes = [np.array([[cu, cv], [cu + w, cv], [cu + w, cv + h]]), np.array([[cu, cv + h]])]
    region = Region(0.1, -0.2, 0.1 + ru, -0.2 + rv)
    margin = 0.01
    p = place_in_region(strokes, region, margin)
    pts = np.concatenate(p.strokes)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    assert np.all(lo >= [region.u0_m + margin - 1e-9, region.v0_m + margin - 1e-9])
    assert np.all(hi <= [region.u1_m - margin + 1e-9, region.v1_m - margin + 1e-9])
    np.testing.assert_allclose((lo + hi) / 2, region.centre_m, atol=1e-9)  # centred
    room = np.array(region.size_m) - 2 * margin
    assert np.isclose(hi - lo, room, rtol=1e-6).any()  # as large as fits
    ratio_in, ratio_out = w / h, (hi - lo)[0] / (hi - lo)[1]
    assert ratio_out == pytest.approx(ratio_in, rel=1e-6)  # aspect ratio kept
    # direction of travel and order kept: the map is a positive scale and a shift
    np.testing.assert_allclose(p.strokes[0], p.scale * (strokes[0] - p.centre_in_m)
                               + p.centre_out_m, atol=1e-9)
    assert p.scale > 0


def test_lines_are_scaled_by_the_dimension_they_have():
    horizontal = place_in_region([[[0, 0], [1, 0]]], Region(0, 0, 0.2, 0.1), 0.0)
    np.testing.assert_allclose(horizontal.strokes[0], [[0, 0.05], [0.2, 0.05]])
    vertical = place_in_region([[[0, 1], [0, 0]]], Region(0, 0, 0.2, 0.1), 0.0)
    np.testing.assert_allclose(vertical.strokes[0], [[0.1, 0.1], [0.1, 0.0]])  # still downwards


@pytest.mark.parametrize("strokes, region, margin, message", [
    ([], Region(0, 0, 1, 1), 0.0, "non-empty"),
    ([[[0, 0], [0, 0]]], Region(0, 0, 1, 1), 0.0, "zero size"),
    ([[[0, 0], [1, np.nan]]], Region(0, 0, 1, 1), 0.0, "finite"),
    ([[[0, 0], [1, 1]]], Region(0, 0, 0.1, 0.1), 0.05, "no room"),
])
def test_bad_placements(strokes, region, margin, message):
    with pytest.raises(BadInput, match=message):
        place_in_region(strokes, region, margin)
    with pytest.raises(BadInput, match="u0 < u1"):
        Region(0.2, 0.0, 0.1, 0.1)

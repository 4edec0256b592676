"""Fuzzy membership functions (thesis §4.5, Fig. 4.8): partition of unity, exact inverse,
defuzzification onto another range is the linear range map, and bad input is refused."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from robotlib.common.errors import BadInput
from robotlib.fuzzy.membership import (
    defuzzify,
    defuzzify_joints,
    fuzzify,
    fuzzify_joints,
    map_range,
    peaks,
)

ERS210 = np.radians([[-117.0, 117.0], [-11.0, 89.0], [-27.0, 147.0]])
ERS7 = np.radians([[-115.0, 130.0], [-10.0, 88.0], [-25.0, 122.0]])

angles = st.floats(min_value=-3.0, max_value=3.0, allow_nan=False)
ranges = st.tuples(st.floats(-3.0, 0.0), st.floats(0.05, 3.0))


@given(angles, ranges)
def test_memberships_are_a_partition_of_unity(a, rng):
    lo, hi = rng
    mu = fuzzify(a, lo, hi)
    assert mu.shape == (5,)
    assert np.all(mu >= 0) and np.all(mu <= 1)
    assert mu.sum() == pytest.approx(1.0)
    assert np.count_nonzero(mu > 1e-12) <= 2  # at most two neighbouring sets


@given(ranges, st.floats(0.0, 1.0))
def test_defuzzify_inverts_fuzzify_inside_the_range(rng, f):
    lo, hi = rng
    a = lo + f * (hi - lo)
    assert defuzzify(fuzzify(a, lo, hi), lo, hi) == pytest.approx(a, abs=1e-9)


def test_sets_peak_at_their_centres_and_saturate_outside():
    lo, hi = ERS210[0]
    c = peaks(lo, hi)
    np.testing.assert_allclose(np.degrees(c), [-117, -58.5, 0, 58.5, 117])
    np.testing.assert_allclose(fuzzify(c, lo, hi), np.eye(5), atol=1e-12)
    np.testing.assert_allclose(fuzzify(hi + 1.0, lo, hi), [0, 0, 0, 0, 1])
    np.testing.assert_allclose(fuzzify(lo - 1.0, lo, hi), [1, 0, 0, 0, 0])
    # half way between two peaks: half of each
    np.testing.assert_allclose(fuzzify(0.5 * (c[1] + c[2]), lo, hi), [0, 0.5, 0.5, 0, 0])


def test_defuzzify_onto_another_range_is_the_linear_map():
    rng = np.random.default_rng(3)
    q = rng.uniform(ERS210[:, 0], ERS210[:, 1], (50, 3))
    via_fuzzy = defuzzify_joints(fuzzify_joints(q, ERS210), ERS7)
    np.testing.assert_allclose(via_fuzzy, map_range(q, ERS210, ERS7), atol=1e-12)
    # the ERS-210's J1 limits map onto the ERS-7's
    np.testing.assert_allclose(map_range(ERS210[:, 0][None], ERS210, ERS7)[0], ERS7[:, 0])


def test_reversed_sets_map_low_onto_high():
    q = np.array([[ERS210[0, 0], ERS210[1, 1], 0.0]])
    mu = fuzzify_joints(q, ERS210)[:, :, ::-1]  # flip every joint's sets
    out = defuzzify_joints(mu, ERS7)
    np.testing.assert_allclose(out, map_range(q, ERS210, ERS7, [True, True, True]), atol=1e-12)
    assert out[0, 0] == pytest.approx(ERS7[0, 1])
    assert out[0, 1] == pytest.approx(ERS7[1, 0])


def test_noisy_network_outputs_are_clipped_before_averaging():
    lo, hi = 0.0, 4.0
    # a negative membership must not pull the angle outside the range
    assert lo <= defuzzify([-0.3, 0.0, 0.0, 0.2, 0.9], lo, hi) <= hi
    assert defuzzify([-0.3, 0.0, 0.0, 0.0, 1.4], lo, hi) == pytest.approx(hi)
    assert defuzzify([0.0] * 5, lo, hi) == pytest.approx(2.0)  # nothing: the middle


@pytest.mark.parametrize("call", [
    lambda: fuzzify(0.0, 1.0, 1.0),
    lambda: fuzzify(0.0, 2.0, 1.0),
    lambda: fuzzify(np.nan, 0.0, 1.0),
    lambda: defuzzify([0.5], 0.0, 1.0),
    lambda: defuzzify([np.inf, 0, 0, 0, 0], 0.0, 1.0),
    lambda: fuzzify_joints(np.zeros((4, 2)), ERS210),
    lambda: defuzzify_joints(np.zeros((4, 3)), ERS210),
    lambda: map_range(np.zeros((2, 3)), ERS210, ERS7[:2]),
])
def test_bad_input_is_refused(call):
    with pytest.raises(BadInput):
        call()

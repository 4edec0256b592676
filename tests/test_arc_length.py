"""The one arc-length resampling (robotlib.arc_length): by count, by step, across pen-up gaps,
with columns carried along."""

import numpy as np
import pytest

from robotlib.arc_length import cumulative_arc_length, resample_by_arc_length
from robotlib.common.errors import BadInput

L_SHAPE = np.array([[0.0, 0.0], [0.3, 0.0], [0.3, 0.1]])  # 0.4 long, a corner at 0.3


def test_by_count_the_points_are_equally_spaced_along_the_path():
    out = resample_by_arc_length(L_SHAPE, 9)
    assert out.shape == (9, 2)
    np.testing.assert_allclose(out[[0, -1]], L_SHAPE[[0, -1]], atol=1e-15)  # ends kept
    s = cumulative_arc_length(out)
    np.testing.assert_allclose(np.diff(s)[:5], 0.05, rtol=1e-12)  # on the first leg
    np.testing.assert_allclose(out[6], [0.3, 0.0], atol=1e-12)  # the corner falls on a point


def test_by_step_no_step_is_longer_than_asked():
    for step in (0.03, 0.1, 0.4, 1.0):
        out = resample_by_arc_length(L_SHAPE, step=step)
        assert len(out) == max(int(np.ceil(0.4 / step)), 1) + 1
        chords = np.linalg.norm(np.diff(out, axis=0), axis=1)
        assert chords.max() <= step + 1e-12
        np.testing.assert_allclose(out[[0, -1]], L_SHAPE[[0, -1]], atol=1e-15)


def test_a_nan_row_is_a_pen_up_gap_of_no_length():
    first, second = np.array([[0.0, 0.0], [0.1, 0.0]]), np.array([[0.5, 0.0], [0.6, 0.0]])
    out = resample_by_arc_length(np.r_[first, [[np.nan, np.nan]], second], 5)
    # the 0.2 of drawing split equally: no point lands in the 0.4 of air between the strokes
    assert not np.any((out[:, 0] > 0.1 + 1e-12) & (out[:, 0] < 0.5 - 1e-12))
    np.testing.assert_allclose(out[:, 0], [0.0, 0.05, 0.1, 0.55, 0.6], atol=1e-12)


def test_further_columns_are_carried_not_measured():
    path = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 5.0]])  # a depth that changes a lot
    out = resample_by_arc_length(path, 3, dims=2)
    np.testing.assert_allclose(out, [[0.0, 0.0, 0.0], [0.5, 0.0, 2.5], [1.0, 0.0, 5.0]])
    np.testing.assert_allclose(cumulative_arc_length(path, dims=2), [0.0, 1.0])
    np.testing.assert_allclose(cumulative_arc_length(path), [0.0, np.hypot(1.0, 5.0)])


def test_steps_left_out_add_no_length():
    s = cumulative_arc_length(L_SHAPE, counted=[False, True])
    np.testing.assert_allclose(s, [0.0, 0.0, 0.1])


def test_a_path_of_no_length_is_its_first_point():
    still = np.array([[0.2, 0.1]] * 4)
    assert resample_by_arc_length(still, 7).tolist() == [[0.2, 0.1]] * 7
    assert resample_by_arc_length(still, step=0.01).tolist() == [[0.2, 0.1]]


@pytest.mark.parametrize("kwargs", [{}, {"n": 5, "step": 0.1}, {"n": 0}, {"step": 0.0},
                                    {"step": float("nan")}])
def test_bad_requests(kwargs):
    with pytest.raises(BadInput, match="resample"):
        resample_by_arc_length(L_SHAPE, **kwargs)


def test_a_path_is_two_dimensional():
    with pytest.raises(BadInput, match=r"\(N, D\)"):
        resample_by_arc_length(np.zeros(5), 3)
    with pytest.raises(BadInput, match=r"\(N, D\)"):
        cumulative_arc_length(np.zeros((2, 2, 2)))

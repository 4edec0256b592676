"""Post-processing of joint sequences (thesis Fig. 4.22): moving average, equally spaced targets."""

from __future__ import annotations

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.pipeline.smooth import moving_average
from robotlib.pipeline.targets import postprocess, target_indices


def _reference_average(j: np.ndarray, window: int) -> np.ndarray:
    """Brute force: the mean of the present frames within ±window//2, NaN where absent."""
    half = window // 2
    out = np.full_like(j, np.nan)
    for i in range(len(j)):
        if np.isnan(j[i]).any():
            continue
        block = j[max(0, i - half): i + half + 1]
        block = block[~np.isnan(block).any(axis=1)]
        out[i] = block.mean(axis=0)
    return out


@pytest.mark.parametrize("window", [1, 3, 5, 7])
def test_moving_average_matches_brute_force_with_gaps(window: int) -> None:
    rng = np.random.default_rng(3)
    j = rng.normal(size=(40, 4))
    j[[0, 7, 8, 9, 25, 39]] = np.nan
    np.testing.assert_allclose(moving_average(j, window), _reference_average(j, window),
                               rtol=0, atol=1e-12, equal_nan=True)


def test_nan_rows_stay_nan_and_are_never_targets() -> None:
    t = np.linspace(0, 1, 30)
    j = np.column_stack([t, 2 * t, -t, t**2])
    j[10:14] = np.nan
    smoothed, targets, idx = postprocess(j, window=5, step=3)
    assert np.isnan(smoothed[10:14]).all()
    assert np.isfinite(smoothed[np.r_[0:10, 14:30]]).all()
    assert not set(idx.tolist()) & set(range(10, 14))
    assert np.isfinite(targets).all()
    np.testing.assert_array_equal(targets, smoothed[idx])


def test_moving_average_keeps_lines_inside_and_reduces_noise() -> None:
    t = np.arange(50.0)
    line = np.column_stack([0.01 * t, -0.02 * t + 1, 0.5 + 0 * t, 0.003 * t])
    sm = moving_average(line, 5)
    # a centred average of a straight line is the line, away from the ends
    np.testing.assert_allclose(sm[2:-2], line[2:-2], atol=1e-12)
    rng = np.random.default_rng(0)
    truth = np.column_stack([np.sin(t / 20 + k) for k in range(4)])
    noisy = truth + rng.normal(0, 0.1, truth.shape)
    err_raw = np.sqrt(np.mean((noisy - truth) ** 2))
    err_sm = np.sqrt(np.mean((moving_average(noisy, 5) - truth) ** 2))
    assert err_sm < 0.6 * err_raw


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_short_sequences(n: int) -> None:
    j = np.arange(4.0 * n).reshape(n, 4)
    smoothed, targets, idx = postprocess(j, window=5, step=5)
    # every frame's window reaches the whole (short) sequence only if n <= 3
    if n <= 3:
        np.testing.assert_allclose(smoothed, np.broadcast_to(j.mean(axis=0), j.shape))
    np.testing.assert_allclose(smoothed, _reference_average(j, 5))
    assert idx[0] == 0 and idx[-1] == n - 1
    np.testing.assert_array_equal(targets, smoothed[idx])


def test_all_missing_gives_no_targets() -> None:
    smoothed, targets, idx = postprocess(np.full((6, 4), np.nan))
    assert np.isnan(smoothed).all()
    assert targets.shape == (0, 4) and idx.shape == (0,)


def test_frame_spacing_every_step_plus_last() -> None:
    j = np.random.default_rng(1).normal(size=(23, 4))
    j[5] = np.nan
    idx = target_indices(j, step=4)
    present = np.flatnonzero(~np.isnan(j[:, 0]))
    pos = np.searchsorted(present, idx)
    assert np.all(np.diff(pos)[:-1] == 4)  # every 4th frame present ...
    assert idx[-1] == 22 and idx[0] == 0  # ... plus the last one
    idx_n = target_indices(j, n_targets=6)
    assert len(idx_n) == 6 and idx_n[0] == 0 and idx_n[-1] == 22


def test_arc_spacing_spreads_targets_by_path_length() -> None:
    # a rest at the start (40 identical frames), then a steady motion of 40 frames
    rest = np.zeros((40, 4))
    move = np.outer(np.linspace(0, 1, 41)[1:], [1.0, 0.5, 0.0, 0.2])
    j = np.vstack([rest, move])
    idx = target_indices(j, n_targets=9, spacing="arc")
    assert np.sum(idx < 40) == 1  # one target during the rest, not half of them
    arc = np.linalg.norm(np.diff(j[idx], axis=0), axis=1)
    np.testing.assert_allclose(arc, arc.mean(), rtol=0.2)
    by_frames = target_indices(j, n_targets=9, spacing="frames")
    assert np.sum(by_frames < 40) >= 4


@pytest.mark.parametrize("bad, kwargs", [
    (np.zeros((5, 4, 1)), {}),
    (np.zeros(5), {}),
    (np.array([[0.0, np.nan, 0.0, 0.0]] * 3), {}),
    (np.array([[0.0, np.inf, 0.0, 0.0]] * 3), {}),
    (np.zeros((5, 4)), {"window": 4}),
    (np.zeros((5, 4)), {"window": 0}),
    (np.zeros((5, 4)), {"step": 0}),
    (np.zeros((5, 4)), {"spacing": "time"}),
    (np.zeros((5, 4)), {"spacing": "arc"}),
])
def test_bad_input(bad: np.ndarray, kwargs: dict) -> None:
    with pytest.raises(BadInput):
        postprocess(bad, **kwargs)

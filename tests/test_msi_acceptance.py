"""Issue 8's acceptance runs: 100 trials of each search at the default noise."""

from __future__ import annotations

import numpy as np
import pytest

from robotlib.msi.experiment import MsiConfig, run_trials, summarise


@pytest.mark.slow
def test_exhaustive_search_100_trials():
    cfg = MsiConfig(search="exhaustive", n_targets=5)
    m = summarise(run_trials(cfg, 100, seed=0), cfg, 0)
    assert m["accuracy"] >= 0.95
    assert m["fraction_observed_when_correct"]["median"] < 0.5


@pytest.mark.slow
def test_sgd_search_100_trials():
    cfg = MsiConfig(search="sgd", n_targets=5)
    results = run_trials(cfg, 100, seed=0)
    errors = np.array([r.final_error_m for r in results]) / cfg.board_width_m
    assert np.mean(errors <= 0.10) >= 0.90
    assert summarise(results, cfg, 0)["accuracy"] == np.mean(errors <= 0.10)

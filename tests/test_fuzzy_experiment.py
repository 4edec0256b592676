"""The fuzzy imitation end to end (thesis §4.5, Fig. 4.11) and the `robotlib fuzzy` command.

The full 400-step experiments are marked slow. Accuracy is always measured against the actor's
true joints (mapped onto the imitator's ranges), never against the imitator's own estimate.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from robotlib.cli import main
from robotlib.common.errors import BadInput
from robotlib.fuzzy.experiment import FuzzyConfig, run_fuzzy
from robotlib.fuzzy.membership import map_range


def test_short_run_scores_against_the_actors_true_joints():
    """A short run (oracle perception, few steps): the score is computed against the actor's
    true motion mapped onto the imitator's range, and the imitator really moved."""
    cfg = FuzzyConfig(actor="ers7", imitator="ers210", seed=3, n_train=160, n_test=30,
                      perception="oracle", n_iterations=100)
    r = run_fuzzy(cfg)
    sc = r.scene
    expected = map_range(r.actor_q_rad[:, :3], sc.actor_limits_rad, sc.imitator_limits_rad)
    np.testing.assert_allclose(r.expected_q_rad, expected)
    span = np.diff(sc.imitator_limits_rad, axis=1)[:, 0]
    rms = np.sqrt(np.mean((r.measured_q_rad - expected) ** 2, axis=0)) / span
    np.testing.assert_allclose([r.metrics["rms_fraction"][k] for k in ("J1", "J2", "J3")], rms,
                               atol=1e-4)
    # far better than standing still in the middle of the range
    still = np.sqrt(np.mean((expected - expected.mean(axis=0)) ** 2, axis=0)) / span
    assert np.all(rms < still), (rms, still)
    assert np.ptp(r.measured_q_rad, axis=0).min() > 0.3  # the imitator's leg moved (rad)
    assert len(r.curves.iterations) == 4


def test_bad_config_is_refused():
    with pytest.raises(BadInput):
        run_fuzzy(FuzzyConfig(n_train=10))
    with pytest.raises(BadInput):
        run_fuzzy(FuzzyConfig(perception="psychic"))


@pytest.mark.parametrize("argv", [
    ["fuzzy", "--actor", "ers7", "--imitator", "ers210", "--nao-elbow-yaw", "free"],
    ["fuzzy", "--actor", "ers7", "--imitator", "ers210", "--train-steps", "20"],
    ["fuzzy", "--actor", "ers7", "--imitator", "ers210", "--smooth", "4"],  # not centred
])
def test_command_rejects_bad_input_with_exit_2(argv, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.strip()


def test_command_rejects_a_file_as_output_directory(tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("x")
    assert main(["fuzzy", "--actor", "ers7", "--imitator", "ers210", "--out", str(f)]) == 2


@pytest.mark.slow
@pytest.mark.parametrize("actor,imitator", [("ers210", "ers210"), ("ers210", "ers7"),
                                            ("ers7", "ers210")])
def test_aibo_to_aibo_tracks_within_a_tenth_of_the_range(actor, imitator, tmp_path):
    out = tmp_path / f"{actor}_{imitator}"
    assert main(["fuzzy", "--actor", actor, "--imitator", imitator, "--seed", "0",
                 "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert set(m["rms_fraction"]) == {"J1", "J2", "J3"}
    assert all(v <= 0.10 for v in m["rms_fraction"].values()), m["rms_fraction"]
    assert (out / "fuzzy.png").stat().st_size > 10_000
    assert (out / "learning_curves.png").stat().st_size > 10_000


@pytest.mark.slow
def test_breaking_the_one_to_one_mapping_makes_the_nao_imitation_worse(tmp_path):
    res = {}
    for yaw in ("fixed", "free"):
        out = tmp_path / yaw
        assert main(["fuzzy", "--actor", "nao", "--imitator", "ers210", "--seed", "0",
                     "--nao-elbow-yaw", yaw, "--out", str(out)]) == 0
        res[yaw] = json.loads((out / "metrics.json").read_text())
    fixed, free = (np.mean(list(res[k]["rms_fraction"].values())) for k in ("fixed", "free"))
    assert free > fixed

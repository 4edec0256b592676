"""Membership networks and the blob features they learn from (thesis §4.5.1)."""

from __future__ import annotations

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.fuzzy.learning import MembershipNetworks, block_split
from robotlib.fuzzy.membership import defuzzify_joints, fuzzify_joints
from robotlib.fuzzy.perception import fill_missing, marker_features, select_inputs


def test_block_split_holds_out_whole_blocks():
    tr, va = block_split(400, 0.25, 20)
    assert len(np.intersect1d(tr, va)) == 0
    assert len(tr) + len(va) == 400
    assert len(va) == 100
    # held-out steps come in runs of 20: no validation step has a training neighbour inside
    assert set(np.unique(va // 20) % 4) == {3}
    with pytest.raises(BadInput):
        block_split(30, 0.25, 20)
    with pytest.raises(BadInput):  # no fourth block: nothing to validate on
        block_split(60, 0.25, 20)


def test_networks_learn_memberships_of_a_hidden_angle():
    """A planar two-link arm seen from above: features are the noisy elbow and wrist points;
    the networks must recover the joint angles (ground truth) on fresh poses."""
    rng = np.random.default_rng(7)
    lim = np.array([[-1.5, 1.5], [0.0, 2.0]])

    def observe(q):
        e = np.c_[np.cos(q[:, 0]), np.sin(q[:, 0])]
        w = e + 0.8 * np.c_[np.cos(q[:, 0] + q[:, 1]), np.sin(q[:, 0] + q[:, 1])]
        return np.c_[e, w] + rng.normal(0, 0.005, (len(q), 4))

    q_train = rng.uniform(lim[:, 0], lim[:, 1], (160, 2))
    q_test = rng.uniform(lim[:, 0], lim[:, 1], (100, 2))
    nets = MembershipNetworks(hidden_units=8, n_iterations=150, chunk_iterations=25, seed=1)
    nets.fit(observe(q_train), fuzzify_joints(q_train, lim))
    assert len(nets.nets_) == 10  # one per membership function: 2 joints x 5 sets
    q_hat = defuzzify_joints(nets.predict(observe(q_test)), lim)
    rms_fraction = np.sqrt(np.mean((q_hat - q_test) ** 2, axis=0)) / np.diff(lim, axis=1)[:, 0]
    assert np.all(rms_fraction < 0.08), rms_fraction  # a constant guess: 0.29
    c = nets.curves_
    assert c.train_mse.shape == c.validation_mse.shape == (2, 5, 6)
    assert np.all(c.train_mse[..., -1] < c.train_mse[..., 0])  # training reduces the error


def test_networks_are_seeded_and_check_their_input():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(100, 3))
    mu = fuzzify_joints(np.tanh(x[:, :1]), np.array([[-1.0, 1.0]]))
    with pytest.raises(BadInput):
        MembershipNetworks().predict(x)
    a = MembershipNetworks(n_iterations=20, chunk_iterations=10, seed=4).fit(x, mu)
    b = MembershipNetworks(n_iterations=20, chunk_iterations=10, seed=4).fit(x, mu)
    np.testing.assert_array_equal(a.predict(x), b.predict(x))
    with pytest.raises(BadInput):
        a.predict(x[:, :2])
    with pytest.raises(BadInput):
        a.fit(x, mu[:10])
    with pytest.raises(BadInput):
        a.predict(np.full((2, 3), np.nan))


def _disc(img, cu, cv, r, value):
    v, u = np.mgrid[: img.shape[0], : img.shape[1]]
    img[(u - cu) ** 2 + (v - cv) ** 2 <= r * r] = value


def test_marker_features_measure_the_largest_blob_of_each_colour():
    img = np.zeros((100, 200), dtype=np.uint8)
    _disc(img, 50, 30, 6, 1)  # green
    _disc(img, 150, 70, 3, 1)  # a smaller green blob: ignored
    img[60:64, 100:140] = 2  # a red bar, 40 x 4 px, horizontal
    f = marker_features(img, (1, 2, 3)).reshape(3, 6)
    assert f[0, 0] == 1 and f[0, 1] == pytest.approx(50 / 200, abs=1e-3)
    assert f[0, 2] == pytest.approx(30 / 100, abs=1e-3)
    assert f[0, 3] == pytest.approx(np.sqrt(np.pi * 36) / 200, rel=0.05)
    assert abs(f[0, 4]) < 0.1  # a disc: no orientation
    assert f[1, 4] > 0.8 and abs(f[1, 5]) < 1e-6  # horizontal bar: cos 2θ = 1
    assert f[2, 0] == 0 and np.all(np.isnan(f[2, 1:]))  # no yellow blob


def test_missing_markers_keep_their_last_seen_values():
    x = np.array([[np.nan, 1.0], [2.0, np.nan], [np.nan, np.nan]])
    np.testing.assert_array_equal(fill_missing(x), [[0.0, 1.0], [2.0, 1.0], [2.0, 1.0]])
    f = np.arange(18.0)[None]
    np.testing.assert_array_equal(select_inputs(f, "centre-area"),
                                  [[0, 1, 2, 3, 6, 7, 8, 9, 12, 13, 14, 15]])
    with pytest.raises(BadInput):
        select_inputs(f, "colour")

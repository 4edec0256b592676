"""The learned inverse models: MLP Jacobian, LM, the hierarchy, singular rule, files, accuracy.

Ground truth is the forward model (`Arm.stick`) and the closed-form inverse. Fast tests use
small nets; the full default training is behind ``@pytest.mark.slow``.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from robotlib.common.errors import BadInput
from robotlib.inverse import nets_file
from robotlib.inverse.closed_form import ClosedFormInverse
from robotlib.inverse.evaluation import (
    compare_inverse_models,
    evaluate,
    evaluate_figures,
    held_out_configurations,
)
from robotlib.inverse.features import (
    shoulder_singular_deg,
    yaw_axis_from_figure,
    yaw_axis_from_joints,
)
from robotlib.inverse.learning_plots import plot_learning_curves
from robotlib.inverse.lm import levenberg_marquardt
from robotlib.inverse.mlp import TanhMLP, forward, init_params, jacobian
from robotlib.inverse.nets import NET_NAMES, InverseModels, train_inverse_models
from robotlib.inverse.training_data import make_training_data
from robotlib.inverse.workspace import default_workspace
from robotlib.motion.figures import FigureSpec, make_figure
from robotlib.robots import load_robot
from vision.stick_figure import direction_to_rq, stick_error_deg

SMALL = dict(hidden=(8, 8, 8), n_elbow_samples=300, max_iter=15, patience=5)


@pytest.fixture(scope="module")
def small() -> InverseModels:
    return InverseModels(seed=3, **SMALL).fit()


# --- the MLP and LM --------------------------------------------------------------------------

def test_analytic_jacobian_matches_finite_differences() -> None:
    rng = np.random.default_rng(0)
    n_in, n_hidden, n_out = 3, 5, 2
    theta = init_params(n_in, n_hidden, n_out, rng) + rng.normal(0, 0.3, 5 * 3 + 5 + 2 * 5 + 2)
    x = rng.normal(size=(7, n_in))
    y, jac = jacobian(theta, x, n_hidden, n_out)
    np.testing.assert_allclose(y, forward(theta, x, n_hidden, n_out), atol=1e-14)
    eps = 1e-6
    numeric = np.empty_like(jac)
    for k in range(theta.size):
        e = np.zeros_like(theta)
        e[k] = eps
        numeric[:, k] = (forward(theta + e, x, n_hidden, n_out)
                         - forward(theta - e, x, n_hidden, n_out)).ravel() / (2 * eps)
    np.testing.assert_allclose(jac, numeric, atol=1e-8)


def test_lm_agrees_with_scipy_lm() -> None:
    rng = np.random.default_rng(1)
    x = np.linspace(0, 2, 40)
    y = 1.5 * np.exp(-1.2 * x) + 0.3 + rng.normal(0, 0.01, x.size)

    def res(t: np.ndarray) -> np.ndarray:
        return t[0] * np.exp(t[1] * x) + t[2] - y

    def fun(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        e = np.exp(t[1] * x)
        return res(t), np.column_stack([e, t[0] * x * e, np.ones_like(x)])

    ours = levenberg_marquardt(fun, np.array([1.0, -0.5, 0.0]), residual=res, max_iter=100,
                               tol_rms=0.0)
    ref = least_squares(res, np.array([1.0, -0.5, 0.0]), method="lm", xtol=1e-14, ftol=1e-14)
    np.testing.assert_allclose(ours.theta, ref.x, rtol=1e-6)
    assert np.all(np.diff(ours.train_rms) <= 1e-15)  # LM only accepts improving steps


def test_lm_early_stopping_keeps_the_best_validation_weights() -> None:
    rng = np.random.default_rng(2)
    x = rng.uniform(-1, 1, (30, 1))
    y = np.sin(3 * x) + rng.normal(0, 0.3, x.shape)  # noisy: a big net overfits
    xv = rng.uniform(-1, 1, (30, 1))
    yv = np.sin(3 * xv)
    net = TanhMLP(n_hidden=25, max_iter=200, patience=8, seed=0).fit(x, y, xv, yv)
    assert net.stop_reason_ == "validation"
    assert net.val_rms_[net.best_iter_] == net.val_rms_.min()
    kept = np.sqrt(np.mean((net.predict(xv) - yv) ** 2))
    np.testing.assert_allclose(kept, net.val_rms_.min(), rtol=1e-9)
    assert len(net.val_rms_) == net.best_iter_ + 8 + 1


def test_tanh_mlp_fits_a_smooth_function_and_is_reproducible() -> None:
    rng = np.random.default_rng(4)
    x = rng.uniform(-2, 2, (200, 2))
    y = np.column_stack([np.sin(x[:, 0]) * np.cos(x[:, 1]), x[:, 0] * x[:, 1] / 4])
    xt = rng.uniform(-2, 2, (200, 2))
    yt = np.column_stack([np.sin(xt[:, 0]) * np.cos(xt[:, 1]), xt[:, 0] * xt[:, 1] / 4])
    a = TanhMLP(n_hidden=10, max_iter=60, seed=7).fit(x, y)
    b = TanhMLP(n_hidden=10, max_iter=60, seed=7).fit(x, y)
    c = TanhMLP(n_hidden=10, max_iter=60, seed=8).fit(x, y)
    np.testing.assert_array_equal(a.theta_, b.theta_)
    assert not np.array_equal(a.theta_, c.theta_)
    assert np.sqrt(np.mean((a.predict(xt) - yt) ** 2)) < 0.02


def test_tanh_mlp_checks_inputs() -> None:
    with pytest.raises(RuntimeError, match="not fitted"):
        TanhMLP().predict(np.zeros((2, 3)))
    net = TanhMLP(n_hidden=3, max_iter=2).fit(np.random.default_rng(0).normal(size=(10, 3)),
                                             np.zeros(10))
    with pytest.raises(BadInput):
        net.predict(np.zeros((2, 4)))
    with pytest.raises(BadInput):
        net.predict(np.full((2, 3), np.nan))
    with pytest.raises(BadInput):
        TanhMLP().fit(np.zeros((3, 2)), np.zeros(4))


# --- data and workspace ------------------------------------------------------------------------

@pytest.mark.parametrize("robot", ["nao", "nao-v5"])
def test_grid_is_21_by_29_at_3_degrees_inside_the_limits(robot: str) -> None:
    arm = load_robot(robot).arm("right")
    ws = default_workspace(arm)
    g = np.degrees(ws.grid_rad())
    assert len(np.unique(g[:, 0].round(9))) == 21 and len(np.unique(g[:, 1].round(9))) == 29
    assert np.allclose(np.diff(np.unique(g[:, 0].round(9))), 3.0)
    assert np.allclose(np.diff(np.unique(g[:, 1].round(9))), 3.0)
    lim = np.degrees(arm.limits)
    assert (g >= lim[:2, 0]).all() and (g <= lim[:2, 1]).all()


def test_workspace_covers_the_default_figures() -> None:
    """The closed form's joints for the demonstrator's default figures lie in the workspace."""
    arm = load_robot("nao").arm("right")
    ws = default_workspace(arm)
    cf = ClosedFormInverse(arm)
    for kind in ("hline", "vline", "circle"):
        m = make_figure(FigureSpec(kind))
        stick = np.concatenate([direction_to_rq(m.upper), direction_to_rq(m.lower)], axis=1)
        q = np.degrees(cf.solve(stick).q)
        assert ws.pitch_deg[0] <= q[:, 0].min() and q[:, 0].max() <= ws.pitch_deg[1], kind
        assert ws.roll_deg[0] <= q[:, 1].min() and q[:, 1].max() <= ws.roll_deg[1], kind
        assert ws.yaw_deg[0] <= q[:, 2].min() and q[:, 2].max() <= ws.yaw_deg[1], kind
        assert ws.elbow_roll_deg[0] <= q[:, 3].min(), kind


def test_training_data_exclude_singular_configurations() -> None:
    arm = load_robot("nao").arm("right")
    ws = default_workspace(arm)
    data = make_training_data(arm, ws, n_elbow=500, singular_margin_deg=5.0,
                              rng=np.random.default_rng(0))
    assert data.excluded_singular > 0  # roll -88° is 2° from the pitch axis: dropped at 5°
    for q in (data.shoulder_train_q, data.shoulder_val_q, data.elbow_train_q, data.elbow_val_q):
        p = arm.points(q)
        upper = p["elbow"] - p["shoulder"]
        lower = p["wrist"] - p["elbow"]
        assert shoulder_singular_deg(arm, upper).min() >= 5.0 - 1e-6
        cos = np.sum(lower * yaw_axis_from_joints(arm, q[:, :2]), axis=1) / np.linalg.norm(
            lower, axis=1)
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))).min() >= 5.0 - 1e-6
    assert len(data.shoulder_train_q) < 609


@pytest.mark.parametrize("robot", ["nao", "nao-v5"])
def test_yaw_axis_from_figure_matches_forward_model(robot: str) -> None:
    arm = load_robot(robot).arm("right")
    q = default_workspace(arm).sample_rad(50, np.random.default_rng(5))
    p = arm.points(q)
    upper = p["elbow"] - p["shoulder"]
    upper /= np.linalg.norm(upper, axis=1, keepdims=True)
    delta = ClosedFormInverse(arm).delta
    np.testing.assert_allclose(yaw_axis_from_figure(upper, q[:, 0], delta),
                               yaw_axis_from_joints(arm, q[:, :2]), atol=1e-9)


# --- the hierarchy -----------------------------------------------------------------------------

def test_same_seed_same_weights() -> None:
    a = InverseModels(seed=11, **SMALL).fit()
    b = InverseModels(seed=11, **SMALL).fit()
    c = InverseModels(seed=12, **SMALL).fit()
    for name in NET_NAMES:
        np.testing.assert_array_equal(a.nets_[name].theta_, b.nets_[name].theta_)
        assert not np.array_equal(a.nets_[name].theta_, c.nets_[name].theta_)


def test_predict_shapes_limits_and_missing_frames(small: InverseModels) -> None:
    arm = load_robot("nao").arm("right")
    q = default_workspace(arm).sample_rad(6, np.random.default_rng(8))
    stick = arm.stick(q)
    out = small.predict(stick)
    assert out.shape == (6, 4)
    lim = arm.limits
    assert (out >= lim[:, 0]).all() and (out <= lim[:, 1]).all()
    assert small.predict(stick[0]).shape == (1, 4)
    gappy = stick.copy()
    gappy[2] = np.nan
    out_gap = small.predict(gappy)
    assert np.isnan(out_gap[2]).all()
    np.testing.assert_allclose(out_gap[[0, 1, 3, 4, 5]], out[[0, 1, 3, 4, 5]], atol=1e-12)
    with pytest.raises(BadInput, match="partly NaN"):
        small.predict(np.array([[0.1, np.nan, 0.2, 0.3]]))
    with pytest.raises(BadInput):
        small.predict(np.zeros((3, 3)))
    with pytest.raises(BadInput):
        small.predict(np.array([[0.1, np.inf, 0.2, 0.3]]))
    with pytest.raises(RuntimeError, match="not trained"):
        InverseModels().predict(stick)


def test_shoulder_singular_frame_keeps_pitch_and_is_perturbed_1_degree(small: InverseModels
                                                                       ) -> None:
    arm = load_robot("nao").arm("right")
    q0 = np.radians([30.0, -60.0, 60.0, 50.0])
    normal = arm.stick(q0)
    singular = np.array([0.0, 0.0, np.radians(60.0), np.radians(20.0)])  # upper arm along -y
    sticks = np.vstack([normal, singular])
    pred = small.predict_details(sticks)
    assert not pred.shoulder_singular[0] and pred.shoulder_singular[1]
    assert pred.q[1, 0] == pred.q[0, 0]  # pitch undefined: the previous frame's
    np.testing.assert_allclose(np.degrees(pred.q[1, 1]), -89.0, atol=1e-9)
    upper_err = stick_error_deg(arm.stick(pred.q[1]), singular)[0]
    np.testing.assert_allclose(upper_err, 1.0, atol=1e-6)  # exactly 1° off the pitch axis
    # with no previous frame the rule has nothing to hold; with `previous` it does
    assert not small.predict_details(singular).shoulder_singular[0]
    held = small.predict_details(singular, previous=q0)
    assert held.shoulder_singular[0] and held.q[0, 0] == q0[0]


def test_elbow_singular_frame_keeps_yaw_and_is_perturbed_1_degree(small: InverseModels) -> None:
    arm = load_robot("nao").arm("right")
    bent = arm.stick(np.radians([30.0, -60.0, 40.0, 50.0]))
    straight = arm.stick(np.radians([30.0, -60.0, 10.0, 0.0]))  # forearm along the upper arm
    pred = small.predict_details(np.vstack([bent, straight]))
    assert not pred.elbow_singular[0] and pred.elbow_singular[1]
    assert not pred.shoulder_singular.any()
    assert pred.q[1, 2] == pred.q[0, 2]
    np.testing.assert_allclose(np.degrees(pred.q[1, 3]), 1.0, atol=1e-9)


# --- files -----------------------------------------------------------------------------------

def test_save_load_round_trip_without_pickle(small: InverseModels, tmp_path: Path) -> None:
    path = nets_file.save(small, tmp_path / "m.npz")
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(z["metadata_json"].tobytes().decode())
    assert meta["robot"] == "nao-v32" and meta["format_version"] == 1
    assert meta["hyperparameters"]["seed"] == 3 and "encoding" in meta
    loaded = nets_file.load(path, robot="nao", arm="right")
    arm = load_robot("nao").arm("right")
    stick = arm.stick(default_workspace(arm).sample_rad(20, np.random.default_rng(9)))
    np.testing.assert_array_equal(loaded.predict(stick), small.predict(stick))
    for name in NET_NAMES:
        np.testing.assert_array_equal(loaded.learning_curves[name][1],
                                      small.learning_curves[name][1])


def _rewrite(src: Path, dst: Path, edit) -> Path:
    with np.load(src, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    edit(arrays)
    np.savez(dst, **arrays)
    return dst


def _set_meta(**changes):
    def edit(arrays: dict) -> None:
        meta = json.loads(arrays["metadata_json"].tobytes().decode())
        meta.update(changes)
        arrays["metadata_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    return edit


def test_bad_files_are_bad_input(small: InverseModels, tmp_path: Path) -> None:
    good = nets_file.save(small, tmp_path / "good.npz")
    data = good.read_bytes()
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(data[: len(data) // 2])
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a model at all")
    cases = {
        truncated: "not a readable",
        garbage: "not a readable",
        tmp_path / "missing.npz": "no such",
        _rewrite(good, tmp_path / "v99.npz", _set_meta(format_version=99)): "version 99",
        _rewrite(good, tmp_path / "fmt.npz", _set_meta(format="other")): "not an inverse",
        _rewrite(good, tmp_path / "nometa.npz",
                 lambda a: a.pop("metadata_json")): "no metadata",
        _rewrite(good, tmp_path / "short.npz",
                 lambda a: a.update({"shoulder.theta": a["shoulder.theta"][:-1]})): "do not fit",
        _rewrite(good, tmp_path / "nan.npz",
                 lambda a: a.update({"elbow_yaw.theta": a["elbow_yaw.theta"] * np.nan})):
            "not finite",
    }
    for path, message in cases.items():
        with pytest.raises(BadInput, match=message):
            nets_file.load(path)
    with pytest.raises(BadInput, match="not nao-v5"):
        nets_file.load(good, robot="nao-v5")
    with pytest.raises(BadInput, match="left"):
        nets_file.load(good, arm="left")
    # an object array inside would need pickle: refused, not executed
    with zipfile.ZipFile(tmp_path / "obj.npz", "w") as zf:
        buf = tmp_path / "o.npy"
        np.save(buf, np.array([{"a": 1}], dtype=object), allow_pickle=True)
        zf.write(buf, "metadata_json.npy")
    with pytest.raises(BadInput):
        nets_file.load(tmp_path / "obj.npz")


def test_learning_curve_plot(small: InverseModels, tmp_path: Path) -> None:
    out = plot_learning_curves(small, tmp_path / "curves.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for train, val, best in small.learning_curves.values():
        assert len(train) == len(val) and 0 <= best < len(val)


# --- accuracy against the closed form (the limit) -------------------------------------------

def test_evaluation_numbers_are_the_errors_against_ground_truth(small: InverseModels) -> None:
    result = compare_inverse_models(small, n_test=150, seed=4, sklearn_max_iter=30)
    arm = load_robot("nao").arm("right")
    q_true = held_out_configurations(small, 150, seed=4)
    ws = default_workspace(arm)
    lo = np.radians([ws.pitch_deg[0], ws.roll_deg[0], ws.yaw_deg[0], ws.elbow_roll_deg[0]])
    hi = np.radians([ws.pitch_deg[1], ws.roll_deg[1], ws.yaw_deg[1], ws.elbow_roll_deg[1]])
    assert ((q_true >= lo) & (q_true <= hi)).all()
    data = small.make_data()
    assert not (q_true[:, None, :] == data.elbow_train_q[None, :, :]).all(axis=2).any()
    # recomputed here from the definitions: FK -> nets -> degrees against the true joints
    err = np.degrees(small.predict(arm.stick(q_true)) - q_true)
    rms = result["nets"]["rms_joint_error_vs_truth_deg"]
    np.testing.assert_allclose(rms["all"], np.sqrt(np.mean(err**2)), rtol=1e-12)
    np.testing.assert_allclose(rms["RElbowYaw"], np.sqrt(np.mean(err[:, 2] ** 2)), rtol=1e-12)
    assert result["closed_form"]["rms_joint_error_deg"]["all"] < 1e-9  # the exact inverse
    assert result["closed_form"]["stick_error_deg"]["max"] < 1e-9
    sk = result["mlpregressor"]
    assert sk["train_time_s"] > 0 and np.isfinite(sk["rms_joint_error_deg"]["all"])
    assert result["lm"]["train_time_s"] == small.training_time_s_
    figures = evaluate_figures(small, kinds=("vline",))
    assert figures["vline"]["closed_form_stick_error_deg"]["upper_mean"] < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["nao", "nao-v5"])
def test_default_models_within_1_degree_of_closed_form(robot: str, tmp_path: Path) -> None:
    models = train_inverse_models(robot=robot, seed=0, progress=False, plot_dir=tmp_path)
    assert (tmp_path / "learning_curves.png").is_file()
    result = evaluate(models, n_test=2000)
    assert result["closed_form"]["rms_joint_error_deg"]["all"] < 1e-6
    assert result["nets"]["rms_joint_error_deg"]["all"] <= 1.0
    assert max(result["nets"]["rms_joint_error_deg"].values()) <= 1.0
    assert result["nets"]["stick_error_deg"]["lower_rms"] <= 1.0
    assert models.training_time_s_ < 120

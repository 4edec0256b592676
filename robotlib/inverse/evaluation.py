"""How good the inverse nets are: against the closed form (the accuracy limit) on held-out
configurations of their workspace, beside scikit-learn's MLPRegressor of the same sizes, and on
the demonstrator's default scripted figures (`robotlib bench inverse`).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from robotlib.inverse.closed_form import ClosedFormInverse
from robotlib.inverse.features import elbow_features, shoulder_features
from robotlib.inverse.nets import NET_NAMES, InverseModels
from robotlib.inverse.training_data import non_singular
from robotlib.robots import Arm
from vision.stick_figure import stick_error_deg


def _errors(arm: Arm, q: NDArray, q_ref: NDArray, stick: NDArray) -> dict[str, Any]:
    err = np.degrees(q - q_ref)
    seg = stick_error_deg(arm.stick(q), stick)
    return {
        "rms_joint_error_deg": {
            **{name: float(np.sqrt(np.mean(err[:, k] ** 2)))
               for k, name in enumerate(arm.joint_names)},
            "all": float(np.sqrt(np.mean(err ** 2)))},
        "max_joint_error_deg": float(np.abs(err).max()),
        "stick_error_deg": {
            "upper_rms": float(np.sqrt(np.mean(seg[:, 0] ** 2))),
            "lower_rms": float(np.sqrt(np.mean(seg[:, 1] ** 2))),
            "mean": float(seg.mean()), "max": float(seg.max())},
    }


def held_out_configurations(models: InverseModels, n: int = 2000, seed: int = 12345
                            ) -> NDArray[np.float64]:
    """n random non-singular joint vectors of the workspace, not from the training data."""
    arm = models.arm_model()
    rng = np.random.default_rng([seed, 1])  # a stream apart from any training seed
    q = models.resolved_workspace().sample_rad(2 * n, rng)
    q = q[non_singular(arm, q, models.singular_margin_deg)]
    return q[:n]


def evaluate(models: InverseModels, n_test: int = 2000, seed: int = 12345) -> dict[str, Any]:
    """The nets against the closed form (the accuracy limit) on held-out configurations.

    Returns ``{"nets": {...}, "closed_form": {...}}``, each with the RMS joint error in degrees
    against the true joints (and, for the nets, against the closed form's answer) and the
    stick-figure error of FK(predicted joints) against the target figure.
    """
    arm = models.arm_model()
    q_true = held_out_configurations(models, n_test, seed)
    stick = arm.stick(q_true)
    q_cf = ClosedFormInverse(arm).solve(stick).q
    q_net = models.predict(stick)
    nets = _errors(arm, q_net, q_cf, stick)
    nets["rms_joint_error_vs_truth_deg"] = _errors(arm, q_net, q_true, stick)[
        "rms_joint_error_deg"]
    return {"robot": arm.robot.name, "n_test": len(q_true), "test_seed": seed,
            "nets": nets, "closed_form": _errors(arm, q_cf, q_true, stick)}


def compare_inverse_models(models: InverseModels, n_test: int = 2000, seed: int = 12345,
                           sklearn_max_iter: int = 2000) -> dict[str, Any]:
    """`evaluate`, plus scikit-learn's MLPRegressor of the same sizes on the same data.

    The MLPRegressors (tanh, L-BFGS, no weight decay) see the same standardised inputs and
    outputs and form the same hierarchy. Times are wall-clock seconds on one BLAS thread.
    """
    import warnings

    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPRegressor

    result = evaluate(models, n_test, seed)
    result["lm"] = {"train_time_s": models.training_time_s_,
                    "val_rms_deg": {n: float(v.val_rms_[v.best_iter_])
                                    for n, v in models.nets_.items()}}
    arm = models.arm_model()
    data = models.make_data()
    q_sh, q_el = data.shoulder_train_q, data.elbow_train_q
    train = {"shoulder": (shoulder_features(arm.stick(q_sh)), np.degrees(q_sh[:, :2]))}
    x_el = elbow_features(arm.stick(q_el), q_el[:, :2])
    train["elbow_yaw"] = (x_el, np.degrees(q_el[:, 2:3]))
    train["elbow_roll"] = (x_el, np.degrees(q_el[:, 3:4]))
    sk: dict[str, Any] = {}
    t0 = time.perf_counter()
    with threadpool_limits(limits=1), warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        for k, name in enumerate(NET_NAMES):
            x, y = train[name]
            xm, xs = x.mean(0), x.std(0) + 1e-12
            ym, ys = y.mean(0), float(y.std(0).max())
            reg = MLPRegressor(hidden_layer_sizes=(int(models.hidden[k]),), activation="tanh",
                               solver="lbfgs", alpha=0.0, max_iter=sklearn_max_iter,
                               max_fun=10 * sklearn_max_iter, tol=1e-10,
                               random_state=models.seeds()[k + 1])
            reg.fit((x - xm) / xs, ((y - ym) / ys).squeeze())
            sk[name] = (reg, xm, xs, ym, ys)
    sk_time = time.perf_counter() - t0

    def sk_predict(name: str, x: NDArray) -> NDArray:
        reg, xm, xs, ym, ys = sk[name]
        return reg.predict((x - xm) / xs).reshape(len(x), -1) * ys + ym

    q_true = held_out_configurations(models, n_test, seed)
    stick = arm.stick(q_true)
    sh = np.radians(sk_predict("shoulder", shoulder_features(stick)))
    x = elbow_features(stick, sh)
    q_sk = np.column_stack([sh, np.radians(sk_predict("elbow_yaw", x)),
                            np.radians(sk_predict("elbow_roll", x))])
    q_sk = np.clip(q_sk, arm.limits[:, 0], arm.limits[:, 1])
    q_cf = ClosedFormInverse(arm).solve(stick).q
    result["mlpregressor"] = {"train_time_s": sk_time, "solver": "lbfgs",
                              "iterations": {n: int(sk[n][0].n_iter_) for n in NET_NAMES},
                              **_errors(arm, q_sk, q_cf, stick)}
    return result


def evaluate_figures(models: InverseModels, kinds: tuple[str, ...] = ("hline", "vline", "circle")
                     ) -> dict[str, Any]:
    """The nets and the closed form on the demonstrator's default scripted figures.

    These figures are only partly reachable (the forearm folds further than the elbow roll
    allows), so both are compared with the demonstrated figure: the stick-figure error of FK of
    their joints, and the RMS joint difference of the nets from the closed form.
    """
    from robotlib.motion.figures import FigureSpec, make_figure
    from vision.stick_figure import direction_to_rq

    arm = models.arm_model()
    cf = ClosedFormInverse(arm)
    out: dict[str, Any] = {}
    for kind in kinds:
        m = make_figure(FigureSpec(kind))
        stick = np.concatenate([direction_to_rq(m.upper), direction_to_rq(m.lower)], axis=1)
        res = cf.solve(stick)
        q_net = models.predict(stick)
        seg_net = stick_error_deg(arm.stick(q_net), stick)
        seg_cf = stick_error_deg(arm.stick(res.q), stick)
        out[kind] = {
            "frames": len(stick),
            "reachable_fraction": float(res.reachable.mean()),
            "nets_stick_error_deg": {"upper_mean": float(seg_net[:, 0].mean()),
                                     "lower_mean": float(seg_net[:, 1].mean())},
            "closed_form_stick_error_deg": {"upper_mean": float(seg_cf[:, 0].mean()),
                                            "lower_mean": float(seg_cf[:, 1].mean())},
            "rms_joint_diff_from_closed_form_deg": float(
                np.sqrt(np.mean(np.degrees(q_net - res.q) ** 2))),
        }
    return out

"""Levenberg–Marquardt for nonlinear least squares, with per-iteration logging and early stopping.

Minimises ``0.5 * ||r(θ)||²`` with the damped Gauss–Newton step
``(JᵀJ + μ I) δ = -Jᵀ r``: μ is divided by 10 after a step that lowers the cost and multiplied
by 10 (and the step retried) after one that does not, as in MATLAB's ``trainlm`` that the thesis
used (Hagan and Menhaj, "Training feedforward networks with the Marquardt algorithm", IEEE
Trans. Neural Networks 5(6), 1994; Marquardt, SIAM J. Appl. Math. 11(2), 1963).

Why our own loop and not ``scipy.optimize.least_squares(method="lm")``: MINPACK's ``lm`` offers
no callback, so it can neither log the training and validation error per iteration (the
thesis's Figs. 4.19–4.21) nor stop early on the validation error and keep the best weights.
The loop is short, and tests check it against scipy's on the same problem.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

ResidualJacobian = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]
Residual = Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass(frozen=True)
class LMResult:
    """The outcome of a run: the kept parameters and the error per accepted iteration.

    ``train_rms[k]`` and ``val_rms[k]`` are the residual RMS after k accepted steps
    (``k = 0`` is the initial point); ``val_rms`` is empty without validation data.
    """

    theta: NDArray[np.float64]
    train_rms: NDArray[np.float64]
    val_rms: NDArray[np.float64]
    mu: NDArray[np.float64]  # damping at each accepted iteration
    best_iter: int  # the iteration whose parameters are returned
    stop_reason: str


def levenberg_marquardt(
    fun: ResidualJacobian,
    theta0: NDArray[np.float64],
    *,
    residual: Residual | None = None,
    validation: Residual | None = None,
    max_iter: int = 200,
    patience: int = 10,
    mu0: float = 1e-3,
    mu_max: float = 1e10,
    tol_rms: float = 0.0,
    callback: Callable[[int, float, float], None] | None = None,
) -> LMResult:
    """Run Levenberg–Marquardt from ``theta0``.

    Parameters
    ----------
    fun : θ -> (r, J), the residuals (n,) and their Jacobian (n, p).
    residual : θ -> r, cheaper than ``fun`` for trial steps; defaults to ``fun(θ)[0]``.
    validation : θ -> validation residuals. With it, the run stops when the validation RMS has
        not improved for ``patience`` iterations, and the best-validation parameters are
        returned (early stopping); without it, the last parameters.
    max_iter : accepted iterations at most.
    mu0, mu_max : initial damping; the run stops when μ exceeds ``mu_max``.
    tol_rms : stop when the training RMS falls to this.
    callback : called after each accepted iteration with (iteration, train_rms, val_rms).
    """
    if residual is None:
        def residual(t: NDArray[np.float64]) -> NDArray[np.float64]:
            return fun(t)[0]

    def rms(r: NDArray[np.float64]) -> float:
        return float(np.sqrt(np.mean(r * r)))

    theta = np.array(theta0, dtype=float)
    r, jac = fun(theta)
    train = [rms(r)]
    val = [rms(validation(theta))] if validation is not None else []
    mus = [mu0]
    best_theta, best_iter = theta.copy(), 0
    best_val = val[0] if val else np.inf
    mu = mu0
    stop = "max_iter"
    eye = np.eye(theta.size)
    for it in range(1, max_iter + 1):
        jtj = jac.T @ jac
        g = jac.T @ r
        cost = float(r @ r)
        accepted = False
        while mu <= mu_max:
            try:
                factor = scipy.linalg.cho_factor(jtj + mu * eye, check_finite=False)
                step = -scipy.linalg.cho_solve(factor, g, check_finite=False)
            except np.linalg.LinAlgError:
                mu *= 10.0
                continue
            trial = theta + step
            r_trial = residual(trial)
            if np.all(np.isfinite(r_trial)) and float(r_trial @ r_trial) < cost:
                theta = trial
                mu = max(mu / 10.0, 1e-20)
                accepted = True
                break
            mu *= 10.0
        if not accepted:
            stop = "mu_max"
            break
        r, jac = fun(theta)
        train.append(rms(r))
        mus.append(mu)
        if validation is not None:
            val.append(rms(validation(theta)))
            if val[-1] < best_val:
                best_val, best_theta, best_iter = val[-1], theta.copy(), it
        else:
            best_theta, best_iter = theta.copy(), it
        if callback is not None:
            callback(it, train[-1], val[-1] if val else float("nan"))
        if validation is not None and it - best_iter >= patience:
            stop = "validation"
            break
        if train[-1] <= tol_rms:
            stop = "tol_rms"
            break
    return LMResult(theta=best_theta, train_rms=np.array(train), val_rms=np.array(val),
                    mu=np.array(mus), best_iter=best_iter, stop_reason=stop)

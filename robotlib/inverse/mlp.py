"""A one-hidden-layer tanh network in numpy, with the analytic Jacobian of its outputs.

``y = W2 tanh(W1 x + b1) + b2``, the feed-forward network of the thesis's inverse models
(section 4.6.2, Fig. 4.17). The parameters are one flat vector θ = [W1, b1, W2, b2]
(row-major); `jacobian` gives ∂y/∂θ in closed form, which Levenberg–Marquardt
(`robotlib.inverse.lm`) needs. `TanhMLP` wraps it as a scikit-learn-style regressor: it
standardises inputs per feature and outputs by one shared scale (the outputs of one net share a
unit, so the residual RMS stays proportional to the error in that unit), and trains by LM with
early stopping.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.inverse.lm import levenberg_marquardt


def n_params(n_in: int, n_hidden: int, n_out: int) -> int:
    """Number of weights and biases of the network."""
    return n_hidden * n_in + n_hidden + n_out * n_hidden + n_out


def unpack(theta: NDArray[np.float64], n_in: int, n_hidden: int, n_out: int
           ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Flat θ -> (W1 (h, i), b1 (h,), W2 (o, h), b2 (o,)), views into θ."""
    if theta.shape != (n_params(n_in, n_hidden, n_out),):
        raise ValueError(f"θ has shape {theta.shape}, expected "
                         f"({n_params(n_in, n_hidden, n_out)},)")
    a = n_hidden * n_in
    b = a + n_hidden
    c = b + n_out * n_hidden
    return (theta[:a].reshape(n_hidden, n_in), theta[a:b], theta[b:c].reshape(n_out, n_hidden),
            theta[c:])


def init_params(n_in: int, n_hidden: int, n_out: int, rng: np.random.Generator
                ) -> NDArray[np.float64]:
    """Random initial θ: input weights N(0, 1/n_in), biases U(-1, 1), output weights
    N(0, 1/n_hidden), output biases 0 (for standardised inputs and outputs)."""
    w1 = rng.normal(0.0, 1.0 / np.sqrt(n_in), size=(n_hidden, n_in))
    b1 = rng.uniform(-1.0, 1.0, size=n_hidden)
    w2 = rng.normal(0.0, 1.0 / np.sqrt(n_hidden), size=(n_out, n_hidden))
    return np.concatenate([w1.ravel(), b1, w2.ravel(), np.zeros(n_out)])


def forward(theta: NDArray[np.float64], x: NDArray[np.float64], n_hidden: int, n_out: int
            ) -> NDArray[np.float64]:
    """Network outputs (n, o) for inputs x (n, i)."""
    w1, b1, w2, b2 = unpack(theta, x.shape[1], n_hidden, n_out)
    return np.tanh(x @ w1.T + b1) @ w2.T + b2


def jacobian(theta: NDArray[np.float64], x: NDArray[np.float64], n_hidden: int, n_out: int
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Outputs (n, o) and their Jacobian (n·o, p) w.r.t. θ; row n·o + k is output k of sample n.

    For output k of sample n, with ``h = tanh(W1 x + b1)``,

    - ``∂y_k/∂W2[k, j] = h_j`` and ``∂y_k/∂b2[k] = 1``;
    - ``∂y_k/∂W1[j, i] = W2[k, j] (1 - h_j²) x_i`` and ``∂y_k/∂b1[j] = W2[k, j] (1 - h_j²)``.
    """
    n, n_in = x.shape
    w1, b1, w2, b2 = unpack(theta, n_in, n_hidden, n_out)
    h = np.tanh(x @ w1.T + b1)  # (n, h)
    y = h @ w2.T + b2
    g = w2[None, :, :] * (1.0 - h * h)[:, None, :]  # (n, o, h): ∂y_k/∂(pre-activation j)
    j_w1 = (g[:, :, :, None] * x[:, None, None, :]).reshape(n, n_out, n_hidden * n_in)
    eye = np.eye(n_out)
    j_w2 = (eye[None, :, :, None] * h[:, None, None, :]).reshape(n, n_out, n_out * n_hidden)
    j_b2 = np.broadcast_to(eye, (n, n_out, n_out))
    jac = np.concatenate([j_w1, g, j_w2, j_b2], axis=2)
    return y, jac.reshape(n * n_out, -1)


class TanhMLP:
    """One-hidden-layer tanh regressor trained by Levenberg–Marquardt with early stopping.

    Parameters
    ----------
    n_hidden : hidden neurons.
    max_iter : accepted LM iterations at most.
    patience : stop after this many iterations without a better validation error.
    seed : seeds the initial weights (a `numpy.random.Generator` from it).

    Attributes (after `fit`)
    ------------------------
    theta_, n_in_, n_out_, x_mean_, x_scale_, y_mean_, y_scale_ : the weights and scalers.
    train_rms_, val_rms_ : error per iteration in output units (not standardised).
    best_iter_, stop_reason_ : where training stopped and which iteration was kept.
    """

    def __init__(self, n_hidden: int = 40, max_iter: int = 200, patience: int = 10,
                 seed: int = 0) -> None:
        self.n_hidden = n_hidden
        self.max_iter = max_iter
        self.patience = patience
        self.seed = seed

    @staticmethod
    def _xy(x: ArrayLike, y: ArrayLike | None = None) -> tuple[NDArray, NDArray | None]:
        xa = np.asarray(x, dtype=float)
        if xa.ndim != 2 or len(xa) == 0 or not np.all(np.isfinite(xa)):
            raise BadInput(f"network inputs must be a finite, non-empty (n, features) array, "
                           f"got shape {xa.shape}")
        if y is None:
            return xa, None
        ya = np.asarray(y, dtype=float)
        if ya.ndim == 1:
            ya = ya[:, None]
        if ya.ndim != 2 or len(ya) != len(xa) or not np.all(np.isfinite(ya)):
            raise BadInput(f"network targets must be finite (n, outputs) matching {xa.shape}, "
                           f"got shape {ya.shape}")
        return xa, ya

    def fit(self, x: ArrayLike, y: ArrayLike, x_val: ArrayLike | None = None,
            y_val: ArrayLike | None = None,
            callback: Callable[[int, float, float], None] | None = None) -> TanhMLP:
        """Train on (x, y); with (x_val, y_val), stop early on the validation error."""
        xa, ya = self._xy(x, y)
        assert ya is not None
        self.n_in_, self.n_out_ = xa.shape[1], ya.shape[1]
        self.x_mean_ = xa.mean(axis=0)
        self.x_scale_ = np.where(xa.std(axis=0) > 0, xa.std(axis=0), 1.0)
        self.y_mean_ = ya.mean(axis=0)
        self.y_scale_ = float(ya.std(axis=0).max()) or 1.0
        xn = (xa - self.x_mean_) / self.x_scale_
        yn = ((ya - self.y_mean_) / self.y_scale_).ravel()
        h, o = int(self.n_hidden), self.n_out_

        def fun(t: NDArray) -> tuple[NDArray, NDArray]:
            out, jac = jacobian(t, xn, h, o)
            return out.ravel() - yn, jac

        def res(t: NDArray) -> NDArray:
            return forward(t, xn, h, o).ravel() - yn

        validation = None
        if x_val is not None and y_val is not None:
            xv, yv = self._xy(x_val, y_val)
            assert yv is not None
            if xv.shape[1] != self.n_in_ or yv.shape[1] != self.n_out_:
                raise BadInput("validation data must have the training data's columns")
            xvn = (xv - self.x_mean_) / self.x_scale_
            yvn = ((yv - self.y_mean_) / self.y_scale_).ravel()

            def validation(t: NDArray) -> NDArray:
                return forward(t, xvn, h, o).ravel() - yvn

        cb = None
        if callback is not None:
            def cb(it: int, tr: float, va: float) -> None:
                callback(it, tr * self.y_scale_, va * self.y_scale_)

        theta0 = init_params(self.n_in_, h, o, np.random.default_rng(self.seed))
        result = levenberg_marquardt(fun, theta0, residual=res, validation=validation,
                                     max_iter=int(self.max_iter), patience=int(self.patience),
                                     callback=cb)
        self.theta_ = result.theta
        self.train_rms_ = result.train_rms * self.y_scale_
        self.val_rms_ = result.val_rms * self.y_scale_
        self.best_iter_ = result.best_iter
        self.stop_reason_ = result.stop_reason
        return self

    def predict(self, x: ArrayLike) -> NDArray[np.float64]:
        """Outputs (n, n_out) for inputs (n, n_in)."""
        if not hasattr(self, "theta_"):
            raise RuntimeError("this TanhMLP is not fitted yet: call fit first")
        xa, _ = self._xy(x)
        if xa.shape[1] != self.n_in_:
            raise BadInput(f"the network takes {self.n_in_} inputs, got {xa.shape[1]}")
        xn = (xa - self.x_mean_) / self.x_scale_
        return forward(self.theta_, xn, int(self.n_hidden), self.n_out_) * self.y_scale_ \
            + self.y_mean_

    # --- plain-array form, for saving without pickle -------------------------------------
    def to_arrays(self) -> dict[str, NDArray]:
        return {"theta": self.theta_, "x_mean": self.x_mean_, "x_scale": self.x_scale_,
                "y_mean": self.y_mean_, "y_scale": np.array([self.y_scale_]),
                "train_rms": self.train_rms_, "val_rms": self.val_rms_}

    @classmethod
    def from_arrays(cls, a: dict[str, NDArray], n_hidden: int, n_in: int, n_out: int,
                    best_iter: int, stop_reason: str, **params: int) -> TanhMLP:
        net = cls(n_hidden=n_hidden, **params)
        theta = np.asarray(a["theta"], dtype=float)
        if theta.shape != (n_params(n_in, n_hidden, n_out),):
            raise BadInput(f"weights of shape {theta.shape} do not fit a {n_in}-{n_hidden}-"
                           f"{n_out} network")
        shapes = {"x_mean": (n_in,), "x_scale": (n_in,), "y_mean": (n_out,), "y_scale": (1,)}
        for key, shape in shapes.items():
            if np.shape(a[key]) != shape:
                raise BadInput(f"{key} has shape {np.shape(a[key])}, expected {shape}")
        arrays = [theta] + [np.asarray(a[k], dtype=float) for k in shapes]
        if not all(np.all(np.isfinite(v)) for v in arrays):
            raise BadInput("the network's weights or scalers are not finite")
        net.theta_, net.n_in_, net.n_out_ = theta, n_in, n_out
        net.x_mean_, net.x_scale_ = arrays[1], arrays[2]
        net.y_mean_, net.y_scale_ = arrays[3], float(arrays[4][0])
        net.train_rms_ = np.asarray(a["train_rms"], dtype=float)
        net.val_rms_ = np.asarray(a["val_rms"], dtype=float)
        net.best_iter_, net.stop_reason_ = best_iter, stop_reason
        return net

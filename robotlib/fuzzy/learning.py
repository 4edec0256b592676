"""One network per fuzzy membership function, from blob features (thesis §4.5.1).

`MembershipNetworks` learns blob features (N, F) -> memberships (N, J, S), one small MLP per
joint and fuzzy set, and records learning curves (`LearningCurves`) as it trains;
`block_split` is its training / validation split. Follows the scikit-learn estimator
conventions (STYLE.md §10): ``__init__`` stores the hyperparameters, ``fit`` returns self and
sets trailing-underscore attributes, ``predict`` checks shapes and that the model is fitted.
Early stopping is off by default (README, "The fuzzy imitation: measured figures").
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from sklearn.exceptions import ConvergenceWarning
from sklearn.neural_network import MLPRegressor

from robotlib.common.errors import BadInput


@dataclass(frozen=True)
class LearningCurves:
    """Mean squared membership error after each chunk, (n_joints, n_sets, n_chunks) each."""

    iterations: NDArray[np.intp]  # (n_chunks,) L-BFGS iterations done after each chunk
    train_mse: NDArray[np.float64]
    validation_mse: NDArray[np.float64]


def block_split(n: int, validation_fraction: float, block_steps: int
                ) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """(train, validation) indices: blocks of ``block_steps`` steps, every k-th held out.

    Consecutive time steps are nearly equal, so a random split would validate on near-copies
    of training samples. The steps are cut into blocks of ``block_steps``; every
    ``round(1 / validation_fraction)``-th block is held out.
    """
    if not 0.0 < validation_fraction < 1.0:
        raise BadInput(f"validation_fraction must be in (0, 1), got {validation_fraction}")
    if block_steps < 1 or n < 2 * block_steps:
        raise BadInput(f"need at least {2 * block_steps} samples for blocks of {block_steps}, "
                       f"got {n}")
    every = max(2, round(1.0 / validation_fraction))
    block = np.arange(n) // block_steps
    val = (block % every) == every - 1
    if not val.any():
        raise BadInput(f"{n} samples in blocks of {block_steps} leave no validation block")
    return np.flatnonzero(~val), np.flatnonzero(val)


class MembershipNetworks:
    """J x S single-output MLPs: features (N, F) -> memberships (N, J, S).

    The thesis trains "one network for one membership function": with five sets per joint and
    three joints, 15 networks. Each is a scikit-learn `MLPRegressor` with one hidden layer of
    tanh units and one output, trained by L-BFGS (the thesis's era used Levenberg-Marquardt,
    another second-order method suited to small nets and small data sets; sklearn has no LM).
    Training runs in chunks of ``chunk_iterations`` (``warm_start``), and after each chunk the
    training and validation errors are recorded: the learning curves. With ``early_stopping``
    each network keeps the weights of the chunk with the lowest validation error (the
    validation split then selects the model, so its final error is optimistic; the test motion
    is the honest score); it is off by default, for the figures in the README. Inputs are
    standardised on the training split.

    Parameters
    ----------
    hidden_units : neurons in the one hidden layer of each network.
    n_iterations : L-BFGS iterations in all.
    chunk_iterations : iterations between two points of the learning curves.
    alpha : L2 penalty.
    validation_fraction, block_steps : the held-out split (see `block_split`).
    early_stopping : keep each network's weights at its best validation chunk.
    seed : seeds each network's initial weights and batch order (no global state).
    """

    def __init__(self, hidden_units: int = 6, n_iterations: int = 1000,
                 chunk_iterations: int = 25, alpha: float = 1e-3,
                 validation_fraction: float = 0.25, block_steps: int = 20,
                 early_stopping: bool = False, seed: int = 0) -> None:
        self.hidden_units = hidden_units
        self.n_iterations = n_iterations
        self.chunk_iterations = chunk_iterations
        self.alpha = alpha
        self.validation_fraction = validation_fraction
        self.block_steps = block_steps
        self.early_stopping = early_stopping
        self.seed = seed

    def fit(self, features: NDArray[np.float64], memberships: NDArray[np.float64],
            progress: Callable[[int], None] | None = None) -> MembershipNetworks:
        """Train on (N, F) features and (N, J, S) target memberships.

        ``progress(k)`` is called after each chunk of each network (J * S * n_chunks calls).
        """
        x = _check_features(features)
        m = np.asarray(memberships, dtype=float)
        if m.ndim != 3 or len(m) != len(x):
            raise BadInput(f"memberships are (N, J, S) with N = {len(x)}, got {m.shape}")
        tr, va = block_split(len(x), self.validation_fraction, self.block_steps)
        self.mean_ = x[tr].mean(axis=0)
        self.scale_ = x[tr].std(axis=0)
        self.scale_[self.scale_ < 1e-9] = 1.0
        z = (x - self.mean_) / self.scale_
        n_joints, n_sets = m.shape[1:]
        seeds = np.random.SeedSequence(self.seed).generate_state(n_joints * n_sets)
        n_chunks = max(1, int(np.ceil(self.n_iterations / self.chunk_iterations)))
        train_mse = np.empty((n_joints, n_sets, n_chunks))
        val_mse = np.empty_like(train_mse)
        nets: list[MLPRegressor] = []
        best_chunk = np.zeros((n_joints, n_sets), dtype=int)
        for j in range(n_joints):
            for s in range(n_sets):
                net = MLPRegressor(hidden_layer_sizes=(self.hidden_units,), activation="tanh",
                                   solver="lbfgs", alpha=self.alpha, warm_start=True,
                                   max_iter=self.chunk_iterations, tol=0.0,
                                   random_state=int(seeds[j * n_sets + s]))
                y = m[:, j, s]
                best: tuple[float, list[NDArray[np.float64]], list[NDArray[np.float64]]] = (
                    np.inf, [], [])
                for e in range(n_chunks):
                    with warnings.catch_warnings():  # a chunk stops by design before converging
                        warnings.simplefilter("ignore", ConvergenceWarning)
                        net.fit(z[tr], y[tr])
                    train_mse[j, s, e] = np.mean((net.predict(z[tr]) - y[tr]) ** 2)
                    val_mse[j, s, e] = np.mean((net.predict(z[va]) - y[va]) ** 2)
                    if val_mse[j, s, e] < best[0]:
                        best = (val_mse[j, s, e], [c.copy() for c in net.coefs_],
                                [b.copy() for b in net.intercepts_])
                        best_chunk[j, s] = e
                    if progress is not None:
                        progress(1)
                if self.early_stopping:
                    net.coefs_, net.intercepts_ = best[1], best[2]
                else:
                    best_chunk[j, s] = n_chunks - 1
                nets.append(net)
        self.nets_ = nets
        self.best_chunk_ = best_chunk
        self.n_joints_, self.n_sets_ = n_joints, n_sets
        self.n_features_in_ = x.shape[1]
        self.train_index_, self.validation_index_ = tr, va
        its = np.minimum((np.arange(n_chunks) + 1) * self.chunk_iterations, self.n_iterations)
        self.curves_ = LearningCurves(its, train_mse, val_mse)
        return self

    def predict(self, features: NDArray[np.float64]) -> NDArray[np.float64]:
        """(N, F) features -> (N, J, S) raw network outputs (not clipped or normalised)."""
        if not hasattr(self, "nets_"):
            raise BadInput("MembershipNetworks is not fitted: call fit() first")
        x = _check_features(features)
        if x.shape[1] != self.n_features_in_:
            raise BadInput(f"expected {self.n_features_in_} features, got {x.shape[1]}")
        z = (x - self.mean_) / self.scale_
        out = np.stack([net.predict(z) for net in self.nets_], axis=1)
        return out.reshape(len(x), self.n_joints_, self.n_sets_)


def _check_features(features: NDArray[np.float64]) -> NDArray[np.float64]:
    x = np.asarray(features, dtype=float)
    if x.ndim != 2 or len(x) == 0:
        raise BadInput(f"features are (N, F) with N > 0, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise BadInput("features must be finite (fill missing markers first)")
    return x


__all__ = ["LearningCurves", "MembershipNetworks", "block_split"]

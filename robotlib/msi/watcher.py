"""The watcher's mental simulation, its discounted distance D_N, and the exhaustive search.

Reference: thesis §2.4.1, eqs. 2.7–2.9 and Fig. 2.2, after Oztop, Wolpert & Kawato (2005).
The watcher re-expresses each observation of the actor's hand in the actor's body frame (it
sees where the actor stands), so its own copy of the actor's modules
(`controller.simulate_open_loop`) applies unchanged; `exhaustive_search` scores every
hypothesised target by the discounted distance between simulated and observed control
variables (`discounted_distance`, whose docstring has the formula).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.msi.arm import ArmGeometry, Pose2D, inverse
from robotlib.msi.controller import ControllerParams, simulate_open_loop

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class WatcherView:
    """What the watcher knows of the scene, all in its own frame (metres, radians)."""

    actor_base: Pose2D  # the actor's shoulder frame
    board: Pose2D  # the board's lower-left corner, x along its width
    board_size_m: tuple[float, float]  # (width, height)
    targets_m: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))  # (K, 2)

    def to_actor(self, p_watcher: ArrayLike) -> FloatArray:
        """Points (..., 2) in the watcher frame -> the actor's body frame."""
        return self.actor_base.to_local(p_watcher)

    def board_to_watcher(self, p_board: ArrayLike) -> FloatArray:
        """Board coordinates (..., 2) -> the watcher frame."""
        return self.board.to_parent(p_board)


@dataclass(frozen=True)
class ScoreParams:
    """The discounted distance's parameters (Fig. 2.2)."""

    gamma: float = 0.9  # discount per step, 0 < gamma < 1
    weight: tuple[float, float] = (1.0, 1.0)  # diagonal of W, per body-frame axis, 1/m^2

    def __post_init__(self) -> None:
        if not 0.0 < self.gamma < 1.0:
            raise BadInput(f"gamma must be in (0, 1), got {self.gamma}")
        if len(self.weight) != 2 or not all(w > 0 for w in self.weight):
            raise BadInput(f"weight must be two positive numbers, got {self.weight}")

    @property
    def w_diag(self) -> FloatArray:
        return np.asarray(self.weight, dtype=float)


def check_observations(hand_obs_m: ArrayLike) -> FloatArray:
    obs = np.asarray(hand_obs_m, dtype=float)
    if obs.ndim != 2 or obs.shape[1] != 2 or obs.shape[0] < 1:
        raise BadInput(f"observations must have shape (n, 2) with n >= 1, got {obs.shape}")
    if not np.all(np.isfinite(obs)):
        raise BadInput("observations must be finite (no NaN or inf)")
    return obs


def discounted_distance(errors_m: ArrayLike, score: ScoreParams) -> FloatArray:
    """D_N of Fig. 2.2 over all of `errors_m`, shape (N+1, ..., 2) -> (...).

    >>> float(discounted_distance(np.full((5, 2), 0.1), ScoreParams(gamma=0.5)).round(12))
    0.02

    For a hypothesised target j the observed control variable is ``x^i = target_j -
    hand_observed^i`` (eq. 2.7) and the simulated one is X_pred of the mental simulation started
    from the first observed posture (eqs. 2.8–2.9). Hypotheses are scored with Fig. 2.2's
    discounted distance

        D_N = (1 - gamma) / (1 - gamma^(N+1)) * sum_{i=0..N} e_i^T W e_i gamma^(N-i),
        e_i = x_sim^i - x^i,

    which weighs recent frames most and is normalised so that a constant error e gives e^T W e.
    """
    e = np.asarray(errors_m, dtype=float)
    n = e.shape[0] - 1
    g = score.gamma
    powers = g ** np.arange(n, -1, -1, dtype=float)
    quad = np.sum(e * e * score.w_diag, axis=-1)
    summed = np.tensordot(powers, quad, axes=(0, 0))
    return (1.0 - g) / (1.0 - g ** (n + 1)) * summed


def discounted_distance_series(errors_m: ArrayLike, score: ScoreParams) -> FloatArray:
    """D_N for every N = 0..n at once, causally: (n+1, ..., 2) -> (n+1, ...).

    Entry N uses only errors 0..N (the recursion S_N = gamma S_{N-1} + e_N^T W e_N).
    """
    e = np.asarray(errors_m, dtype=float)
    quad = np.sum(e * e * score.w_diag, axis=-1)
    g = score.gamma
    out = np.empty_like(quad)
    s = np.zeros(quad.shape[1:])
    for n in range(quad.shape[0]):
        s = g * s + quad[n]
        out[n] = (1.0 - g) / (1.0 - g ** (n + 1)) * s
    return out


@dataclass(frozen=True)
class ExhaustiveTrace:
    """The exhaustive search's answer after each observation, N = 0..n."""

    distance: FloatArray  # (n+1, K) D_N per hypothesis
    best_index: NDArray[np.int64]  # (n+1,) argmin_j D_N, the inference at each step


def exhaustive_search(
    geom: ArmGeometry,
    params: ControllerParams,
    view: WatcherView,
    hand_obs_m: ArrayLike,
    score: ScoreParams,
) -> ExhaustiveTrace:
    """Fig. 2.2: simulate every discrete target, score each with D_N, return argmin per step.

    Parameters
    ----------
    hand_obs_m : (n+1, 2) the actor's hand as the watcher saw it, in the watcher frame (m).
    """
    obs = check_observations(hand_obs_m)
    targets_w = np.asarray(view.targets_m, dtype=float)
    if targets_w.ndim != 2 or targets_w.shape[1] != 2 or len(targets_w) == 0:
        raise BadInput(f"exhaustive search needs targets of shape (K, 2), K >= 1, "
                       f"got {targets_w.shape}")
    hand_a = view.to_actor(obs)
    targets_a = view.to_actor(targets_w)
    theta0 = inverse(geom, hand_a[0])
    x_obs = targets_a[None, :, :] - hand_a[:, None, :]  # T_j, eq. 2.7
    x_sim = simulate_open_loop(geom, params, theta0, targets_a, len(obs) - 1)  # S_j
    dist = discounted_distance_series(x_sim - x_obs, score)
    return ExhaustiveTrace(distance=dist, best_index=np.argmin(dist, axis=1))

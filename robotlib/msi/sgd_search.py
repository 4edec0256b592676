"""Stochastic gradient mental-state search over the continuous board (thesis Fig. 2.3).

Reference: thesis §2.4.1, Fig. 2.3, after Oztop, Wolpert & Kawato (2005); the loop as fixed by
DESIGN.md §9 (erratum). The mental state A is a hypothesised target point on the board. After
each new observation of the actor (step 5 of Fig. 2.3) the watcher runs `SgdParams.max_iter`
iterations of a random perturbation of A scored with D_N (watcher.py), stepping back after a
worse one and reusing a good step (`search_step` has the rules). A is kept on the board; D is
re-scored at the start of every observation step, since a new observation changes D_N.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.msi.arm import ArmGeometry, inverse
from robotlib.msi.controller import ControllerParams, simulate_open_loop_one
from robotlib.msi.watcher import ScoreParams, WatcherView, check_observations, discounted_distance

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SgdParams:
    """Fig. 2.3's knobs."""

    max_iter: int = 20  # iterations per observation step (MaxIter in Fig. 2.3)
    step_m: float = 0.03  # std of a random perturbation dA, per axis, m
    p_random: float = 0.1  # probability of a random move after a good step
    penalty: float = 1.2  # step back this many dA after a bad step

    def __post_init__(self) -> None:
        if self.max_iter < 1:
            raise BadInput(f"max_iter must be >= 1, got {self.max_iter}")
        if not self.step_m > 0:
            raise BadInput(f"step_m must be positive, got {self.step_m}")
        if not 0.0 <= self.p_random <= 1.0:
            raise BadInput(f"p_random must be in [0, 1], got {self.p_random}")
        if not self.penalty >= 1.0:
            raise BadInput(f"penalty must be >= 1, got {self.penalty}")


@dataclass(frozen=True)
class SgdTrace:
    """The search's state after each observation N = 0..n."""

    estimate_m: FloatArray  # (n+1, 2) A in the watcher frame
    distance: FloatArray  # (n+1,) D_N at that A
    evaluations: int  # how many mental simulations were run


def sgd_search(
    geom: ArmGeometry,
    params: ControllerParams,
    view: WatcherView,
    hand_obs_m: ArrayLike,
    score: ScoreParams,
    sgd: SgdParams,
    rng: np.random.Generator,
) -> SgdTrace:
    """Fig. 2.3 over the observations `hand_obs_m` ((n+1, 2), watcher frame, m)."""
    obs = check_observations(hand_obs_m)
    hand_a = view.to_actor(obs)
    theta0 = inverse(geom, hand_a[0])
    width_m, height_m = view.board_size_m
    lo, hi = np.zeros(2), np.array([width_m, height_m])
    evaluations = 0

    def score_at(a_board: FloatArray, n: int) -> float:
        nonlocal evaluations
        evaluations += 1
        target_a = view.to_actor(view.board_to_watcher(a_board))
        x_sim = simulate_open_loop_one(geom, params, theta0, target_a, n)
        x_obs = target_a[None, :] - hand_a[: n + 1]
        return float(discounted_distance(x_sim - x_obs, score))

    a = rng.uniform(lo, hi)  # step 1: a random mental state
    estimates = np.empty((len(obs), 2))
    distances = np.empty(len(obs))
    for n in range(len(obs)):  # step 5: one more observation of the actor
        a, d_last = search_step(partial(score_at, n=n), a, lo, hi, sgd, rng)
        estimates[n] = view.board_to_watcher(a)
        distances[n] = d_last
    return SgdTrace(estimate_m=estimates, distance=distances, evaluations=evaluations)


def search_step(
    score: Callable[[FloatArray], float],
    a: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    sgd: SgdParams,
    rng: np.random.Generator,
) -> tuple[FloatArray, float]:
    """Steps 6–19 of Fig. 2.3 for one observation: `max_iter` perturbations of A in [lo, hi].

    `score` maps a state to D (lower is better). Returns the new state and its D.

    Each iteration:

    - perturb A by a random Gaussian step dA and score the new A with D_N (watcher.py);
    - if D got worse, step back 1.2·dA, i.e. to A - 0.2·dA (the 20% penalty), and draw a new dA;
    - otherwise keep the move and reuse the same dA once more on the next iteration, except that
      with probability `p_random` a fresh random dA is drawn instead (the random move).
    """
    a = np.clip(np.asarray(a, dtype=float), lo, hi)
    d_last = score(a)
    delta: FloatArray | None = None
    for _ in range(sgd.max_iter):
        if delta is None or rng.random() < sgd.p_random:
            delta = rng.normal(0.0, sgd.step_m, size=a.shape)  # step 7 (or 16: random move)
        candidate = np.clip(a + delta, lo, hi)  # step 8
        d_new = score(candidate)
        if d_new > d_last:  # step 11: worse, so apply the 20% penalty and draw again
            a = np.clip(a - (sgd.penalty - 1.0) * delta, lo, hi)
            d_last = score(a)
            delta = None
        else:  # step 18: good, use it once more
            a, d_last = candidate, d_new
    return a, d_last

"""The MSI toy simulator: arm kinematics, the actor's loop, D_N, both searches, trials."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.msi.arm import ArmGeometry, Pose2D, clip_to_limits, hand_position, inverse, jacobian
from robotlib.msi.controller import (
    ControllerParams,
    reach,
    simulate_open_loop,
    simulate_open_loop_one,
)
from robotlib.msi.experiment import MsiConfig, run_trials, summarise
from robotlib.msi.sgd_search import SgdParams, search_step, sgd_search
from robotlib.msi.watcher import (
    ScoreParams,
    WatcherView,
    discounted_distance,
    discounted_distance_series,
    exhaustive_search,
)
from robotlib.msi.world import WorldLayout, make_scene, watcher_view

GEOM = ArmGeometry()
CTRL = ControllerParams()


def _random_postures(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(GEOM.lower_limits, GEOM.upper_limits, size=(n, 2))


# --- arm ------------------------------------------------------------------------------------


def test_inverse_recovers_postures_within_limits():
    rng = np.random.default_rng(1)
    theta = _random_postures(rng, 500)
    back = inverse(GEOM, hand_position(GEOM, theta))
    np.testing.assert_allclose(back, theta, atol=1e-7)


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(2)
    theta = _random_postures(rng, 20)
    eps = 1e-6
    j = jacobian(GEOM, theta)
    for k in range(2):
        step = np.zeros(2)
        step[k] = eps
        fd = (hand_position(GEOM, theta + step) - hand_position(GEOM, theta - step)) / (2 * eps)
        np.testing.assert_allclose(j[:, :, k], fd, atol=1e-7)


def test_pose_round_trip_and_relative_pose():
    rng = np.random.default_rng(3)
    a = Pose2D(0.3, -1.2, 2.0)
    b = Pose2D(-0.7, 0.4, -0.9)
    p = rng.normal(size=(10, 2))
    np.testing.assert_allclose(a.to_local(a.to_parent(p)), p, atol=1e-12)
    # a point given in a's frame, seen from b: via the parent, or via a's pose relative to b
    via_parent = b.to_local(a.to_parent(p))
    via_relative = a.relative_to(b).to_parent(p)
    np.testing.assert_allclose(via_relative, via_parent, atol=1e-12)


@pytest.mark.parametrize("bad", [[np.nan, 0.1], [[0.1, 0.2, 0.3]], [np.inf, 0.0]])
def test_inverse_rejects_bad_points(bad):
    with pytest.raises(BadInput):
        inverse(GEOM, bad)


def test_geometry_rejects_bad_values():
    with pytest.raises(BadInput, match="positive"):
        ArmGeometry(upper_m=0.0)
    with pytest.raises(BadInput, match="elbow"):
        ArmGeometry(elbow_limits_rad=(-0.5, 1.0))


# --- the actor's controller ----------------------------------------------------------------


@pytest.mark.parametrize("delay", [0, 3, 8])
def test_actor_reaches_targets_across_the_board(delay):
    params = dataclasses.replace(CTRL, delay_steps=delay)
    lay = WorldLayout.default()
    theta0 = inverse(GEOM, lay.rest_hand_m)
    rng = np.random.default_rng(delay)
    x0, y0, x1, y1 = lay.target_region_m
    for target_world in rng.uniform([x0, y0], [x1, y1], size=(8, 2)):
        target = lay.actor_base.to_local(target_world)
        m = reach(GEOM, params, theta0, target, np.random.default_rng(0))
        assert m.reached
        assert np.hypot(*(m.hand_m[-1] - target)) < params.reach_tolerance_m
        assert np.all(m.theta_rad >= GEOM.lower_limits - 1e-12)
        assert np.all(m.theta_rad <= GEOM.upper_limits + 1e-12)


def test_actor_respects_joint_limits_for_an_unreachable_target():
    params = dataclasses.replace(CTRL, max_steps=60)
    m = reach(GEOM, params, inverse(GEOM, [0.3, 0.0]), [-0.9, -0.1], np.random.default_rng(0))
    assert not m.reached
    assert np.all(m.theta_rad >= GEOM.lower_limits - 1e-12)
    assert np.all(m.theta_rad <= GEOM.upper_limits + 1e-12)


def test_forward_model_predicts_exactly_without_motor_noise():
    params = dataclasses.replace(CTRL, motor_noise_rad=0.0)
    theta0 = inverse(GEOM, [0.3, 0.0])
    m = reach(GEOM, params, theta0, [0.7, 0.3], np.random.default_rng(0))
    np.testing.assert_allclose(m.x_pred_m, m.target_m - m.hand_m, atol=1e-9)


def test_delayed_feedback_corrects_motor_noise():
    """Without feedback the forward model's error stays; the delayed loop removes it."""
    noisy = dataclasses.replace(CTRL, motor_noise_rad=0.02, max_steps=80)
    blind = dataclasses.replace(noisy, delay_steps=10_000)  # the feedback never arrives
    theta0 = inverse(GEOM, [0.3, 0.0])
    final_closed, final_blind = [], []
    for seed in range(6):
        closed = reach(GEOM, noisy, theta0, [0.7, 0.3], np.random.default_rng(seed))
        open_ = reach(GEOM, blind, theta0, [0.7, 0.3], np.random.default_rng(seed))
        final_closed.append(np.hypot(*(closed.hand_m[-1] - closed.target_m)))
        final_blind.append(np.hypot(*(open_.hand_m[-1] - open_.target_m)))
    assert max(final_closed) < noisy.reach_tolerance_m
    assert np.median(final_blind) > 3 * noisy.reach_tolerance_m


def test_mental_simulation_is_the_actors_own_loop():
    quiet = dataclasses.replace(CTRL, motor_noise_rad=0.0, delay_steps=4)
    rng = np.random.default_rng(5)
    theta0 = inverse(GEOM, [0.3, 0.05])
    targets = np.array([[0.7, 0.3], [0.5, -0.4], [0.6, 0.1]])
    sim = simulate_open_loop(GEOM, quiet, theta0, targets, 30)
    for k, target in enumerate(targets):
        actor = reach(GEOM, quiet, theta0, target, rng)
        n = actor.finished_step
        np.testing.assert_allclose(sim[: n + 1, k], target - actor.hand_m, atol=1e-9)
        one = simulate_open_loop_one(GEOM, quiet, theta0, target, 30)
        np.testing.assert_allclose(one, sim[:, k], atol=1e-12)


@pytest.mark.parametrize(
    "field, value", [("gain_per_step", 0.0), ("delay_steps", -1), ("max_steps", 0),
                     ("motor_noise_rad", -0.1), ("max_hand_step_m", float("nan"))]
)
def test_controller_params_reject_bad_values(field, value):
    with pytest.raises(BadInput):
        ControllerParams(**{field: value})


def test_reach_rejects_bad_targets():
    with pytest.raises(BadInput):
        reach(GEOM, CTRL, [0.0, 1.0], [np.nan, 0.0], np.random.default_rng(0))
    with pytest.raises(BadInput):
        reach(GEOM, CTRL, [0.0, 1.0], [0.1, 0.2, 0.3], np.random.default_rng(0))


# --- the discounted distance --------------------------------------------------------------


def test_discounted_distance_of_a_constant_error_is_its_weighted_square():
    e = np.tile([0.03, -0.04], (12, 1))
    d = discounted_distance(e, ScoreParams(gamma=0.8, weight=(1.0, 2.0)))
    assert d == pytest.approx(0.03**2 + 2 * 0.04**2)


def test_discounted_distance_weighs_recent_errors_more():
    score = ScoreParams(gamma=0.7)
    early, late = np.zeros((10, 2)), np.zeros((10, 2))
    early[0] = late[-1] = [0.05, 0.0]
    assert discounted_distance(late, score) > 10 * discounted_distance(early, score)


def test_discounted_distance_series_is_causal_and_matches_the_formula():
    rng = np.random.default_rng(7)
    e = rng.normal(size=(15, 3, 2))
    score = ScoreParams(gamma=0.85)
    series = discounted_distance_series(e, score)
    for n in range(15):
        np.testing.assert_allclose(series[n], discounted_distance(e[: n + 1], score))
    changed = e.copy()
    changed[10:] += 5.0
    np.testing.assert_allclose(discounted_distance_series(changed, score)[:10], series[:10])


@pytest.mark.parametrize("gamma", [0.0, 1.0, -0.2, float("nan")])
def test_score_params_reject_bad_gamma(gamma):
    with pytest.raises(BadInput):
        ScoreParams(gamma=gamma)


# --- the watcher and the exhaustive search ---------------------------------------------------


def _noise_free_trial(seed: int, layout: WorldLayout | None = None):
    lay = layout or WorldLayout.default()
    quiet = dataclasses.replace(CTRL, motor_noise_rad=0.0)
    scene = make_scene(np.random.default_rng(seed), 5, GEOM, lay)
    move = reach(GEOM, quiet, scene.rest_theta_rad, lay.actor_base.to_local(scene.true_target_m),
                 np.random.default_rng(seed))
    hand_world = lay.actor_base.to_parent(move.hand_m[: move.finished_step + 1])
    return scene, quiet, hand_world


def test_exhaustive_search_finds_the_true_target_without_noise():
    for seed in range(5):
        scene, quiet, hand_world = _noise_free_trial(seed)
        view = watcher_view(scene)
        obs = scene.layout.watcher_base.to_local(hand_world)
        trace = exhaustive_search(GEOM, quiet, view, obs, ScoreParams())
        assert trace.best_index[-1] == scene.true_index
        assert trace.distance[-1, scene.true_index] < 1e-12  # its own modules reproduce the actor


def test_inference_does_not_depend_on_where_the_watcher_stands():
    """The perspective transform: a watcher at the side sees the same answer as one on top."""
    side = dataclasses.replace(WorldLayout.default(), watcher_base=Pose2D(1.4, 0.3, math.pi))
    for seed in range(3):
        answers = []
        for lay in (WorldLayout.default(), side):
            scene, quiet, hand_world = _noise_free_trial(seed, lay)
            obs = lay.watcher_base.to_local(hand_world)
            assert not np.allclose(obs, hand_world)  # the frames really differ
            trace = exhaustive_search(GEOM, quiet, watcher_view(scene), obs, ScoreParams())
            answers.append(trace.distance)
        np.testing.assert_allclose(answers[0], answers[1], atol=1e-12)


def test_only_perspective_taking_reproduces_the_actor_exactly():
    """A watcher that takes its view for the actor's own frame no longer replays the movement.

    (Its guesses can still be right, since the hand-target vector is nearly frame-free; but its
    mental simulation starts from the wrong posture, so D of the true target is not zero.)
    """
    for seed in range(3):
        scene, quiet, hand_world = _noise_free_trial(seed)
        view = watcher_view(scene)
        naive = WatcherView(Pose2D(0.0, 0.0, 0.0), view.board, view.board_size_m,
                            view.targets_m)
        obs = scene.layout.watcher_base.to_local(hand_world)
        right = exhaustive_search(GEOM, quiet, view, obs, ScoreParams())
        wrong = exhaustive_search(GEOM, quiet, naive, obs, ScoreParams())
        k = scene.true_index
        assert right.distance[:, k].max() < 1e-20
        assert wrong.distance[:, k].max() > 1e-7  # (0.3 mm)^2: small, but not round-off


@pytest.mark.parametrize("obs", [np.zeros((0, 2)), np.zeros((5, 3)), np.full((4, 2), np.nan)])
def test_searches_reject_bad_observations(obs):
    scene, quiet, _ = _noise_free_trial(0)
    view = watcher_view(scene)
    with pytest.raises(BadInput):
        exhaustive_search(GEOM, quiet, view, obs, ScoreParams())
    with pytest.raises(BadInput):
        sgd_search(GEOM, quiet, view, obs, ScoreParams(), SgdParams(), np.random.default_rng(0))


# --- the stochastic gradient search ------------------------------------------------------------


def test_search_step_penalises_a_worse_move_by_twenty_percent():
    start = np.array([0.5, 0.3])
    lo, hi = np.zeros(2), np.ones(2)
    one = SgdParams(max_iter=1, p_random=0.0, step_m=0.05)
    # every move from `start` is worse, so the one iteration must end at start - 0.2 dA
    a, d = search_step(lambda p: float(np.sum((p - start) ** 2)), start, lo, hi, one,
                       np.random.default_rng(11))
    delta = np.random.default_rng(11).normal(0.0, 0.05, size=2)
    np.testing.assert_allclose(a, start - 0.2 * delta)
    assert d == pytest.approx(float(np.sum((0.2 * delta) ** 2)))


def test_search_step_reuses_a_good_move():
    lo, hi = np.zeros(2), np.ones(2)
    params = SgdParams(max_iter=3, p_random=0.0, step_m=0.01)
    # a plane that falls along the first draw: it is kept, then reused on every iteration
    delta = np.random.default_rng(4).normal(0.0, 0.01, size=2)
    slope = -np.sign(delta)
    a, _ = search_step(lambda p: float(slope @ p), np.full(2, 0.5), lo, hi, params,
                       np.random.default_rng(4))
    np.testing.assert_allclose(a, 0.5 + 3 * delta)


def test_sgd_search_converges_on_the_target_without_noise():
    for seed in range(3):
        scene, quiet, hand_world = _noise_free_trial(seed)
        obs = scene.layout.watcher_base.to_local(hand_world)
        trace = sgd_search(GEOM, quiet, watcher_view(scene), obs, ScoreParams(), SgdParams(),
                           np.random.default_rng(seed))
        final_world = scene.layout.watcher_base.to_parent(trace.estimate_m[-1])
        assert np.hypot(*(final_world - scene.true_target_m)) < 0.05
        assert trace.evaluations > SgdParams().max_iter * len(obs)


def test_sgd_params_reject_bad_values():
    for kwargs in ({"max_iter": 0}, {"step_m": -1.0}, {"p_random": 1.5}, {"penalty": 0.5}):
        with pytest.raises(BadInput):
            SgdParams(**kwargs)


# --- trials and metrics --------------------------------------------------------------------


def test_trials_are_reproducible_and_both_searches_see_the_same_world():
    ex = run_trials(MsiConfig(search="exhaustive"), 3, seed=9)
    again = run_trials(MsiConfig(search="exhaustive"), 3, seed=9)
    sgd = run_trials(MsiConfig(search="sgd"), 3, seed=9)
    other = run_trials(MsiConfig(search="exhaustive"), 3, seed=10)
    for a, b, c in zip(ex, again, sgd, strict=True):
        np.testing.assert_array_equal(a.observed_m, b.observed_m)
        np.testing.assert_array_equal(a.guess_index, b.guess_index)
        np.testing.assert_array_equal(a.scene.targets_m, c.scene.targets_m)
        np.testing.assert_array_equal(a.movement.hand_m, c.movement.hand_m)
    assert not np.array_equal(ex[0].scene.targets_m, other[0].scene.targets_m)


def test_fraction_when_correct_is_where_the_inference_stops_changing():
    trial = run_trials(MsiConfig(), 1, seed=0)[0]
    n = trial.n_steps
    pattern = np.zeros(n + 1, dtype=bool)
    pattern[2] = True  # right once, early, then wrong again
    pattern[n // 2:] = True
    assert dataclasses.replace(trial, correct=pattern).fraction_when_correct == (n // 2) / n
    pattern[-1] = False
    assert dataclasses.replace(trial, correct=pattern).fraction_when_correct is None


def test_few_trials_infer_well_and_overwhelming_noise_drops_to_chance():
    cfg = MsiConfig(search="exhaustive", n_targets=5)
    good = summarise(run_trials(cfg, 12, seed=1), cfg, 1)
    assert good["accuracy"] >= 0.9
    assert good["fraction_observed_when_correct"]["median"] < 0.5
    blind = MsiConfig(search="exhaustive", n_targets=5, noise_m=2.0)
    bad = summarise(run_trials(blind, 40, seed=1), blind, 1)
    assert bad["accuracy"] < 0.6  # chance is 0.2: nothing leaks the answer but the movement


def test_summary_fields_are_consistent():
    cfg = MsiConfig(search="sgd", n_targets=3)
    results = run_trials(cfg, 3, seed=2)
    m = summarise(results, cfg, 2)
    errors = [r.final_error_m / cfg.board_width_m for r in results]
    assert m["accuracy"] == np.mean([e <= cfg.tolerance_fraction for e in errors])
    assert m["final_error_fraction_of_board"]["median"] == pytest.approx(np.median(errors))
    curve = m["inference_curve"]
    assert curve["fraction_observed"][0] == 0.0 and curve["fraction_observed"][-1] == 1.0
    assert curve["share_correct"][-1] == m["accuracy"]


@pytest.mark.parametrize(
    "kwargs", [{"n_targets": 0}, {"n_targets": 101}, {"noise_m": -0.01},
               {"noise_m": float("nan")}, {"search": "bogus"}]
)
def test_config_rejects_bad_values(kwargs):
    with pytest.raises(BadInput):
        MsiConfig(**kwargs)


def test_run_trials_rejects_zero_trials():
    with pytest.raises(BadInput, match="trials"):
        run_trials(MsiConfig(), 0, seed=0)


def test_scene_places_separated_targets_and_rejects_impossible_counts():
    scene = make_scene(np.random.default_rng(0), 30, GEOM)
    t = scene.targets_m
    gaps = np.hypot(*(t[:, None, :] - t[None, :, :]).transpose(2, 0, 1))
    assert gaps[~np.eye(30, dtype=bool)].min() > 0.03
    x0, y0, x1, y1 = WorldLayout.default().target_region_m
    assert np.all((t >= [x0, y0]) & (t <= [x1, y1]))
    with pytest.raises(BadInput):
        make_scene(np.random.default_rng(0), 0, GEOM)


def test_clip_to_limits_is_idempotent():
    theta = np.array([[5.0, -1.0], [-5.0, 4.0]])
    once = clip_to_limits(GEOM, theta)
    np.testing.assert_array_equal(clip_to_limits(GEOM, once), once)
    assert np.all(once >= GEOM.lower_limits) and np.all(once <= GEOM.upper_limits)


def test_watcher_view_is_the_scene_seen_from_the_watcher():
    scene = make_scene(np.random.default_rng(4), 5, GEOM)
    view = watcher_view(scene)
    wb = scene.layout.watcher_base
    np.testing.assert_allclose(wb.to_parent(view.targets_m), scene.targets_m, atol=1e-12)
    corner = np.array(scene.layout.board_size_m)
    np.testing.assert_allclose(wb.to_parent(view.board_to_watcher(corner)), corner, atol=1e-12)
    hand_world = np.array([0.4, 0.3])
    np.testing.assert_allclose(view.to_actor(wb.to_local(hand_world)),
                               scene.layout.actor_base.to_local(hand_world), atol=1e-12)


def test_hand_speed_rises_then_falls():
    """The speed cap's ramp gives a bell-like profile: slow start, one peak, slow end."""
    quiet = dataclasses.replace(CTRL, motor_noise_rad=0.0)
    m = reach(GEOM, quiet, inverse(GEOM, [0.3, 0.0]), [0.65, 0.2], np.random.default_rng(0))
    speed = np.hypot(*np.diff(m.hand_m, axis=0).T)
    peak = int(np.argmax(speed))
    assert 0 < peak < len(speed) // 2
    assert speed[0] < 0.5 * speed[peak] and speed[-1] < 0.2 * speed[peak]
    assert np.all(np.diff(speed[: peak + 1]) > 0)

"""The fuzzy imitation experiment between two robots (thesis §4.5, Fig. 4.11; DESIGN.md §12).

`run_fuzzy(FuzzyConfig(actor=..., imitator=...))` learns, imitates and scores one pair:

1. Learning: the actor moves at random (`smooth_random_motion`); the imitator perceives its
   markers (`robotlib.fuzzy.perception`) and 15 networks learn features -> memberships.
2. Imitation: on a fresh motion the imitator predicts the memberships, defuzzifies them onto
   its own ranges, optionally smooths them (``smooth_window``, the smooth step's
   `robotlib.pipeline.smooth.moving_average`) and plays them through a robot backend.
3. Scoring: RMS against the actor's true joints mapped onto the imitator's ranges, as a
   fraction of each range; the angle between the two arms' segments as a diagnostic.
Measured figures: the README, "The fuzzy imitation: measured figures".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from robotlib.backends.stage import Stage, open_stage
from robotlib.common.errors import BadInput
from robotlib.fuzzy.learning import LearningCurves, MembershipNetworks
from robotlib.fuzzy.membership import N_SETS, defuzzify_joints, fuzzify_joints, map_range
from robotlib.fuzzy.perception import Perceiver, fill_missing, select_inputs
from robotlib.fuzzy.scenes import FuzzyScene, make_scene
from robotlib.pipeline.smooth import moving_average

FuzzyStage = Stage[FuzzyScene]

COLOUR_TABLE_FRAMES = 40  # training frames (every 10th) the colour table learns from
Progress = Callable[[str, int], None]  # (stage name, total) -> start; then (stage, -1) ticks


@dataclass(frozen=True)
class FuzzyConfig:
    actor: str = "ers210"
    imitator: str = "ers210"
    seed: int = 0
    n_train: int = 400
    n_test: int = 400
    perception: str = "colour-table"
    nao_elbow_yaw: str = "fixed"
    inputs: str = "centre-area"
    hidden_units: int = 6
    n_iterations: int = 1000
    smooth_window: int = 1  # frames (odd) of the centred moving average of the targets; 1: none

    def check(self) -> FuzzyConfig:
        for name in ("n_train", "n_test", "hidden_units", "n_iterations", "smooth_window"):
            if int(getattr(self, name)) < 1:
                raise BadInput(f"{name} must be a positive integer, got {getattr(self, name)}")
        if self.smooth_window % 2 == 0:
            raise BadInput(f"smooth_window must be odd (a centred average), got "
                           f"{self.smooth_window}")
        if self.n_train < 80:
            raise BadInput(f"n_train must be at least 80 steps, got {self.n_train}")
        return self


@dataclass(frozen=True)
class FuzzyResult:
    config: FuzzyConfig
    scene: FuzzyScene
    dt_s: float
    actor_q_rad: NDArray[np.float64]  # (T, J_moving) the actor's test motion
    expected_q_rad: NDArray[np.float64]  # (T, 3) the actor's mapped joints, imitator's ranges
    target_q_rad: NDArray[np.float64]  # (T, 3) defuzzified predictions = commands
    measured_q_rad: NDArray[np.float64]  # (T, 3) the imitator's measured joints
    curves: LearningCurves
    metrics: dict = field(default_factory=dict)
    # (T, 3, 5) the networks' estimate of the actor's memberships, in the actor's orientation
    membership_pred: NDArray[np.float64] | None = None


def smooth_random_motion(limits_rad: NDArray[np.float64], n_steps: int, dt_s: float,
                         rng: np.random.Generator, max_speed_rad_s: NDArray[np.float64],
                         min_segment_s: float = 0.2, margin_fraction: float = 0.02
                         ) -> NDArray[np.float64]:
    """(n_steps, J) joint angles: each joint moves on its own from one random waypoint to the
    next (uniform in its range less a margin), along minimum-jerk segments.

    A segment of length d lasts ``max(min_segment_s, 1.875 d / v_max)``: the peak speed of a
    minimum-jerk move is 1.875 d / T, so no joint exceeds ``max_speed_rad_s``. Joints draw their
    waypoints independently, so that 400 steps visit many joint combinations (a sum of slow
    sinusoids visits few, and the networks then fail on a fresh motion: with 400 steps the
    ERS-210 -> ERS-210 error was 0.12-0.25 of the range).
    """
    lim = np.asarray(limits_rad, dtype=float)
    speed = np.broadcast_to(np.asarray(max_speed_rad_s, dtype=float), (len(lim),))
    if n_steps < 2 or dt_s <= 0 or np.any(speed <= 0):
        raise BadInput("a motion needs n_steps >= 2, dt_s > 0 and positive speeds")
    t = np.arange(n_steps) * dt_s
    out = np.empty((n_steps, len(lim)))
    for j, (lo, hi) in enumerate(lim):
        m = margin_fraction * (hi - lo)
        times, points = [0.0], [rng.uniform(lo + m, hi - m)]
        while times[-1] < t[-1]:
            p = rng.uniform(lo + m, hi - m)
            times.append(times[-1] + max(min_segment_s, 1.875 * abs(p - points[-1]) / speed[j]))
            points.append(p)
        tt, pp = np.array(times), np.array(points)
        k = np.clip(np.searchsorted(tt, t, side="right") - 1, 0, len(tt) - 2)
        s = (t - tt[k]) / (tt[k + 1] - tt[k])
        s = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
        out[:, j] = pp[k] + s * (pp[k + 1] - pp[k])
    return out


def motion_speed_rad_s(stage: FuzzyStage, fraction: float = 0.8) -> NDArray[np.float64]:
    """The actor's motion speed per moving joint: ``fraction`` of the lower of its own speed
    limit and the imitator's (scaled back through the range mapping), so both can follow."""
    sc = stage.scene
    a_arm = stage.actor.arm(sc.actor_arm)
    own = np.array([a_arm.velocity_limits[a_arm.joint_names.index(n)]
                    for n in sc.moving_joints])
    i_arm = stage.imitator.arm(sc.imitator_arm)
    scale = (np.diff(sc.imitator_limits_rad, axis=1) / np.diff(sc.actor_limits_rad, axis=1))[:, 0]
    theirs = np.array([i_arm.velocity_limits[i_arm.joint_names.index(n)]
                       for n in sc.imitator_joints]) / scale
    own[: len(theirs)] = np.minimum(own[: len(theirs)], theirs)
    return fraction * own


def _watch(stage: FuzzyStage, perceiver: Perceiver, motion: NDArray[np.float64],
           tick: Callable[[], None]) -> NDArray[np.float64]:
    feats = []
    for q in motion:
        stage.pose_actor(q)
        feats.append(perceiver.features(stage.look()))
        tick()
    return np.array(feats)


def _segments(points: dict[str, NDArray[np.float64]]) -> tuple[NDArray, NDArray]:
    up = points["elbow"] - points["shoulder"]
    lo = points["wrist"] - points["elbow"]
    return (up / np.linalg.norm(up, axis=-1, keepdims=True),
            lo / np.linalg.norm(lo, axis=-1, keepdims=True))


def _actor_arm_q(stage: FuzzyStage, actor_q: NDArray[np.float64], free_at_zero: bool = False
                 ) -> NDArray[np.float64]:
    """The actor's whole-arm joint vectors from its moving joints (fixed ones at their value)."""
    sc = stage.scene
    a_arm = stage.actor.arm(sc.actor_arm)
    full = np.zeros((len(actor_q), len(a_arm.joint_names)))
    for k, name in enumerate(sc.moving_joints):
        if not (free_at_zero and name in sc.free_rad):
            full[:, a_arm.joint_names.index(name)] = actor_q[:, k]
    for name, v in sc.fixed_rad.items():
        if name in a_arm.joint_names:
            full[:, a_arm.joint_names.index(name)] = v
    return full


def _angles_deg(a: tuple[NDArray, NDArray], b: tuple[NDArray, NDArray]) -> dict[str, float]:
    out = {}
    for name, u, v in (("upper", a[0], b[0]), ("lower", a[1], b[1])):
        ang = np.degrees(np.arccos(np.clip((u * v).sum(axis=-1), -1.0, 1.0)))
        out[name] = round(float(ang.mean()), 2)
    return out


def free_joint_effect_deg(stage: FuzzyStage, actor_q: NDArray[np.float64]) -> dict[str, float]:
    """How far the actor's unmapped (free) joints turn its arm segments: the mean angle between
    the segments as moved and with the free joints at 0 (0 when no joint is free)."""
    a_arm = stage.actor.arm(stage.scene.actor_arm)
    return _angles_deg(_segments(a_arm.points(_actor_arm_q(stage, actor_q))),
                       _segments(a_arm.points(_actor_arm_q(stage, actor_q, free_at_zero=True))))


def pose_error_deg(stage: FuzzyStage, actor_q: NDArray[np.float64], imitator_q: NDArray[np.float64]
                   ) -> dict[str, float]:
    """Mean angle (degrees) between the actor's and imitator's upper / lower arm directions."""
    sc = stage.scene
    a_arm = stage.actor.arm(sc.actor_arm)
    i_arm = stage.imitator.arm(sc.imitator_arm)
    return _angles_deg(_segments(a_arm.points(_actor_arm_q(stage, actor_q))),
                       _segments(i_arm.points(imitator_q)))


def run_fuzzy(config: FuzzyConfig, progress: Progress | None = None) -> FuzzyResult:
    """Learn, imitate and score one actor -> imitator pair (see the module docstring)."""
    cfg = config.check()
    scene = make_scene(cfg.actor, cfg.imitator, cfg.nao_elbow_yaw)
    ss = np.random.SeedSequence(cfg.seed)
    s_train, s_test, s_noise, s_nets, s_table = ss.spawn(5)

    def start(name: str, total: int) -> Callable[[], None]:
        if progress is None:
            return lambda: None
        progress(name, total)
        return lambda: progress(name, -1)

    with open_stage(scene) as stage:
        cam = stage.imitator.description.cameras[scene.camera]
        dt_s = 1.0 / cam.fps
        colours = [next(m.colour for m in stage.actor.description.markers
                        if m.arm == scene.actor_arm and m.role == r)
                   for r in ("shoulder", "elbow", "wrist")]
        perceiver = Perceiver(colours, cfg.perception, np.random.default_rng(s_noise))
        lim_all = scene.moving_limits_rad
        speed = motion_speed_rad_s(stage)
        train_q = smooth_random_motion(lim_all, cfg.n_train, dt_s, np.random.default_rng(s_train),
                                       speed)
        test_q = smooth_random_motion(lim_all, cfg.n_test, dt_s, np.random.default_rng(s_test),
                                      speed)
        # the colour table learns from labelled frames of the training motion only
        views = []
        for q in train_q[:: max(1, cfg.n_train // COLOUR_TABLE_FRAMES)]:
            stage.pose_actor(q)
            views.append(stage.look())
        perceiver.fit(views, seed=int(s_table.generate_state(1)[0]))

        raw_train = _watch(stage, perceiver, train_q, start("watch (training)", cfg.n_train))
        x_train = select_inputs(fill_missing(raw_train), cfg.inputs)
        n_mapped = len(scene.actor_joints)
        mu_train = fuzzify_joints(train_q[:, :n_mapped], scene.actor_limits_rad)
        nets = MembershipNetworks(hidden_units=cfg.hidden_units, n_iterations=cfg.n_iterations,
                                  seed=int(s_nets.generate_state(1)[0]))
        n_chunks = int(np.ceil(cfg.n_iterations / nets.chunk_iterations))
        tick = start(f"train {n_mapped * N_SETS} networks", n_mapped * N_SETS * n_chunks)
        nets.fit(x_train, mu_train, progress=lambda k: tick())

        raw_test = _watch(stage, perceiver, test_q, start("watch (test)", cfg.n_test))
        missing = 1.0 - raw_test[:, 0::6].mean(axis=0)
        x_test = select_inputs(fill_missing(raw_test), cfg.inputs)
        mu_pred = nets.predict(x_test)
        mu_perceived = mu_pred.copy()
        rev = np.array(scene.reversed_)
        mu_pred = np.where(rev[None, :, None], mu_pred[:, :, ::-1], mu_pred)
        raw_target = defuzzify_joints(mu_pred, scene.imitator_limits_rad)
        target = moving_average(raw_target, cfg.smooth_window)
        expected = map_range(test_q[:, :n_mapped], scene.actor_limits_rad,
                             scene.imitator_limits_rad, rev)

        backend = stage.imitator_backend()
        backend.reset(target[0])
        measured = []
        tick = start("imitate", cfg.n_test)
        for q in target:
            backend.command(q)
            backend.step(dt_s)
            measured.append(backend.measured())
            tick()
        measured_q = np.array(measured)
        pose_err = pose_error_deg(stage, test_q, measured_q)
        pose_err_ideal = pose_error_deg(stage, test_q, expected)
        free_effect = free_joint_effect_deg(stage, test_q)

    span = np.diff(scene.imitator_limits_rad, axis=1)[:, 0]
    labels = scene.labels

    def frac(a: NDArray, b: NDArray) -> dict[str, float]:
        r = np.sqrt(np.mean((a - b) ** 2, axis=0)) / span
        return {lab: round(float(v), 4) for lab, v in zip(labels, r, strict=True)}

    val_final = curves_final(nets.curves_)
    metrics = {
        "actor": scene.actor,
        "imitator": scene.imitator,
        "seed": cfg.seed,
        "perception": cfg.perception,
        "nao_elbow_yaw": cfg.nao_elbow_yaw if cfg.actor == "nao" else None,
        "rms_fraction": frac(measured_q, expected),
        "rms_fraction_targets": frac(target, expected),
        "rms_fraction_unsmoothed_targets": frac(raw_target, expected),
        "smooth_window": cfg.smooth_window,
        "correspondence": [
            {"actor": a, "imitator": i, "label": lab, "reversed": bool(r),
             "actor_range_deg": [round(float(np.degrees(v)), 2) for v in ar],
             "imitator_range_deg": [round(float(np.degrees(v)), 2) for v in ir]}
            for a, i, lab, r, ar, ir in zip(scene.actor_joints, scene.imitator_joints, labels,
                                            scene.reversed_, scene.actor_ranges_rad,
                                            scene.imitator_ranges_rad, strict=True)],
        "free_actor_joints": list(scene.free_rad),
        "free_joint_effect_deg": free_effect,
        "pose_error_deg": {"measured": pose_err, "ideal_mapping": pose_err_ideal},
        "membership_mse": {"train": val_final[0], "validation": val_final[1]},
        "missing_marker_fraction": {r: round(float(v), 4) for r, v in
                                    zip(("shoulder", "elbow", "wrist"), missing, strict=True)},
        "n_train": cfg.n_train, "n_test": cfg.n_test, "dt_s": dt_s,
        "networks": {"count": len(nets.nets_), "kind": "sklearn MLPRegressor",
                     "hidden_units": cfg.hidden_units, "lbfgs_iterations": cfg.n_iterations,
                     "inputs": cfg.inputs, "motion_speed_rad_s": [round(float(v), 3)
                                                                  for v in speed],
                     "n_train_samples": int(len(nets.train_index_)),
                     "n_validation_samples": int(len(nets.validation_index_))},
        "scene": {"azimuth_deg": scene.azimuth_deg, "distance_m": scene.distance_m,
                  "camera": f"{cam.width_px}x{cam.height_px}", "neck_rad": stage.neck_rad},
    }
    return FuzzyResult(cfg, scene, dt_s, test_q, expected, target, measured_q, nets.curves_,
                       metrics, mu_perceived)


def curves_final(curves: LearningCurves) -> tuple[float, float]:
    """Mean over the networks of the last epoch's training and validation MSE."""
    return (round(float(curves.train_mse[..., -1].mean()), 5),
            round(float(curves.validation_mse[..., -1].mean()), 5))


__all__ = ["FuzzyConfig", "FuzzyResult", "free_joint_effect_deg", "motion_speed_rad_s",
           "pose_error_deg", "run_fuzzy", "smooth_random_motion"]

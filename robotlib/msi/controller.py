"""The actor's reaching controller: the visual-feedback control loop of thesis eqs. 2.3–2.6.

Reference: thesis §2.4.1 (Fig. 2.1) after Oztop, Wolpert & Kawato (2005). Per step: the control
variable (`control_variable`, eq. 2.6), the forward model standing in for delayed visual
feedback (`forward_model`, eq. 2.3), the premotor module (`premotor`, eq. 2.4, with a speed cap
that ramps up, `speed_cap_m`) and the motor command under the joint limits (`motor_command`,
eq. 2.5); `reach` runs the loop (its docstring has each step's equation). All functions
broadcast over leading axes so that the watcher can run many hypotheses at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.msi.arm import ArmGeometry, clip_to_limits, hand_position, jacobian

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ControllerParams:
    """Gains and limits of the reaching loop. One step is one visual frame."""

    gain_per_step: float = 0.15  # share of the remaining hand-target vector covered per step
    max_hand_step_m: float = 0.08  # hand speed cap, m per step
    ramp_steps: int = 6  # the speed cap grows linearly to max_hand_step_m over these steps
    damping_m: float = 0.02  # damped-least-squares damping (m), keeps the arm sane near reach
    delay_steps: int = 3  # visual feedback delay of the actor, steps
    motor_noise_rad: float = 0.002  # std of the executed joint change's error, rad per step
    reach_tolerance_m: float = 0.01  # the movement is finished when |X| falls below this
    max_steps: int = 250  # a movement that has not finished by then is cut off

    def __post_init__(self) -> None:
        if not 0 < self.gain_per_step <= 1:
            raise BadInput(f"gain_per_step must be in (0, 1], got {self.gain_per_step}")
        if not self.max_hand_step_m > 0:
            raise BadInput(f"max_hand_step_m must be positive, got {self.max_hand_step_m}")
        if not self.damping_m >= 0:
            raise BadInput(f"damping_m must be >= 0, got {self.damping_m}")
        if self.ramp_steps < 1:
            raise BadInput(f"ramp_steps must be >= 1, got {self.ramp_steps}")
        if self.delay_steps < 0:
            raise BadInput(f"delay_steps must be >= 0, got {self.delay_steps}")
        if not self.motor_noise_rad >= 0:
            raise BadInput(f"motor_noise_rad must be >= 0, got {self.motor_noise_rad}")
        if not self.reach_tolerance_m > 0:
            raise BadInput(f"reach_tolerance_m must be positive, got {self.reach_tolerance_m}")
        if self.max_steps < 1:
            raise BadInput(f"max_steps must be >= 1, got {self.max_steps}")


def control_variable(geom: ArmGeometry, theta: ArrayLike, target: ArrayLike) -> FloatArray:
    """Eq. 2.6: X = target - hand(theta), in the body frame (m)."""
    return np.asarray(target, dtype=float) - hand_position(geom, theta)


def forward_model(
    geom: ArmGeometry, theta: ArrayLike, dtheta: ArrayLike, x_pred: ArrayLike
) -> FloatArray:
    """Eq. 2.3: the predicted X after the joint change `dtheta` from posture `theta`."""
    t = np.asarray(theta, dtype=float)
    moved = hand_position(geom, t + np.asarray(dtheta, dtype=float)) - hand_position(geom, t)
    return np.asarray(x_pred, dtype=float) - moved


def speed_cap_m(params: ControllerParams, step: int) -> float:
    """The hand speed cap (m per step) at `step` steps after movement onset."""
    return params.max_hand_step_m * min(1.0, (step + 1) / params.ramp_steps)


def premotor(
    geom: ArmGeometry, params: ControllerParams, theta: ArrayLike, x_est: ArrayLike, step: int
) -> FloatArray:
    """Eq. 2.4: the joint change that moves the hand along X (gain, speed cap, damped LSQ).

    `step` counts steps since movement onset (for the speed cap's ramp).
    """
    x = np.asarray(x_est, dtype=float)
    norm = np.linalg.norm(x, axis=-1, keepdims=True)
    scale = np.minimum(params.gain_per_step, speed_cap_m(params, step) / np.maximum(norm, 1e-12))
    dh = x * scale
    j = jacobian(geom, theta)
    # dtheta = J^T (J J^T + lambda^2 I)^-1 dh, with the 2x2 inverse written out.
    a = j[..., 0, 0] ** 2 + j[..., 0, 1] ** 2 + params.damping_m**2
    b = j[..., 0, 0] * j[..., 1, 0] + j[..., 0, 1] * j[..., 1, 1]
    d = j[..., 1, 0] ** 2 + j[..., 1, 1] ** 2 + params.damping_m**2
    det = a * d - b * b
    y0 = (d * dh[..., 0] - b * dh[..., 1]) / det
    y1 = (a * dh[..., 1] - b * dh[..., 0]) / det
    return np.stack(
        [j[..., 0, 0] * y0 + j[..., 1, 0] * y1, j[..., 0, 1] * y0 + j[..., 1, 1] * y1], axis=-1
    )


def motor_command(geom: ArmGeometry, theta: ArrayLike, dtheta: ArrayLike) -> FloatArray:
    """Eq. 2.5 (DC): the next posture, theta + dtheta, under the joint limits."""
    return clip_to_limits(geom, np.asarray(theta, dtype=float) + np.asarray(dtheta, dtype=float))


@dataclass(frozen=True)
class Movement:
    """One executed reach, in the actor's body frame. Arrays are indexed by step 0..n_steps."""

    target_m: FloatArray  # (2,)
    theta_rad: FloatArray  # (n+1, 2) executed postures
    hand_m: FloatArray  # (n+1, 2) true hand positions
    x_pred_m: FloatArray  # (n+1, 2) the forward model's predictions of X
    finished_step: int  # first step with |X| < reach_tolerance_m (or the last step)
    reached: bool


def reach(
    geom: ArmGeometry,
    params: ControllerParams,
    theta0: ArrayLike,
    target: ArrayLike,
    rng: np.random.Generator,
) -> Movement:
    """Run the actor's closed loop (eqs. 2.3–2.6) from `theta0` towards `target` (body frame).

    The loop stops when the hand is within ``reach_tolerance_m`` of the target, or after
    ``max_steps``.

    Per step n:

    - eq. 2.6, CV: the control variable X is the vector from the hand to the target, in the body
      frame (m).
    - eq. 2.3, FM: a forward model predicts X from the efference copy of the last joint change,
      ``X_pred[n] = X_pred[n-1] - (hand(theta[n-1] + dtheta[n-1]) - hand(theta[n-1]))``, standing
      in for the visual feedback, which arrives `delay_steps` late.
    - eq. 2.4, MP: the premotor module turns the estimate of X into a desired hand displacement
      (gain, capped at a maximum hand speed) and that into a joint change by damped least squares.
      The speed cap ramps up over the first `ramp_steps` steps after movement onset, so the hand
      accelerates, cruises and decelerates: a roughly bell-shaped speed profile, as in human
      reaching (Flash & Hogan 1985), rather than a jump to full speed at step 0. With delayed
      feedback X[n-d] the estimate is ``X_pred[n] + (X[n-d] - X_pred[n-d])`` (a Smith predictor:
      the stale measurement, brought up to date by the forward model); with no feedback (mental
      simulation, eq. 2.9) it is X_pred[n] alone.
    - eq. 2.5, DC/FD: the motor command is applied under the joint limits. FD is kinematic here,
      plus optional Gaussian motor noise, which is what the delayed feedback has to correct.
    """
    target_m = np.asarray(target, dtype=float)
    theta = clip_to_limits(geom, theta0)
    if target_m.shape != (2,) or theta.shape != (2,):
        raise BadInput(f"reach wants theta0 and target of shape (2,), got {theta.shape}, "
                       f"{target_m.shape}")
    if not (np.all(np.isfinite(target_m)) and np.all(np.isfinite(theta))):
        raise BadInput("reach wants finite theta0 and target")
    thetas = [theta]
    x_true = [control_variable(geom, theta, target_m)]  # what vision will deliver, d steps late
    x_preds = [x_true[0]]  # at rest before the movement, prediction and feedback agree
    finished = params.max_steps
    reached = False
    for n in range(params.max_steps):
        if np.linalg.norm(x_true[n]) < params.reach_tolerance_m:
            finished, reached = n, True
            break
        lag = n - params.delay_steps
        if lag >= 0:
            x_est = x_preds[n] + (x_true[lag] - x_preds[lag])
        else:
            x_est = x_preds[n]
        dtheta = premotor(geom, params, theta, x_est, n)
        commanded = motor_command(geom, theta, dtheta)
        x_preds.append(forward_model(geom, theta, commanded - theta, x_preds[n]))
        executed = commanded
        if params.motor_noise_rad > 0:
            executed = clip_to_limits(
                geom, commanded + rng.normal(0.0, params.motor_noise_rad, size=2)
            )
        theta = executed
        thetas.append(theta)
        x_true.append(control_variable(geom, theta, target_m))
    else:
        reached = bool(np.linalg.norm(x_true[-1]) < params.reach_tolerance_m)
    theta_arr = np.array(thetas)
    return Movement(
        target_m=target_m,
        theta_rad=theta_arr,
        hand_m=hand_position(geom, theta_arr),
        x_pred_m=np.array(x_preds),
        finished_step=finished,
        reached=reached,
    )


def simulate_open_loop(
    geom: ArmGeometry,
    params: ControllerParams,
    theta0: ArrayLike,
    targets: ArrayLike,
    n_steps: int,
) -> FloatArray:
    """Mental simulation (eqs. 2.8–2.9): the loop with no feedback and no noise.

    Parameters
    ----------
    theta0 : (2,) starting posture, shared by all hypotheses.
    targets : (K, 2) hypothesised targets in the body frame (m).
    n_steps : number of steps to simulate.

    Returns
    -------
    (n_steps + 1, K, 2) the simulated control variables X_pred (target - predicted hand), m.
    """
    tg = np.asarray(targets, dtype=float)
    theta = np.broadcast_to(clip_to_limits(geom, theta0), tg.shape).copy()
    x = control_variable(geom, theta, tg)
    out = np.empty((n_steps + 1, *tg.shape))
    out[0] = x
    for m in range(n_steps):
        dtheta = premotor(geom, params, theta, x, m)
        new_theta = motor_command(geom, theta, dtheta)
        x = forward_model(geom, theta, new_theta - theta, x)
        theta = new_theta
        out[m + 1] = x
    return out


def simulate_open_loop_one(
    geom: ArmGeometry,
    params: ControllerParams,
    theta0: ArrayLike,
    target: ArrayLike,
    n_steps: int,
) -> FloatArray:
    """`simulate_open_loop` for a single target (2,), in plain float arithmetic.

    The same equations, written out for speed: the stochastic search runs thousands of short
    simulations of one hypothesis, where numpy's per-call overhead dominates. Returns
    (n_steps + 1, 2). Tests pin it to `simulate_open_loop`.
    """
    l1, l2 = geom.upper_m, geom.lower_m
    lo1, hi1 = geom.shoulder_limits_rad
    lo2, hi2 = geom.elbow_limits_rad
    gain, lam2 = params.gain_per_step, params.damping_m**2
    th0, tg = np.asarray(theta0, dtype=float), np.asarray(target, dtype=float)
    t1 = min(max(float(th0[0]), lo1), hi1)
    t2 = min(max(float(th0[1]), lo2), hi2)
    tx, ty = float(tg[0]), float(tg[1])

    def hand(a1: float, a2: float) -> tuple[float, float]:
        a12 = a1 + a2
        return (l1 * math.cos(a1) + l2 * math.cos(a12), l1 * math.sin(a1) + l2 * math.sin(a12))

    hx, hy = hand(t1, t2)
    x0, x1 = tx - hx, ty - hy
    out = np.empty((n_steps + 1, 2))
    out[0] = (x0, x1)
    for m in range(n_steps):
        norm = math.hypot(x0, x1)
        scale = min(gain, speed_cap_m(params, m) / max(norm, 1e-12))
        d0, d1 = x0 * scale, x1 * scale
        a12 = t1 + t2
        s1, c1 = l1 * math.sin(t1), l1 * math.cos(t1)
        s12, c12 = l2 * math.sin(a12), l2 * math.cos(a12)
        j00, j01, j10, j11 = -s1 - s12, -s12, c1 + c12, c12
        a = j00 * j00 + j01 * j01 + lam2
        b = j00 * j10 + j01 * j11
        d = j10 * j10 + j11 * j11 + lam2
        det = a * d - b * b
        y0 = (d * d0 - b * d1) / det
        y1 = (a * d1 - b * d0) / det
        n1 = min(max(t1 + j00 * y0 + j10 * y1, lo1), hi1)
        n2 = min(max(t2 + j01 * y0 + j11 * y1, lo2), hi2)
        nx, ny = hand(n1, n2)
        x0, x1 = x0 - (nx - hx), x1 - (ny - hy)
        t1, t2, hx, hy = n1, n2, nx, ny
        out[m + 1] = (x0, x1)
    return out

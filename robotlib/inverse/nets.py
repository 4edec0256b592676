"""The thesis's learned inverse models: stick figure -> four arm joints (section 4.6.2, Fig. 4.17).

A hierarchy of three one-hidden-layer tanh networks (`robotlib.inverse.mlp`), trained by
Levenberg–Marquardt (`robotlib.inverse.lm`) on data from the robot's forward model:

- net 1 (shoulder): upper-arm direction -> (shoulder pitch, shoulder roll), 40 hidden neurons
  (the thesis's size);
- net 2 (elbow yaw): forearm direction + shoulder joints -> elbow yaw, 50 hidden neurons;
- net 3 (elbow roll): the same inputs -> elbow roll, 40 hidden neurons.

At run time nets 2 and 3 take net 1's outputs, as in the thesis.

**Encoding.** A segment's (r, q) enters as its unit direction vector in V (DESIGN.md §4,
``vision.stick_figure.stick_directions``), three numbers with no wrap at ±180° and no pole
where r is undefined (q = ±90°). The shoulder joints enter nets 2 and 3 as sin and cos. Inputs
are standardised per feature and outputs (degrees) by one shared scale per net; the scalers are
stored with the weights.

**Workspace (our conventions, not the thesis's numbers).** The thesis's grid (pitch -120..-60°,
roll -88..-2°) is in its own DH convention: in NAOqi's, pitch -90° points the arm straight up, so
that grid is the arm raised overhead, which no drawing uses. The demonstrator draws on a board to
their front right (``robotlib.motion.figures.Board``: 0.40 m ahead of the shoulder, 0.30 m to
its right, at its height), the upper arm pointing forwards, outwards and down. The closed form
on the default scripted figures needs shoulder pitch 7..49°, roll -47..-29°, elbow yaw 80..102°
and elbow roll 14..77° on V3.2 (pitch -21..62° and roll -47..-14° for figure centres within
±0.1 m). So net 1's grid is 21 × 29 = 609 combinations at 3° steps: pitch 0..60° (arm forward
to 60° down) and roll from -88° (V3.2, as the thesis; on V5 from its limit, -76°) upwards.
Nets 2 and 3 use random joint vectors: the shoulder uniform in net 1's box, elbow yaw uniform in
0..119.5° (the upper half of its range, where the forearm bends up and inwards towards a board)
and elbow roll from 10° to its upper limit. tests/test_inverse_nets.py checks that the default
figures stay inside this box.

**Singular configurations (4.6.2.2, DESIGN.md §7).** The shoulder pitch is undefined when the
upper arm lies along the pitch axis (y); the elbow yaw when the forearm lies along the yaw axis
(elbow roll 0: on V3.2 the forearm is then parallel to the upper arm). Training data keep
``singular_margin_deg`` away from both (by the workspace bounds and an explicit filter). At run
time `InverseModels.predict` handles a frame within ``singular_deg`` (1°, the closed form's
threshold) of one: the undefined joint keeps its previous value, and the arm is perturbed to lie
1° off the singular direction, on the previous frame's side (our reading of "perturbed by one
degree to their previous level").

**Validation.** Net 1 trains on its 609-point grid and validates on random configurations off
the grid: a split of the grid itself only checks grid points, and LM then happily fits bumps
between them (we saw 0.06° on held-out grid points but 6° between them). Nets 2 and 3 split
their random samples 80/20. Training keeps the weights of the best validation error
(early stopping, patience 30 iterations).

**Sizes and cost.** Net 1: 609 grid points (+ 200 validation); nets 2-3: 4000 random samples
(3200 training, 800 validation), at most 300 LM iterations each. `InverseModels.fit` generates
its own data from the forward model (``fit(data=None)``), unlike scikit-learn's ``fit(X, y)``.
Measured on one core of the shared build machine (seed 0): about 15 s (V3.2) and 23 s (V5) for
the three nets, RMS joint error against the closed form 0.30° (V3.2) and 0.22° (V5) on 2000
held-out workspace configurations (`evaluate`).
"""

from __future__ import annotations

import datetime
import io
import json
import os
import time
import zipfile
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
from threadpoolctl import threadpool_limits

from robotlib.inverse.closed_form import ClosedFormInverse
from robotlib.inverse.mlp import TanhMLP
from robotlib.inverse.postprocess import present_rows
from robotlib.robots import Arm, load_robot
from vision.errors import BadInput
from vision.stick_figure import angle_between_deg, stick_directions, stick_error_deg

FORMAT = "robotlib-inverse-nets"
FORMAT_VERSION = 1
NET_NAMES = ("shoulder", "elbow_yaw", "elbow_roll")
ENCODING = ("net 1 input: upper-arm unit direction (x, y, z) in V; nets 2-3 input: forearm unit "
            "direction (x, y, z) in V, sin and cos of shoulder pitch and roll; outputs in "
            "degrees; inputs standardised per feature, outputs by one scale per net")


@dataclass(frozen=True)
class Workspace:
    """Where the training data lie, in degrees (see the module docstring)."""

    pitch_deg: tuple[float, float] = (0.0, 60.0)  # 21 grid values at 3°
    roll_deg: tuple[float, float] = (-88.0, -4.0)  # 29 grid values at 3°
    yaw_deg: tuple[float, float] = (0.0, 119.5)
    elbow_roll_deg: tuple[float, float] = (10.0, 89.5)
    step_deg: float = 3.0

    def grid_rad(self) -> NDArray[np.float64]:
        """Net 1's shoulder grid (n, 2) = (pitch, roll), radians."""
        pitch = np.arange(self.pitch_deg[0], self.pitch_deg[1] + 1e-9, self.step_deg)
        roll = np.arange(self.roll_deg[0], self.roll_deg[1] + 1e-9, self.step_deg)
        p, r = np.meshgrid(pitch, roll, indexing="ij")
        return np.radians(np.stack([p.ravel(), r.ravel()], axis=1))

    def sample_rad(self, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
        """n joint vectors (n, 4) uniform in the box, radians."""
        lo = np.array([self.pitch_deg[0], self.roll_deg[0], self.yaw_deg[0],
                       self.elbow_roll_deg[0]])
        hi = np.array([self.pitch_deg[1], self.roll_deg[1], self.yaw_deg[1],
                       self.elbow_roll_deg[1]])
        return np.radians(rng.uniform(lo, hi, size=(n, 4)))


def wide_workspace(arm: Arm) -> Workspace:
    """A workspace for recorded human motion, which leaves the drawing workspace: the arm
    hanging (pitch to 117°), raised in front to overhead (pitch -90°), the elbow yaw from -30°.

    The shoulder grid keeps the thesis's 3° step, so it is 70 × 29 here, not 21 × 29.
    """
    ws = default_workspace(arm)
    return Workspace(pitch_deg=(-90.0, 117.0), roll_deg=ws.roll_deg, yaw_deg=(-30.0,
                     ws.yaw_deg[1]), elbow_roll_deg=ws.elbow_roll_deg, step_deg=ws.step_deg)


WORKSPACES = ("drawing", "wide")
# the wide workspace has 3.4 times the shoulder grid and twice the elbow data: a wider elbow
# yaw net too (measured on held-out configurations of the wide workspace)
WIDE_HYPERPARAMETERS = {"n_elbow_samples": 8000, "hidden": (40, 60, 40)}


def default_workspace(arm: Arm) -> Workspace:
    """The right arm's drawing workspace: 21 × 29 shoulder values at 3°, inside its limits.

    Roll starts at -88° (the thesis's value) or the arm's lower limit, whichever is higher; the
    elbow ranges end at the arm's upper limits.
    """
    lim = np.degrees(arm.limits)
    if lim[1].mean() > 0:
        raise BadInput(f"{arm.robot.name} {arm.name}: the default workspace is the right arm's "
                       "(shoulder roll negative); give a Workspace for this arm")
    roll0 = float(max(-88.0, np.ceil(lim[1, 0])))
    ws = Workspace(roll_deg=(roll0, roll0 + 28 * 3.0),
                   yaw_deg=(0.0, float(lim[2, 1])),
                   elbow_roll_deg=(10.0, float(lim[3, 1])))
    inside = ((lim[:, 0] - 1e-9 <= np.array([ws.pitch_deg[0], ws.roll_deg[0], ws.yaw_deg[0],
                                               ws.elbow_roll_deg[0]])).all()
              and (np.array([ws.pitch_deg[1], ws.roll_deg[1], ws.yaw_deg[1],
                             ws.elbow_roll_deg[1]]) <= lim[:, 1] + 1e-9).all())
    if not inside:
        raise BadInput(f"{arm.robot.name} {arm.name}: the drawing workspace {ws} leaves the "
                       "joint limits")
    return ws


# --- singular configurations ---------------------------------------------------------------

def _pitch_axis(arm: Arm) -> NDArray[np.float64]:
    return np.asarray(arm.joints[0].axis, dtype=float) / np.linalg.norm(arm.joints[0].axis)


def yaw_axis_from_joints(arm: Arm, shoulder_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """The elbow-yaw axis in V (n, 3) for shoulder joints (n, 2): the forearm's direction at
    elbow yaw = elbow roll = 0, from the forward model."""
    q = np.zeros((len(shoulder_rad), 4))
    q[:, :2] = shoulder_rad
    p = arm.points(q)
    d = p["wrist"] - p["elbow"]
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def yaw_axis_from_figure(upper: NDArray[np.float64], pitch_rad: NDArray[np.float64],
                         delta_rad: float) -> NDArray[np.float64]:
    """The elbow-yaw axis in V (n, 3) from the upper-arm direction and the shoulder pitch.

    On a Nao arm the upper arm is the yaw axis turned by the elbow offset's angle δ about the
    roll axis ``Ry(pitch) ẑ`` (`robotlib.inverse.closed_form`), so turning it back needs only the
    pitch; at δ = 0 (V3.2) the axis is the upper arm itself, whatever the pitch.
    """
    n = np.stack([np.sin(pitch_rad), np.zeros_like(pitch_rad), np.cos(pitch_rad)], axis=-1)
    return upper * np.cos(-delta_rad) + np.cross(n, upper) * np.sin(-delta_rad)


def shoulder_singular_deg(arm: Arm, upper: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angle (deg) between the upper-arm direction(s) (n, 3) and the pitch axis line."""
    a = angle_between_deg(upper, _pitch_axis(arm))
    return np.minimum(a, 180.0 - a)


def elbow_singular_deg(axis: NDArray[np.float64], lower: NDArray[np.float64]
                       ) -> NDArray[np.float64]:
    """Angle (deg) between the forearm direction(s) (n, 3) and the elbow-yaw axis (n, 3)."""
    return angle_between_deg(lower, axis)


# --- data ----------------------------------------------------------------------------------

def shoulder_features(stick: NDArray[np.float64]) -> NDArray[np.float64]:
    """Net 1's inputs (n, 3): the upper-arm unit direction."""
    return stick_directions(stick)[:, 0]


def elbow_features(stick: NDArray[np.float64], shoulder_rad: NDArray[np.float64]
                   ) -> NDArray[np.float64]:
    """Nets 2-3's inputs (n, 7): forearm direction, sin and cos of (pitch, roll)."""
    return np.concatenate([stick_directions(stick)[:, 1], np.sin(shoulder_rad),
                           np.cos(shoulder_rad)], axis=1)


@dataclass(frozen=True)
class TrainingData:
    """Joint vectors (radians) and their stick figures from the forward model, per split."""

    shoulder_train_q: NDArray[np.float64]
    shoulder_val_q: NDArray[np.float64]
    elbow_train_q: NDArray[np.float64]
    elbow_val_q: NDArray[np.float64]
    excluded_singular: int  # configurations dropped as (near) singular


def _non_singular(arm: Arm, q: NDArray[np.float64], margin_deg: float) -> NDArray[np.bool_]:
    d = stick_directions(arm.stick(q))
    ok = shoulder_singular_deg(arm, d[:, 0]) >= margin_deg - 1e-9
    axis = yaw_axis_from_joints(arm, q[:, :2])
    return ok & (elbow_singular_deg(axis, d[:, 1]) >= margin_deg - 1e-9)


def make_training_data(arm: Arm, workspace: Workspace, n_elbow: int = 4000,
                       n_shoulder_val: int = 200, val_fraction: float = 0.2,
                       singular_margin_deg: float = 2.0,
                       rng: np.random.Generator | None = None) -> TrainingData:
    """Net 1's grid (+ off-grid validation) and nets 2-3's random samples, non-singular."""
    rng = np.random.default_rng(0) if rng is None else rng
    if n_elbow < 10 or n_shoulder_val < 1 or not 0 < val_fraction < 1:
        raise BadInput("training needs n_elbow >= 10, n_shoulder_val >= 1, 0 < val_fraction < 1")
    grid = np.zeros((len(workspace.grid_rad()), 4))
    grid[:, :2] = workspace.grid_rad()
    grid[:, 3] = np.radians(workspace.elbow_roll_deg[1])  # the elbow does not matter to net 1
    val = workspace.sample_rad(n_shoulder_val, rng)
    elbow = workspace.sample_rad(n_elbow, rng)
    keep = [_non_singular(arm, q, singular_margin_deg) for q in (grid, val, elbow)]
    excluded = int(sum((~k).sum() for k in keep))
    elbow = elbow[keep[2]]
    n_val = max(1, int(round(val_fraction * len(elbow))))
    return TrainingData(shoulder_train_q=grid[keep[0]], shoulder_val_q=val[keep[1]],
                        elbow_train_q=elbow[n_val:], elbow_val_q=elbow[:n_val],
                        excluded_singular=excluded)


# --- the models ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Prediction:
    """Joints (N, 4) in radians (NaN rows for frames without a figure), and per frame which
    run-time singular rule fired."""

    q: NDArray[np.float64]
    shoulder_singular: NDArray[np.bool_]
    elbow_singular: NDArray[np.bool_]


def check_sticks(stick: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Validate stick figures (N, 4) or (4,); returns them as (N, 4) and which rows are present.

    A row of NaN is a frame without a perceived figure; a partly NaN row or an infinite value
    is a BadInput.
    """
    s = np.asarray(stick, dtype=float)
    if s.ndim == 1:
        s = s[None, :]
    if s.ndim != 2 or s.shape[1] != 4:
        raise BadInput(f"stick figures are (N, 4) arrays (r1, q1, r2, q2), got shape {s.shape}")
    return s, present_rows(s, "stick figure")


class InverseModels:
    """The thesis's hierarchy of inverse networks for one robot arm (scikit-learn conventions).

    Parameters
    ----------
    robot, arm : which arm (``load_robot(robot).arm(arm)``).
    hidden : hidden neurons of (shoulder, elbow yaw, elbow roll) nets.
    n_elbow_samples : random joint vectors for nets 2-3 (before the validation split).
    max_iter, patience : LM iterations at most, and early-stopping patience.
    singular_margin_deg : training data keep this far from singular directions.
    singular_deg : at run time, frames nearer than this to a singular direction are perturbed.
    seed : seeds the data and the initial weights.
    workspace : the data's joint box; None = `default_workspace`.

    Attributes (after `fit`)
    ------------------------
    nets_ : dict name -> fitted `TanhMLP` (``NET_NAMES``).
    training_time_s_ : wall time of the three LM runs.
    n_train_, n_val_ : samples per net.
    trained_at_ : ISO UTC date of training.
    """

    def __init__(self, robot: str = "nao", arm: str = "right",
                 hidden: tuple[int, int, int] = (40, 50, 40), n_elbow_samples: int = 4000,
                 max_iter: int = 300, patience: int = 30, singular_margin_deg: float = 2.0,
                 singular_deg: float = 1.0, seed: int = 0,
                 workspace: Workspace | None = None) -> None:
        self.robot = robot
        self.arm = arm
        self.hidden = hidden
        self.n_elbow_samples = n_elbow_samples
        self.max_iter = max_iter
        self.patience = patience
        self.singular_margin_deg = singular_margin_deg
        self.singular_deg = singular_deg
        self.seed = seed
        self.workspace = workspace

    # -- helpers --
    def arm_model(self) -> Arm:
        """The robot arm these models are for (loaded once, then kept)."""
        cached = getattr(self, "_arm_cache", None)
        if cached is None or cached[0] != (self.robot, self.arm):
            cached = ((self.robot, self.arm), load_robot(self.robot).arm(self.arm))
            self._arm_cache = cached
        return cached[1]

    def resolved_workspace(self) -> Workspace:
        """``workspace``, or the arm's `default_workspace` when it is None."""
        return self.workspace if self.workspace is not None else default_workspace(self.arm_model())

    def _seeds(self) -> list[int]:
        return [int(s) for s in np.random.SeedSequence(int(self.seed)).generate_state(4)]

    def make_data(self) -> TrainingData:
        """The training data these hyperparameters and this seed define."""
        return make_training_data(self.arm_model(), self.resolved_workspace(),
                                  n_elbow=self.n_elbow_samples,
                                  singular_margin_deg=self.singular_margin_deg,
                                  rng=np.random.default_rng(self._seeds()[0]))

    def fit(self, data: TrainingData | None = None, progress: bool = False) -> InverseModels:
        """Train the three nets by LM on ``data`` (default: `make_data`); returns self."""
        from tqdm import tqdm

        arm = self.arm_model()
        data = self.make_data() if data is None else data
        if len(self.hidden) != 3 or min(self.hidden) < 1:
            raise BadInput(f"hidden needs three positive sizes, got {self.hidden}")
        seeds = self._seeds()
        sets = {}
        for split, q in (("train", data.shoulder_train_q), ("val", data.shoulder_val_q)):
            sets["shoulder", split] = (shoulder_features(arm.stick(q)), np.degrees(q[:, :2]))
        for split, q in (("train", data.elbow_train_q), ("val", data.elbow_val_q)):
            x = elbow_features(arm.stick(q), q[:, :2])
            sets["elbow_yaw", split] = (x, np.degrees(q[:, 2]))
            sets["elbow_roll", split] = (x, np.degrees(q[:, 3]))
        nets: dict[str, TanhMLP] = {}
        t0 = time.perf_counter()
        bar = tqdm(total=3 * int(self.max_iter), desc="inverse nets", unit="it",
                   disable=not progress, leave=False, mininterval=0.5)
        try:
            with threadpool_limits(limits=1):  # BLAS threads only fight on small matrices
                for k, name in enumerate(NET_NAMES):
                    done = [0]

                    def tick(it: int, tr: float, va: float, _done: list[int] = done,
                             _name: str = name) -> None:
                        bar.update(it - _done[0])
                        _done[0] = it
                        bar.set_postfix_str(f"{_name}: train {tr:.3f}° val {va:.3f}°",
                                            refresh=False)

                    net = TanhMLP(n_hidden=int(self.hidden[k]), max_iter=self.max_iter,
                                  patience=self.patience, seed=seeds[k + 1])
                    xt, yt = sets[name, "train"]
                    xv, yv = sets[name, "val"]
                    nets[name] = net.fit(xt, yt, xv, yv, callback=tick)
                    bar.update(int(self.max_iter) - done[0])
        finally:
            bar.close()
        self.training_time_s_ = time.perf_counter() - t0
        self.nets_ = nets
        self.n_train_ = {n: len(sets[n, "train"][0]) for n in NET_NAMES}
        self.n_val_ = {n: len(sets[n, "val"][0]) for n in NET_NAMES}
        self.excluded_singular_ = data.excluded_singular
        self.trained_at_ = datetime.datetime.now(datetime.UTC).isoformat(
            timespec="seconds")
        return self

    def _check_fitted(self) -> None:
        if not hasattr(self, "nets_"):
            raise RuntimeError("these inverse models are not trained: call fit or load")

    def predict(self, stick: ArrayLike, previous: ArrayLike | None = None) -> NDArray[np.float64]:
        """Stick figures (N, 4), frames in order -> joints (N, 4) in radians, within the limits.

        Rows of NaN (no figure) give NaN joints. ``previous`` (4,) are the joints before the
        first frame (used only if it is near a singular configuration).
        """
        return self.predict_details(stick, previous).q

    def predict_details(self, stick: ArrayLike, previous: ArrayLike | None = None
                        ) -> Prediction:
        """As `predict`, with the frames where the run-time singular rule fired."""
        self._check_fitted()
        s, present = check_sticks(stick)
        arm = self.arm_model()
        lim = arm.limits
        n = len(s)
        q = np.full((n, 4), np.nan)
        sh = np.zeros(n, dtype=bool)
        el = np.zeros(n, dtype=bool)
        idx = np.flatnonzero(present)
        if idx.size == 0:
            return Prediction(q, sh, el)
        prev = None if previous is None else arm.check(previous).reshape(4).copy()
        sv = s[idx]
        d = stick_directions(sv)
        # net 1, then the run-time rule for the shoulder, frame by frame
        shoulder = np.radians(self.nets_["shoulder"].predict(d[:, 0]))
        near = shoulder_singular_deg(arm, d[:, 0]) < self.singular_deg
        # singular roll: the upper arm along the pitch axis (from the closed form's δ)
        delta = ClosedFormInverse(arm).delta
        roll_sing = np.copysign(np.pi / 2, lim[1].mean()) - delta
        one = np.radians(1.0)
        for i in range(len(idx)):
            has_prev = i > 0 or prev is not None
            if near[i] and has_prev:
                if i > 0:
                    last_pitch, last_roll = shoulder[i - 1, 0], shoulder[i - 1, 1]
                else:
                    assert prev is not None  # has_prev
                    last_pitch, last_roll = prev[0], prev[1]
                shoulder[i, 0] = last_pitch  # undefined here: keep it
                side = np.sign(last_roll - roll_sing) or 1.0
                shoulder[i, 1] = roll_sing + side * one  # 1° off the pitch axis
                sh[idx[i]] = True
            shoulder[i] = np.clip(shoulder[i], lim[:2, 0], lim[:2, 1])
        # nets 2-3 on the final shoulder, then the rule for the elbow
        x = elbow_features(sv, shoulder)
        yaw = np.radians(self.nets_["elbow_yaw"].predict(x)[:, 0])
        eroll = np.radians(self.nets_["elbow_roll"].predict(x)[:, 0])
        axis = yaw_axis_from_figure(d[:, 0], shoulder[:, 0], delta)
        near_el = elbow_singular_deg(axis, d[:, 1]) < self.singular_deg
        elbow_sign = 1.0 if lim[3].mean() > 0 else -1.0
        for i in range(len(idx)):
            if near_el[i] and (i > 0 or prev is not None):
                if i > 0:
                    yaw[i] = yaw[i - 1]  # undefined here: keep it
                else:
                    assert prev is not None
                    yaw[i] = prev[2]
                eroll[i] = elbow_sign * one  # the forearm 1° off the yaw axis
                el[idx[i]] = True
            yaw[i] = np.clip(yaw[i], lim[2, 0], lim[2, 1])
            eroll[i] = np.clip(eroll[i], lim[3, 0], lim[3, 1])
        q[idx] = np.column_stack([shoulder, yaw, eroll])
        return Prediction(q, sh, el)

    # -- learning curves and metadata --
    @property
    def learning_curves(self) -> dict[str, tuple[NDArray, NDArray, int]]:
        """name -> (train RMS per iteration, validation RMS per iteration, kept iteration)."""
        self._check_fitted()
        return {k: (v.train_rms_, v.val_rms_, v.best_iter_) for k, v in self.nets_.items()}

    def metadata(self) -> dict[str, Any]:
        self._check_fitted()
        arm = self.arm_model()
        return {
            "format": FORMAT, "format_version": FORMAT_VERSION,
            "robot": arm.robot.name, "robot_requested": self.robot, "arm": self.arm,
            "joint_names": list(arm.joint_names), "encoding": ENCODING,
            "layers": {name: [net.n_in_, int(net.n_hidden), net.n_out_]
                       for name, net in self.nets_.items()},
            "hyperparameters": {"hidden": list(self.hidden),
                                "n_elbow_samples": self.n_elbow_samples,
                                "max_iter": self.max_iter, "patience": self.patience,
                                "singular_margin_deg": self.singular_margin_deg,
                                "singular_deg": self.singular_deg, "seed": self.seed},
            "workspace": asdict(self.resolved_workspace()),
            "grid": {"shoulder_points": self.n_train_["shoulder"], "step_deg":
                     self.resolved_workspace().step_deg},
            "n_train": self.n_train_, "n_val": self.n_val_,
            "excluded_singular": self.excluded_singular_,
            "trained_at": self.trained_at_, "training_time_s": round(self.training_time_s_, 3),
            "errors_deg": {name: {"train_rms": float(net.train_rms_[net.best_iter_]),
                                  "val_rms": float(net.val_rms_[net.best_iter_]),
                                  "best_iter": net.best_iter_, "stop": net.stop_reason_}
                           for name, net in self.nets_.items()},
        }

    # -- files: .npz of arrays + JSON metadata, no pickle --
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the models to ``path`` (.npz: weights, scalers, curves, JSON metadata)."""
        meta = self.metadata()
        arrays: dict[str, NDArray] = {
            "metadata_json": np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)}
        for name, net in self.nets_.items():
            for key, value in net.to_arrays().items():
                arrays[f"{name}.{key}"] = np.asarray(value, dtype=float)
        out = Path(path)
        buf = io.BytesIO()
        # numpy's stubs let a ** mapping reach savez's allow_pickle; the keys are array names
        np.savez(buf, **cast(dict[str, Any], arrays))
        tmp = out.with_name(out.name + ".tmp")
        tmp.write_bytes(buf.getvalue())
        os.replace(tmp, out)
        return out

    @classmethod
    def load(cls, path: str | os.PathLike[str], robot: str | None = None,
             arm: str | None = None) -> InverseModels:
        """Read models written by `save`; ``robot``/``arm``, if given, must match the file's."""
        p = Path(path)
        if not p.is_file():
            raise BadInput(f"{p}: no such inverse-model file")
        try:
            with np.load(p, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
            raise BadInput(f"{p}: not a readable inverse-model file ({exc})") from None
        if "metadata_json" not in arrays:
            raise BadInput(f"{p}: not an inverse-model file (no metadata)")
        try:
            meta = json.loads(arrays["metadata_json"].tobytes().decode())
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise BadInput(f"{p}: corrupt metadata ({exc})") from None
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            raise BadInput(f"{p}: not an inverse-model file (format {meta.get('format')!r})"
                           if isinstance(meta, dict) else f"{p}: corrupt metadata")
        if meta.get("format_version") != FORMAT_VERSION:
            raise BadInput(f"{p}: inverse-model format version {meta.get('format_version')!r}, "
                           f"this program reads version {FORMAT_VERSION}; retrain the models")
        try:
            file_robot, file_arm = meta["robot"], meta["arm"]
            requested = cast(str, meta.get("robot_requested", file_robot))
            hp = meta["hyperparameters"]
            layers = meta["layers"]
            arm_obj = load_robot(file_robot).arm(file_arm)
            if robot is not None and load_robot(robot).name != file_robot:
                raise BadInput(f"{p}: the models are for {file_robot}, not {robot}")
            if arm is not None and arm != file_arm:
                raise BadInput(f"{p}: the models are for the {file_arm} arm, not {arm}")
            if list(arm_obj.joint_names) != meta["joint_names"]:
                raise BadInput(f"{p}: joint names {meta['joint_names']} do not match "
                               f"{file_robot}'s {list(arm_obj.joint_names)}")
            ws = meta["workspace"]
            model = cls(robot=requested, arm=file_arm, hidden=tuple(hp["hidden"]),
                        n_elbow_samples=hp["n_elbow_samples"], max_iter=hp["max_iter"],
                        patience=hp["patience"], singular_margin_deg=hp["singular_margin_deg"],
                        singular_deg=hp["singular_deg"], seed=hp["seed"],
                        workspace=Workspace(**cast(dict[str, Any], {
                            k: tuple(v) if isinstance(v, list) else v for k, v in ws.items()})))
            nets = {}
            for name in NET_NAMES:
                n_in, n_hidden, n_out = (int(v) for v in layers[name])
                a = {k.split(".", 1)[1]: v for k, v in arrays.items()
                     if k.startswith(name + ".")}
                errs = meta["errors_deg"][name]
                nets[name] = TanhMLP.from_arrays(a, n_hidden, n_in, n_out,
                                                 best_iter=int(errs["best_iter"]),
                                                 stop_reason=str(errs["stop"]))
            model.nets_ = nets
            model.training_time_s_ = float(meta["training_time_s"])
            model.n_train_, model.n_val_ = dict(meta["n_train"]), dict(meta["n_val"])
            model.excluded_singular_ = int(meta["excluded_singular"])
            model.trained_at_ = str(meta["trained_at"])
        except BadInput as exc:
            msg = str(exc)
            raise BadInput(msg if msg.startswith(str(p)) else f"{p}: {msg}") from None
        except (KeyError, TypeError, ValueError) as exc:
            raise BadInput(f"{p}: incomplete or corrupt inverse-model file ({exc!r})") from None
        return model


def train_inverse_models(robot: str = "nao", arm: str = "right", seed: int = 0,
                         progress: bool = True, plot_dir: str | os.PathLike[str] | None = None,
                         **hyperparameters: Any) -> InverseModels:
    """Train the default inverse models (tqdm progress on stderr); with ``plot_dir``, write
    ``learning_curves.png`` there. Extra keyword arguments go to `InverseModels`."""
    models = InverseModels(robot=robot, arm=arm, seed=seed, **hyperparameters).fit(
        progress=progress)
    if plot_dir is not None:
        from robotlib.inverse.plots import plot_learning_curves

        out = Path(plot_dir)
        out.mkdir(parents=True, exist_ok=True)
        plot_learning_curves(models, out / "learning_curves.png")
    return models


# --- evaluation ------------------------------------------------------------------------------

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
    q = q[_non_singular(arm, q, models.singular_margin_deg)]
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
                               random_state=models._seeds()[k + 1])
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

"""The thesis's learned inverse models: stick figure -> four arm joints (section 4.6.2, Fig. 4.17).

A hierarchy of three one-hidden-layer tanh networks (`robotlib.inverse.mlp`) trained by
Levenberg–Marquardt (`robotlib.inverse.lm`) on the robot's forward model: net 1 (shoulder,
40 hidden neurons as the thesis), upper-arm direction -> shoulder pitch and roll; nets 2 and 3
(elbow yaw, 50; elbow roll, 40), forearm direction and net 1's joints -> one elbow joint each.
`InverseModels` follows the scikit-learn conventions (`fit` makes its own data; `predict`);
its docstring says how the inputs are encoded, the workspace it is trained on, the singular
configurations and the validation. `robotlib.inverse.nets_file` saves and loads it. Its
training time and accuracy are in the README (measured figures).
"""

from __future__ import annotations

import datetime
import os
import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from threadpoolctl import threadpool_limits

from robotlib.common.errors import BadInput
from robotlib.inverse.closed_form import ClosedFormInverse
from robotlib.inverse.features import (
    check_sticks,
    elbow_features,
    elbow_singular_deg,
    shoulder_features,
    shoulder_singular_deg,
    yaw_axis_from_figure,
)
from robotlib.inverse.mlp import TanhMLP
from robotlib.inverse.training_data import TrainingData, make_training_data
from robotlib.inverse.workspace import Workspace, default_workspace
from robotlib.robots import Arm, load_robot
from vision.stick_figure import stick_directions

FORMAT = "robotlib-inverse-nets"
FORMAT_VERSION = 1
NET_NAMES = ("shoulder", "elbow_yaw", "elbow_roll")
ENCODING = ("net 1 input: upper-arm unit direction (x, y, z) in V; nets 2-3 input: forearm unit "
            "direction (x, y, z) in V, sin and cos of shoulder pitch and roll; outputs in "
            "degrees; inputs standardised per feature, outputs by one scale per net")


@dataclass(frozen=True)
class Prediction:
    """Joints (N, 4) in radians (NaN rows for frames without a figure), and per frame which
    run-time singular rule fired."""

    q: NDArray[np.float64]
    shoulder_singular: NDArray[np.bool_]
    elbow_singular: NDArray[np.bool_]


class InverseModels:
    """The thesis's hierarchy of inverse networks for one robot arm (scikit-learn conventions).

    **Encoding.** A segment's (r, q) enters as its unit direction vector in V (DESIGN.md §4,
    ``vision.stick_figure.stick_directions``), three numbers with no wrap at ±180° and no pole
    where r is undefined (q = ±90°). The shoulder joints enter nets 2 and 3 as sin and cos.
    Inputs are standardised per feature and outputs (degrees) by one shared scale per net; the
    scalers are stored with the weights. At run time nets 2 and 3 take net 1's outputs.

    **Workspace (our conventions, not the thesis's numbers).** The thesis's grid (pitch
    -120..-60°, roll -88..-2°) is in its own DH convention: in NAOqi's, pitch -90° points the
    arm straight up, so that grid is the arm raised overhead, which no drawing uses. The
    demonstrator draws on a board to their front right (``robotlib.motion.figures.Board``), the
    upper arm pointing forwards, outwards and down. The closed form on the default scripted
    figures needs shoulder pitch 7..49°, roll -47..-29°, elbow yaw 80..102° and elbow roll
    14..77° on V3.2 (pitch -21..62° and roll -47..-14° for figure centres within ±0.1 m). So
    net 1's grid is 21 × 29 = 609 combinations at 3° steps: pitch 0..60° and roll from -88°
    (V3.2, as the thesis; on V5 from its limit, -76°) upwards. Nets 2 and 3 use random joint
    vectors: the shoulder uniform in net 1's box, elbow yaw uniform in 0..119.5° (where the
    forearm bends up and inwards towards a board) and elbow roll from 10° to its upper limit.
    tests/test_inverse_nets.py checks that the default figures stay inside this box.

    **Singular configurations (4.6.2.2, DESIGN.md §7).** The shoulder pitch is undefined when
    the upper arm lies along the pitch axis (y); the elbow yaw when the forearm lies along the
    yaw axis (elbow roll 0). Training data keep ``singular_margin_deg`` away from both. At run
    time `predict` handles a frame within ``singular_deg`` (1°, the closed form's threshold) of
    one: the undefined joint keeps its previous value, and the arm is perturbed to lie 1° off
    the singular direction, on the previous frame's side (our reading of "perturbed by one
    degree to their previous level").

    **Validation.** Net 1 trains on its 609-point grid and validates on 200 random
    configurations off the grid (a split of the grid only checks grid points, and LM fits bumps
    between them); nets 2 and 3 split their 4000 random samples 80/20. Training keeps the
    weights of the best validation error (early stopping, ``patience`` iterations, at most
    ``max_iter``).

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

    def seeds(self) -> list[int]:
        """The four seeds drawn from ``seed``: the training data's, then one per net."""
        return [int(s) for s in np.random.SeedSequence(int(self.seed)).generate_state(4)]

    def make_data(self) -> TrainingData:
        """The training data these hyperparameters and this seed define."""
        return make_training_data(self.arm_model(), self.resolved_workspace(),
                                  n_elbow=self.n_elbow_samples,
                                  singular_margin_deg=self.singular_margin_deg,
                                  rng=np.random.default_rng(self.seeds()[0]))

    def fit(self, data: TrainingData | None = None, progress: bool = False) -> InverseModels:
        """Train the three nets by LM on ``data`` (default: `make_data`); returns self."""
        from tqdm import tqdm

        arm = self.arm_model()
        data = self.make_data() if data is None else data
        if len(self.hidden) != 3 or min(self.hidden) < 1:
            raise BadInput(f"hidden needs three positive sizes, got {self.hidden}")
        seeds = self.seeds()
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


#: The plot written to a --report folder.
REPORT_FILES = ("learning_curves.png",)


def train_inverse_models(robot: str = "nao", arm: str = "right", seed: int = 0,
                         progress: bool = True, plot_dir: str | os.PathLike[str] | None = None,
                         **hyperparameters: Any) -> InverseModels:
    """Train the default inverse models (tqdm progress on stderr); with ``plot_dir``, write
    ``learning_curves.png`` there. Extra keyword arguments go to `InverseModels`."""
    models = InverseModels(robot=robot, arm=arm, seed=seed, **hyperparameters).fit(
        progress=progress)
    if plot_dir is not None:
        from robotlib.common.output_files import staged_outputs
        from robotlib.inverse.learning_plots import plot_learning_curves

        # checked by the command before training (its --force)
        with staged_outputs(plot_dir, REPORT_FILES, force=True, what="--report") as staging:
            plot_learning_curves(models, staging.path / "learning_curves.png")
    return models

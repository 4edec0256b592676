"""The MSI plugin: the board, the true target and the inferred target over time, from the output
folder of ``robotlib msi --out DIR`` (thesis §2.4.1, §4.4; DESIGN.md §13).

One trial (option ``trial=K``; default the run's animated trial, else 0): on the left the board
(1.0 m x 0.6 m in the default world) with the blue targets, the true one ringed green, the
actor's true hand path (green), what the watcher saw of it (red dots, with noise) and its
inference (orange: the named target for the exhaustive search, the estimate's path for the
stochastic one), up to the cursor; on the right the inference against the steps observed (the
named target's index beside the true one, or the estimate's distance from the true target with
the tolerance that counts as correct), and below it the share of all trials correct against the
fraction of the movement observed (metrics.json's curve). It reads ``series.json`` (format in
robotlib/msi/series.py); ``station render --at T`` puts the cursor at step T.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from robotlib.common.errors import BadInput
from station import draw
from station.plugins import ResultPlugin, View

TARGET = (40, 90, 230)
TRUE = (0, 160, 0)
OBSERVED = (220, 60, 60)
GUESS = (255, 140, 0)


def _points(trial: dict[str, Any], key: str, n: int | None) -> np.ndarray:
    try:
        a = np.asarray(trial[key], float)
    except (KeyError, TypeError, ValueError):
        raise BadInput(f"series.json: a trial's {key} is missing or not numeric") from None
    if a.ndim != 2 or a.shape[1] != 2 or (n is not None and len(a) != n) or \
            not np.all(np.isfinite(a)):
        raise BadInput(f"series.json: a trial's {key} must be finite [x, y] points"
                       + (f", {n} of them" if n is not None else ""))
    return a


class Msi(ResultPlugin):
    name = "msi"
    title = "MSI: the board, the true target, the inferred target over time"
    result_file = "series.json"
    result_format = "imitation.msi-series/1"
    produced_by = "robotlib msi --out DIR"

    def setup(self) -> None:
        self.trial: dict[str, Any] | None = None
        self.run: dict[str, Any] = {}

    def load(self, data: dict[str, Any], folder: Path) -> None:
        trials = data.get("trials")
        if not isinstance(trials, list) or not trials:
            raise BadInput("series.json: no trials")
        raw = self.options.get("trial")
        default = data.get("animated_trial")
        k = default if isinstance(default, int) and 0 <= default < len(trials) else 0
        if raw is not None:
            try:
                k = int(raw)
            except ValueError:
                raise BadInput(f"option trial must be an integer, got {raw!r}") from None
            if not 0 <= k < len(trials):
                raise BadInput(f"option trial: the run has trials 0..{len(trials) - 1}, got {k}")
        tr = trials[k]
        if not isinstance(tr, dict):
            raise BadInput("series.json: a trial is an object")
        n = tr.get("n_steps")
        if not isinstance(n, int) or not 0 <= n <= 100_000:
            raise BadInput("series.json: a trial's n_steps must be a step count")
        targets = _points(tr, "targets_m", None)
        true = tr.get("true_index")
        if not isinstance(true, int) or not 0 <= true < len(targets):
            raise BadInput("series.json: true_index must index the targets")
        gi = tr.get("guess_index")
        if gi is not None:
            gi = np.asarray(gi)
            if gi.shape != (n + 1,) or gi.dtype.kind not in "iu" or \
                    (len(gi) and not (0 <= gi.min() and gi.max() < len(targets))):
                raise BadInput("series.json: guess_index must index the targets, per step")
        correct = np.asarray(tr.get("correct"))
        if correct.shape != (n + 1,) or correct.dtype != bool:
            raise BadInput("series.json: correct must be n_steps + 1 booleans")
        board = np.asarray(data.get("board_size_m"), float)
        if board.shape != (2,) or not np.all(np.isfinite(board)) or np.any(board <= 0):
            raise BadInput("series.json: board_size_m must be [width, height] > 0")
        tol = data.get("tolerance_m", 0.0)
        self.trial = {"index": k, "n": n, "targets": targets, "true": true,
                      "hand": _points(tr, "hand_m", n + 1),
                      "observed": _points(tr, "observed_m", n + 1),
                      "guess": _points(tr, "guess_m", n + 1), "guess_index": gi,
                      "correct": correct}
        curve = data.get("curve") or {}
        self.run = {"search": str(data.get("search", "?")), "board": board,
                    "tolerance": float(tol) if isinstance(tol, int | float) else 0.0,
                    "noise": data.get("noise_m"), "n_trials": len(trials),
                    "fraction": np.asarray(curve.get("fraction_observed", []), float),
                    "share": np.asarray(curve.get("share_correct", []), float),
                    "bases": [np.asarray(data.get(k, [np.nan, np.nan]), float)
                              for k in ("actor_base_m", "watcher_base_m")]}

    @property
    def n_steps(self) -> int:
        return 0 if self.trial is None else self.trial["n"] + 1

    def render(self) -> View:
        tr, run = self.trial, self.run
        if tr is None:
            return View(draw.placeholder(900, 400, "no MSI series loaded"), "no series")
        n = (self.cursor or tr["n"] + 1) - 1  # the last step shown
        w, h = run["board"]
        img = draw.canvas(560, 1000)
        true_xy = tr["targets"][tr["true"]]
        border = np.array([[0, 0], [w, 0], [w, h], [0, h], [0, 0]], float)
        series = [draw.Series(border[:, 0], border[:, 1], (120, 120, 120), "board"),
                  draw.Series(tr["targets"][:, 0], tr["targets"][:, 1], TARGET, "targets",
                              marker=True, marker_px=6),
                  draw.Series([true_xy[0]], [true_xy[1]], TRUE, "true target", marker=True,
                              marker_px=10),
                  draw.Series(tr["observed"][: n + 1, 0], tr["observed"][: n + 1, 1], OBSERVED,
                              "observed hand", marker=True, marker_px=2),
                  draw.Series(tr["hand"][: n + 1, 0], tr["hand"][: n + 1, 1], TRUE,
                              "actor's hand", thickness=2)]
        if tr["guess_index"] is None:
            g = tr["guess"][: n + 1]
            series.append(draw.Series(g[:, 0], g[:, 1], GUESS, "inferred target", thickness=1))
        g_now = tr["guess"][n]
        series.append(draw.Series([g_now[0]], [g_now[1]], GUESS, "inferred now", marker=True,
                                  marker_px=5))
        for base, label in zip(run["bases"], ("actor", "watcher"), strict=True):
            if np.all(np.isfinite(base)):
                series.append(draw.Series([base[0]], [base[1]], (0, 0, 0), f"{label} base",
                                          marker=True, marker_px=4))
        draw.plot(img, (0, 0, 520, 540), series, title=f"trial {tr['index']}: the board",
                  xlabel="x (m)", ylabel="y (m)", equal_aspect=True,
                  xlim=(-0.05, w + 0.05), ylim=(-0.3, max(h, 0.9) + 0.05))
        steps = np.arange(n + 1)
        if tr["guess_index"] is not None:
            gi = tr["guess_index"][: n + 1]
            k = len(tr["targets"])
            right = [draw.Series(steps, np.full(n + 1, tr["true"]), TRUE, "true target",
                                 thickness=2),
                     draw.Series(steps, gi, GUESS, "inferred target", marker=True,
                                 marker_px=3)]
            draw.plot(img, (530, 0, 470, 270), right, title="inferred target over time",
                      xlabel="steps observed", ylabel="target",
                      xlim=(0, max(1, tr["n"])), ylim=(-0.5, k - 0.5))
        else:
            dist = np.hypot(*(tr["guess"][: n + 1] - true_xy).T)
            right = [draw.Series(steps, dist, GUESS, "estimate - true target", thickness=2),
                     draw.Series([0, max(1, tr["n"])], [run["tolerance"]] * 2, TRUE,
                                 "tolerance (correct below)")]
            draw.plot(img, (530, 0, 470, 270), right, title="inferred target over time",
                      xlabel="steps observed", ylabel="m", xlim=(0, max(1, tr["n"])))
        if len(run["fraction"]) and len(run["fraction"]) == len(run["share"]):
            curve = [draw.Series(run["fraction"], run["share"], (0, 0, 0),
                                 f"share of {run['n_trials']} trials correct", thickness=2)]
            draw.plot(img, (530, 275, 470, 265), curve, title="all trials",
                      xlabel="fraction of the movement observed", ylabel="share",
                      xlim=(0, 1), ylim=(0, 1.05))
        ok = bool(tr["correct"][n])
        named = (f"target {int(tr['guess_index'][n])}" if tr["guess_index"] is not None
                 else f"({g_now[0]:.2f}, {g_now[1]:.2f}) m")
        line = (f"{run['search']} search, trial {tr['index']}: step {n} of {tr['n']} "
                f"({n / max(1, tr['n']):.0%} observed): inferred {named}, true target "
                f"{tr['true']}: {'correct' if ok else 'wrong'}")
        draw.text(img, line[:130], (8, 555), 0.42)
        return View(img, line)

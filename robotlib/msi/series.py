"""The trials of an MSI run as a small JSON file (``series.json``).

`robotlib msi --out DIR` writes it beside metrics.json (`to_series`) so that other tools (the
station's ``msi`` plugin) can show the board, the true target and the inferred target over time
without re-running the trials. Format ``imitation.msi-series/1``, metres in the world frame of
robotlib/msi/world.py, one step per visual frame; `to_series` has the layout. At most
`MAX_TRIALS` trials are kept (the first ones), so that the file stays small.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from robotlib.msi.experiment import MsiConfig, TrialResult

FORMAT = "imitation.msi-series/1"
FILE_NAME = "series.json"
MAX_TRIALS = 200


def _r(a: Any) -> Any:
    return np.round(np.asarray(a, float), 5).tolist()


def to_series(results: Sequence[TrialResult], cfg: MsiConfig, metrics: dict[str, Any]
              ) -> dict[str, Any]:
    """The JSON-ready trials of a run: metres, the board spanning x 0..width, y 0..height.

    The layout::

        {"format": "imitation.msi-series/1", "search": "exhaustive" | "sgd", "noise_m": ...,
         "board_size_m": [w, h], "tolerance_m": ..., "actor_base_m": [x, y],
         "watcher_base_m": [x, y], "animated_trial": K or null,
         "curve": {"fraction_observed": [...], "share_correct": [...]},  (metrics.json's)
         "trials": [{"targets_m": [[x, y], ...], "true_index": i, "n_steps": n,
                     "hand_m": [[x, y]] (n+1)      the actor's true hand
                     "observed_m": [[x, y]] (n+1)  what the watcher saw (with noise)
                     "guess_m": [[x, y]] (n+1)     its inference after each observation
                     "guess_index": [i] (n+1) or null (exhaustive search only)
                     "correct": [bool] (n+1)}, ...]}
    """
    lay = cfg.layout
    trials = []
    for tr in results[:MAX_TRIALS]:
        n = tr.n_steps
        hand = lay.actor_base.to_parent(tr.movement.hand_m[: n + 1])
        trials.append({
            "targets_m": _r(tr.scene.targets_m), "true_index": int(tr.scene.true_index),
            "n_steps": int(n), "hand_m": _r(hand), "observed_m": _r(tr.observed_m),
            "guess_m": _r(tr.guess_m),
            "guess_index": None if tr.guess_index is None else
            [int(i) for i in np.asarray(tr.guess_index)],
            "correct": [bool(c) for c in np.asarray(tr.correct)]})
    curve = metrics.get("inference_curve") or {}
    return {
        "format": FORMAT, "search": cfg.search, "noise_m": float(cfg.noise_m),
        "board_size_m": [float(v) for v in lay.board_size_m],
        "tolerance_m": float(cfg.tolerance_fraction * cfg.board_width_m),
        "actor_base_m": [float(lay.actor_base.x_m), float(lay.actor_base.y_m)],
        "watcher_base_m": [float(lay.watcher_base.x_m), float(lay.watcher_base.y_m)],
        "animated_trial": metrics.get("animated_trial"),
        "curve": {k: curve[k] for k in ("fraction_observed", "share_correct") if k in curve},
        "trials": trials,
    }


__all__ = ["FILE_NAME", "FORMAT", "MAX_TRIALS", "to_series"]

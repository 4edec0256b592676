"""The time series of a fuzzy-imitation run, as a small JSON file (``series.json``).

`robotlib fuzzy --out DIR` writes it beside metrics.json (`to_series`, then ``FILE_NAME``) so
that other tools (the station's ``fuzzy`` plugin, thesis Fig. 4.11) can show the run without
re-running it. The format (``FORMAT``) is in `to_series`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robotlib.fuzzy.experiment import FuzzyResult
from robotlib.fuzzy.membership import SET_NAMES, fuzzify_joints

FORMAT = "imitation.fuzzy-series/1"
FILE_NAME = "series.json"


def _r(a: Any, digits: int = 5) -> Any:
    return np.round(np.asarray(a, float), digits).tolist()


def to_series(result: FuzzyResult) -> dict[str, Any]:
    """The JSON-ready time series of a run.

    Format ``imitation.fuzzy-series/1``, angles in radians, memberships in [0, 1]::

        {"format": "imitation.fuzzy-series/1", "actor": ..., "imitator": ...,
         "labels": ["J1", "J2", "J3"], "actor_joints": [...], "imitator_joints": [...],
         "reversed": [false, ...], "set_names": ["low", ..., "high"],
         "actor_limits_rad": [[lo, hi], ...], "imitator_limits_rad": [[lo, hi], ...],
         "dt_s": 0.04, "t_s": [T],
         "actor_rad": [T][3]        the actor's mapped joints, in its own range
         "expected_rad": [T][3]     the same mapped onto the imitator's range
         "target_rad": [T][3]       the imitator's commands (defuzzified perceived memberships)
         "measured_rad": [T][3]     the imitator's measured joints
         "actor_membership": [T][3][5]      the actor's true memberships (of actor_rad)
         "perceived_membership": [T][3][5]  the imitator's networks' estimate of them
         "rms_fraction": {"J1": ..., ...}}
    """
    sc = result.scene
    n = len(sc.actor_joints)
    actor = np.asarray(result.actor_q_rad)[:, :n]
    mu_actor = fuzzify_joints(actor, sc.actor_limits_rad)
    mu_pred = result.membership_pred
    t = np.arange(len(result.measured_q_rad)) * result.dt_s
    return {
        "format": FORMAT, "actor": sc.actor, "imitator": sc.imitator,
        "labels": list(sc.labels), "actor_joints": list(sc.actor_joints),
        "imitator_joints": list(sc.imitator_joints),
        "reversed": [bool(r) for r in sc.reversed_], "set_names": list(SET_NAMES),
        "actor_limits_rad": _r(sc.actor_limits_rad), "imitator_limits_rad":
            _r(sc.imitator_limits_rad),
        "dt_s": float(result.dt_s), "t_s": _r(t, 4),
        "actor_rad": _r(actor), "expected_rad": _r(result.expected_q_rad),
        "target_rad": _r(result.target_q_rad), "measured_rad": _r(result.measured_q_rad),
        "actor_membership": _r(mu_actor, 4),
        "perceived_membership": None if mu_pred is None else _r(np.clip(mu_pred, 0, 1), 4),
        "rms_fraction": dict(result.metrics.get("rms_fraction", {})),
    }


__all__ = ["FILE_NAME", "FORMAT", "to_series"]

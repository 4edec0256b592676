"""The fuzzy plugin: thesis Fig. 4.11 from the output folder of ``robotlib fuzzy --out DIR``.

Per imitator joint (rows J1, J2, J3): on the left, the joints over time in degrees: the actor's
joint mapped onto the imitator's range (blue, the thesis's "actual arm movements"), the
imitator's measured joint (red) and its command (grey); on the right, the membership activations
over time as a heat map, five rows (the fuzzy sets, low at the bottom) for the actor's true
memberships above five for the imitator's perception of them (its 15 networks' outputs), white
0 to black 1. The text gives the RMS tracking error per joint as a fraction of its range
(DESIGN.md §12). It reads ``series.json`` (format in robotlib/fuzzy/series.py).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from station import draw
from station.plugins import ResultPlugin, View

ACTOR = (40, 90, 220)
IMITATOR = (220, 40, 40)
TARGET = (150, 150, 150)


def _array(data: dict[str, Any], key: str, shape: tuple[int | None, ...]) -> NDArray[np.float64]:
    """``data[key]`` as a finite float array of ``shape`` (None: any length); BadInput else."""
    try:
        a = np.asarray(data[key], float)
    except (KeyError, TypeError, ValueError):
        raise BadInput(f"series.json: {key} is missing or not numeric") from None
    if a.ndim != len(shape) or any(s is not None and n != s
                                   for n, s in zip(a.shape, shape, strict=True)):
        raise BadInput(f"series.json: {key} has shape {a.shape}, expected {shape}")
    if not np.all(np.isfinite(a)):
        raise BadInput(f"series.json: {key} holds non-finite numbers")
    return a


class Fuzzy(ResultPlugin):
    name = "fuzzy"
    title = "fuzzy imitation (Fig. 4.11): joints and membership activations over time"
    result_file = "series.json"
    result_format = "imitation.fuzzy-series/1"
    produced_by = "robotlib fuzzy --out DIR"
    data: dict[str, Any] | None = None  # the loaded series, checked (`load`)

    def load(self, data: dict[str, Any], folder: Path) -> None:
        t = _array(data, "t_s", (None,))
        n = len(t)
        if n < 2:
            raise BadInput("series.json: fewer than two samples")
        labels = data.get("labels")
        if not (isinstance(labels, list) and 1 <= len(labels) <= 8
                and all(isinstance(x, str) for x in labels)):
            raise BadInput("series.json: labels must be a list of joint names")
        k = len(labels)
        sets = data.get("set_names")
        if not (isinstance(sets, list) and 2 <= len(sets) <= 16):
            raise BadInput("series.json: set_names must name the fuzzy sets")
        m = len(sets)
        out: dict[str, Any] = {"t": t, "labels": [str(x) for x in labels],
                               "sets": [str(x) for x in sets],
                               "actor": str(data.get("actor", "?")),
                               "imitator": str(data.get("imitator", "?")),
                               "rms": data.get("rms_fraction") or {}}
        for key in ("expected_rad", "target_rad", "measured_rad"):
            out[key] = _array(data, key, (n, k))
        out["limits"] = _array(data, "imitator_limits_rad", (k, 2))
        out["mu_actor"] = _array(data, "actor_membership", (n, k, m))
        out["mu_pred"] = (None if data.get("perceived_membership") is None
                          else _array(data, "perceived_membership", (n, k, m)))
        self.data = out

    @property
    def n_steps(self) -> int:
        return 0 if self.data is None else len(self.data["t"])

    def step_time_s(self, k: int) -> float:
        return 0.0 if self.data is None else float(self.data["t"][k])

    def _heat(self, mu: NDArray[np.float64], width: int, row_px: int) -> NDArray[np.uint8]:
        """(T, sets) memberships -> an image, sets as rows (the first at the bottom)."""
        grey = (255 * (1.0 - np.clip(mu.T[::-1], 0, 1))).astype(np.uint8)
        img = cv2.resize(grey, (width, row_px * mu.shape[1]), interpolation=cv2.INTER_NEAREST)
        return np.repeat(img[..., None], 3, axis=2)

    def render(self) -> View:
        d = self.data
        if d is None:
            return View(draw.placeholder(900, 400, "no fuzzy series loaded"), "no series")
        n = self.cursor or len(d["t"])
        t = d["t"][:n]
        k = len(d["labels"])
        pw, ph, hw = 520, 190, 420
        img = draw.canvas(k * ph + 70, pw + hw + 30)
        lines = []
        for j, label in enumerate(d["labels"]):
            y0 = 30 + j * ph
            lo, hi = np.degrees(d["limits"][j])
            series = [
                draw.Series(t, np.degrees(d["target_rad"][:n, j]), TARGET, "imitator's target"),
                draw.Series(t, np.degrees(d["expected_rad"][:n, j]), ACTOR,
                            "actor (mapped onto the imitator's range)", thickness=2),
                draw.Series(t, np.degrees(d["measured_rad"][:n, j]), IMITATOR,
                            "imitator (measured)", thickness=1)]
            rms = d["rms"].get(label)
            title = f"{label}" + (f": RMS error {rms:.3f} of the range" if rms is not None else "")
            draw.plot(img, (0, y0, pw, ph), series, title=title, xlabel="t (s)", ylabel="deg",
                      ylim=(lo - 0.08 * (hi - lo), hi + 0.08 * (hi - lo)),
                      xlim=(float(d["t"][0]), float(d["t"][-1])), legend=j == 0)
            # membership heat maps: actor above, perceived below, same time axis as the plot
            x0, row = pw + 20, 12
            m = len(d["sets"])
            full = np.zeros((len(d["t"]), m))
            full[:n] = d["mu_actor"][:n, j]
            heat = [self._heat(full, hw - 60, row)]
            names = ["actor"]
            if d["mu_pred"] is not None:
                full = np.zeros((len(d["t"]), m))
                full[:n] = d["mu_pred"][:n, j]
                heat.append(self._heat(full, hw - 60, row))
                names.append("perceived")
            yy = y0 + 22
            draw.text(img, f"{label} memberships ({', '.join(d['sets'])} bottom to top)",
                      (x0, y0 + 14), 0.38)
            for h, nm in zip(heat, names, strict=True):
                img[yy:yy + h.shape[0], x0 + 60:x0 + 60 + h.shape[1]] = h
                cv2.rectangle(img, (x0 + 60, yy), (x0 + 59 + h.shape[1], yy + h.shape[0]),
                              draw.FG, 1)
                draw.text(img, nm, (x0, yy + h.shape[0] // 2 + 4), 0.38)
                yy += h.shape[0] + 8
            t_lo, t_hi = float(d["t"][0]), float(d["t"][-1])
            draw.text(img, f"{t_lo:.0f} s", (x0 + 60, yy + 6), 0.33)
            draw.text(img, f"{t_hi:.1f} s", (x0 + hw, yy + 6), 0.33, anchor="right")
            if d["mu_pred"] is not None:
                err = np.abs(d["mu_pred"][:n, j] - d["mu_actor"][:n, j]).mean()
                lines.append(f"{label}: mean |perceived - actual| membership {err:.3f}"
                             + (f", RMS tracking error {rms:.3f} of the range"
                                if rms is not None else ""))
        head = (f"{d['actor']} -> {d['imitator']}: {n} of {len(d['t'])} samples, "
                f"t = {float(t[-1]):.2f} s")
        draw.text(img, head, (8, 18), 0.5)
        for i, line in enumerate(lines[:3]):
            draw.text(img, line[:120], (8, k * ph + 40 + 14 * i), 0.38)
        return View(img, "\n".join([head, *lines]))

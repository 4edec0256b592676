"""How far a gap's filled hand is from the truth: gaps of 1 to 7 frames cut at every place in
the performed frames of the UTD-MHAD clips' true figures, filled as `bridge_gaps` fills them
(a cubic through the two figures either side, with and without the upper arm measured) and as
the path level's reader joins an unbridged gap (the chord between its ends). Prints the mean
and the 90th percentile of the mean distance over each gap, metres.

    python tools/gap_fill_error.py [--motions '../shared/data/mocap/utd_mhad/a*_s[1-4]_*.trc']
"""

from __future__ import annotations

import argparse
import glob
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.demonstration import demonstration
from robotlib.pipeline.goal import arm_length_m
from vision.stick_figure import stick_directions

GAPS = range(1, 8)
FILLS = ("cubic", "cubic, upper arm measured", "chord")


def gap_errors(directions: NDArray[np.float64], frames: NDArray[np.intp], gap: int,
               lengths: tuple[float, float]) -> dict[str, list[float]]:
    """Each fill's mean hand error over every gap of ``gap`` frames inside ``frames``."""
    l1, l2 = lengths
    hand = l1 * directions[:, 0] + l2 * directions[:, 1]
    out: dict[str, list[float]] = {f: [] for f in FILLS}
    for s in range(int(frames[0]) + 2, int(frames[-1]) - gap - 1):
        e = s + gap
        known = np.array([s - 2, s - 1, e, e + 1])
        fit = np.polynomial.polynomial.polyfit(known.astype(float),
                                               directions[known].reshape(4, 6), 3)
        f = np.arange(s, e)
        d = np.polynomial.polynomial.polyval(f.astype(float), fit).T.reshape(-1, 2, 3)
        d /= np.linalg.norm(d, axis=2, keepdims=True)
        w = ((f - s + 1) / (gap + 1))[:, None]
        fills = (l1 * d[:, 0] + l2 * d[:, 1], l1 * directions[f, 0] + l2 * d[:, 1],
                 (1 - w) * hand[s - 1] + w * hand[e])
        for name, filled in zip(FILLS, fills, strict=True):
            out[name].append(float(np.linalg.norm(filled - hand[f], axis=1).mean()))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motions", default="../shared/data/mocap/utd_mhad/a*_s[1-4]_*.trc")
    args = ap.parse_args()
    paths = sorted(glob.glob(args.motions))
    errors = {g: {f: [] for f in FILLS} for g in GAPS}
    for path in paths:
        demo = demonstration(ImitationConfig(figure=None, motion_path=Path(path), level="path"))
        frames = np.flatnonzero(demo.performed & np.all(np.isfinite(demo.true_stick), axis=1))
        directions = stick_directions(demo.true_stick)
        for g in GAPS:
            for name, e in gap_errors(directions, frames, g, arm_length_m()).items():
                errors[g][name] += e
    print(f"{len(paths)} clips; per fill: mean / p90 of the hand's error over a gap (m)")
    for g in GAPS:
        row = ", ".join(f"{f} {np.mean(e):.3f} / {np.percentile(e, 90):.3f}"
                        for f, e in errors[g].items())
        print(f"gap {g}: {row} ({len(errors[g]['chord'])} gaps)")


if __name__ == "__main__":
    main()

"""The smallest figure of each kind the robot's ink is still read as: the scripted figures
(both ways round) drawn as pen strokes at a range of sizes, each point moved by the pen's
wobble, and read as the figure level reads ink (`recognise_strokes`). A size is legible when
every figure of the kind and every wobble drawn at it, and at every larger size tried, is read
as itself. `robotlib.gesture.layout.LEGIBLE_SIZE_M` holds what this prints.

    python tools/legible_sizes.py [--wobble-mm 1.0] [--seeds 8]
"""

from __future__ import annotations

import argparse

import numpy as np

from robotlib.gesture.clean import densify, strokes_box
from robotlib.gesture.recognise import recognise_strokes
from robotlib.motion.figures import FIGURES, FigureSpec, figure_truth, figure_waypoints

SIZES_M = np.round(np.arange(0.010, 0.0801, 0.0025), 4)  # larger side of the figure's box
KNOT_STEP_M = 0.005  # the wobble is drawn at points this far apart along the strokes
INK_STEP_M = 0.001  # and the ink sampled every millimetre between them


def wobbled(strokes: tuple[np.ndarray, ...], sd_m: float, rng: np.random.Generator
            ) -> list[np.ndarray]:
    """The strokes with each knot moved by N(0, sd) on both axes, then inked densely."""
    knots = densify(strokes, KNOT_STEP_M)
    moved = tuple(k + rng.normal(0.0, sd_m, k.shape) for k in knots)
    return list(densify(moved, INK_STEP_M))


def read_right(name: str, clockwise: bool, size_m: float, sd_m: float, seed: int) -> bool:
    spec = FigureSpec(name, clockwise=clockwise)
    strokes = figure_waypoints(spec)
    lo, hi = strokes_box(strokes)
    scale = size_m / float(np.max(hi - lo))
    strokes = tuple(scale * s for s in strokes)
    f = recognise_strokes(wobbled(strokes, sd_m, np.random.default_rng(seed)))
    return (f.kind, f.direction, f.corners) == figure_truth(spec)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--wobble-mm", type=float, default=1.0,
                   help="the pen's wobble about its planned path, standard deviation (mm)")
    p.add_argument("--seeds", type=int, default=8)
    args = p.parse_args()
    sd = args.wobble_mm / 1000
    kinds: dict[str, list[str]] = {}
    for name in FIGURES:
        kinds.setdefault(figure_truth(FigureSpec(name))[0], []).append(name)
    for kind, names in kinds.items():
        ok = [all(read_right(n, cw, s, sd, seed) for n in names for cw in (False, True)
                  for seed in range(args.seeds)) for s in SIZES_M]
        legible = next((float(SIZES_M[i]) for i in range(len(SIZES_M)) if all(ok[i:])), None)
        row = "".join("." if o else "x" for o in ok)
        print(f"{kind:9s} {row}  legible from "
              f"{'none' if legible is None else f'{legible * 100:.2f} cm'}")
    print(f"sizes {SIZES_M[0] * 100:.2f} to {SIZES_M[-1] * 100:.2f} cm by "
          f"{(SIZES_M[1] - SIZES_M[0]) * 100:.2f}; wobble {args.wobble_mm} mm, "
          f"{args.seeds} seeds")


if __name__ == "__main__":
    main()

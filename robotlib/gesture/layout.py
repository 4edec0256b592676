"""Where a program's figures go on the robot's board: the demonstrated layout kept, scaled as
one, or re-laid in reading order, never inking a keep-out region.

`plan_layout(figures, region, keep_out)` takes the figures' strokes on the demonstrator's
plane (their relative positions and sizes are the demonstrated layout), the board rectangle
the pen reaches comfortably and the rectangles not to draw in, and gives a `BoardLayout`: its
mode (`KEPT`, `SCALED`, `RELAID`), the common scale and each figure's placement; a program
that cannot be drawn at all is a `RuntimeFailure` that says what could be. A single figure on
a free board is `place_in_region`'s placement. Geometry only: the region comes from the
robot's kinematics elsewhere (`robotlib.pipeline.pen_reach`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput, RuntimeFailure
from robotlib.gesture.clean import densify, strokes_box
from robotlib.gesture.models import PEN_PRECISION_M
from robotlib.gesture.retarget import Placement, Region, place_in_region

KEPT, SCALED, RELAID = "kept", "scaled", "relaid"
LAYOUT_MODES = (KEPT, SCALED, RELAID)
#: The smallest figure the robot draws, its larger side (m): ten of the pen plan's 2 mm trace
#: steps (`robotlib.pipeline.pen_plan.TRACE_STEP_M`) across it. Assumed.
MIN_FIGURE_M = 0.02
#: The smallest figure of each kind whose ink is still read as that figure (its larger side,
#: m; never below `MIN_FIGURE_M`): `python tools/legible_sizes.py --seeds 4`, the scripted
#: figures both ways round inked with a 1 mm wobble about their path (the Nao's ink lies a
#: median 0.9 mm, at most 2.7 mm, from its planned path: `square*2` on the default board) and
#: read at the pen's precision (`robotlib.gesture.models.INK_TAU_FLOOR_M`, 5 mm), on a grid of
#: 2.5 mm. Below it a circle is a triangle (its inscribed triangle is within a tolerance of it)
#: and a square a circle. A figure read as ``other`` is drawn no smaller than the largest.
LEGIBLE_SIZE_M: dict[str, float] = {"line": 0.0225, "circle": 0.025, "triangle": MIN_FIGURE_M,
                                    "square": 0.0275, "cross": MIN_FIGURE_M,
                                    "wave": MIN_FIGURE_M}


def legible_size_m(kind: str | None) -> float:
    """The smallest size a figure of ``kind`` is drawn at (`LEGIBLE_SIZE_M`; the largest of
    them for ``other``, an unknown kind or None)."""
    return LEGIBLE_SIZE_M.get(kind or "", max(LEGIBLE_SIZE_M.values()))


def legible_sizes_m(kinds: Sequence[str | None] | None, n: int) -> list[float]:
    """`legible_size_m` of each of ``n`` figures of ``kinds`` (None: kinds unknown);
    BadInput when there are not ``n`` kinds."""
    if kinds is not None and len(kinds) != n:
        raise BadInput(f"layout: {len(kinds)} kinds for {n} figures")
    return [legible_size_m(None if kinds is None else k) for k in (kinds or [None] * n)]


#: How far the pen's line stays from a keep-out region (m): the pen's precision
#: (`robotlib.gesture.models.PEN_PRECISION_M`).
KEEP_OUT_CLEARANCE_M = PEN_PRECISION_M
SAMPLE_STEP_M = 0.001  # the strokes are tested against the keep-outs every millimetre
_SIZE_SLACK_M = 1e-9  # a figure scaled to its legible size is legible, rounding aside
SHRINK = 0.95  # each smaller scale tried is this much of the last
OFFSET_STEP_M = 0.005  # the positions tried for a figure's centre, on a grid this fine


@dataclass(frozen=True, eq=False)
class BoardLayout:
    """A program placed on the board: the mode, the common scale (board metres per
    demonstrated metre) and each figure's placement, in the program's order."""

    mode: str
    scale: float
    figures: tuple[Placement, ...]
    region: Region
    keep_out_m: tuple[tuple[float, float, float, float], ...] = ()

    @property
    def strokes(self) -> tuple[NDArray[np.float64], ...]:
        """Every figure's strokes on the board, in drawing order."""
        return tuple(s for p in self.figures for s in p.strokes)

    @property
    def figure_of_stroke(self) -> tuple[int, ...]:
        """The figure each of `strokes` belongs to."""
        return tuple(i for i, p in enumerate(self.figures) for _ in p.strokes)

    def legible(self, kinds: Sequence[str | None] | None = None) -> bool:
        """Is every figure at least the size its kind is legible at (`legible_size_m`;
        without ``kinds`` the largest legible size)?"""
        least = legible_sizes_m(kinds, len(self.figures))
        for p, m in zip(self.figures, least, strict=True):
            lo, hi = strokes_box(p.strokes)
            if float(np.max(hi - lo)) < m - _SIZE_SLACK_M:
                return False
        return True

    def describe(self) -> dict[str, Any]:
        """metrics.json's ``drawing.board_layout``: the mode, the scale, the region and each
        figure's bounding box on the board."""
        boxes = [[float(v) for v in np.concatenate(strokes_box(p.strokes))]
                 for p in self.figures]
        r = self.region
        return {"mode": self.mode, "scale": self.scale, "figures": len(self.figures),
                "region_m": [r.u0_m, r.v0_m, r.u1_m, r.v1_m], "figure_boxes_m": boxes,
                "keep_out_m": [list(k) for k in self.keep_out_m]}


def _arrays(figures: Sequence[Sequence[ArrayLike]]) -> list[list[NDArray[np.float64]]]:
    out = []
    for i, figure in enumerate(figures):
        strokes = [np.asarray(s, dtype=float) for s in figure]
        if not strokes or any(s.ndim != 2 or s.shape[1] != 2 or len(s) == 0
                              or not np.all(np.isfinite(s)) for s in strokes):
            raise BadInput(f"layout: figure {i} must be a non-empty list of finite (K, 2) "
                           "strokes")
        out.append(strokes)
    if not out:
        raise BadInput("layout: a program needs at least one figure")
    return out


def _keep_out(keep_out: Sequence[ArrayLike]) -> tuple[tuple[float, float, float, float], ...]:
    out = []
    for k in keep_out:
        a = np.asarray(k, dtype=float)
        if a.shape != (4,) or not np.all(np.isfinite(a)) or a[2] <= a[0] or a[3] <= a[1]:
            raise BadInput(f"layout: a keep-out region is u0, v0, u1, v1 with u0 < u1 and "
                           f"v0 < v1, got {a.tolist()}")
        u0, v0, u1, v1 = (float(x) for x in a)
        out.append((u0, v0, u1, v1))
    return tuple(out)


def _fit(strokes: Sequence[NDArray[np.float64]], box: Region, keep: NDArray[np.float64],
         scales: Sequence[float]) -> tuple[float, NDArray[np.float64]] | None:
    """The largest of ``scales`` and the centre nearest the box's (on the `OFFSET_STEP_M` grid
    about the box's centre, or against an edge of the box) at which the strokes lie inside
    ``box`` and no point of their pen-down path comes within the clearance of a keep-out
    rectangle (``keep`` (R, 4), already widened by it)."""
    lo, hi = strokes_box(strokes)
    extent, centre_in = hi - lo, (lo + hi) / 2
    if not scales:
        return None
    dense = np.concatenate(densify(tuple(strokes), SAMPLE_STEP_M / max(scales))) - centre_in
    mid = box.centre_m
    for s in scales:
        half = s * extent / 2
        free_lo = np.array([box.u0_m, box.v0_m]) + half
        free_hi = np.array([box.u1_m, box.v1_m]) - half
        if np.any(free_hi < free_lo - 1e-12):
            continue
        axes = []
        for d in range(2):
            k = int(np.floor((free_hi[d] - free_lo[d]) / (2 * OFFSET_STEP_M)))
            grid = mid[d] + OFFSET_STEP_M * np.arange(-k, k + 1)
            axes.append(np.unique(np.clip([*grid, free_lo[d], free_hi[d]], free_lo[d],
                                          free_hi[d])))
        cu, cv = (a.ravel() for a in np.meshgrid(*axes, indexing="ij"))
        order = np.argsort(np.hypot(cu - mid[0], cv - mid[1]), kind="stable")
        cu, cv = cu[order], cv[order]
        pts = s * dense
        ok = np.ones(len(cu), dtype=bool)
        for u0, v0, u1, v1 in keep:
            pu, pv = pts[None, :, 0] + cu[:, None], pts[None, :, 1] + cv[:, None]
            ok &= ~np.any((pu > u0) & (pu < u1) & (pv > v0) & (pv < v1), axis=1)
        if ok.any():
            k = int(np.argmax(ok))
            return s, np.array([cu[k], cv[k]])
    return None


def _placed(strokes: Sequence[NDArray[np.float64]], scale: float, centre_in: NDArray[np.float64],
            centre_out: NDArray[np.float64]) -> Placement:
    return Placement(tuple(centre_out + scale * (s - centre_in) for s in strokes), scale,
                     centre_in, centre_out)


def _scales(top: float, bottom: float) -> list[float]:
    """From ``top`` down to ``bottom`` by `SHRINK` (both included, when top >= bottom)."""
    out = []
    s = top
    while s > bottom:
        out.append(s)
        s *= SHRINK
    return [*out, bottom] if top >= bottom else []


def reading_order(figures: Sequence[Sequence[NDArray[np.float64]]]) -> list[int]:
    """The figures' indices left to right, top to bottom: a figure starts a new row when its
    centre is below the row's first by more than half the taller one's height."""
    boxes = [strokes_box(f) for f in figures]
    centres = [(lo + hi) / 2 for lo, hi in boxes]
    heights = [float(hi[1] - lo[1]) for lo, hi in boxes]
    by_top = sorted(range(len(figures)), key=lambda i: -centres[i][1])
    rows: list[list[int]] = []
    for i in by_top:
        if rows and centres[rows[-1][0]][1] - centres[i][1] <= max(
                heights[rows[-1][0]], heights[i]) / 2:
            rows[-1].append(i)
        else:
            rows.append([i])
    return [i for row in rows for i in sorted(row, key=lambda j: centres[j][0])]


def plan_layout(figures: Sequence[Sequence[ArrayLike]], region: Region,
                keep_out: Sequence[ArrayLike] = (), margin_m: float = 0.01,
                kinds: Sequence[str | None] | None = None) -> BoardLayout:
    """The program's figures on the board (see the module doc).

    The robot draws a figure as large as the region holds it (`place_in_region`, less
    ``margin_m`` on every side); the program's scale is that of its largest figure. Then, in
    order of preference:

    - `KEPT`: the demonstrated layout at that scale fits in the region (shifted as little as
      the keep-outs ask);
    - `SCALED`: the layout as one, at the largest smaller scale that fits, while every
      figure is at least its legible size (`legible_size_m` of its kind in ``kinds``, the
      figures' kinds in order; without them the largest legible size);
    - `RELAID`: the figures in reading order (`reading_order`), one per cell of a grid of the
      region (columns x rows, each cell's figure centred as near its centre as the keep-outs
      allow), at the largest common scale any grid gives, down to that same least scale.

    A figure never comes within `KEEP_OUT_CLEARANCE_M` of a keep-out rectangle (u0, v0, u1,
    v1, board metres). `RuntimeFailure` when none fits, saying how many figures, in reading
    order, could be drawn at the smallest size.
    """
    figs = _arrays(figures)
    keep = _keep_out(keep_out)
    wide = np.array([[u0 - c, v0 - c, u1 + c, v1 + c] for u0, v0, u1, v1 in keep
                     for c in [KEEP_OUT_CLEARANCE_M + SAMPLE_STEP_M / 2]]).reshape(-1, 4)
    try:
        room = Region(region.u0_m + margin_m, region.v0_m + margin_m, region.u1_m - margin_m,
                      region.v1_m - margin_m)
    except BadInput:
        raise BadInput(f"layout: a margin of {margin_m} m leaves no room in {region}") from None
    alone = [place_in_region(f, region, margin_m) for f in figs]
    top = min(p.scale for p in alone)
    least = legible_sizes_m(kinds, len(figs))
    sizes = [float(np.max(hi - lo)) for lo, hi in map(strokes_box, figs)]
    # the least common scale at which every figure is legible (a figure of no size, a dot,
    # asks nothing)
    smallest = max((m / z for m, z in zip(least, sizes, strict=True) if z > 0), default=0.0)
    every = [s for f in figs for s in f]
    lo, hi = strokes_box(every)
    centre_in = (lo + hi) / 2

    if len(figs) == 1 and not keep:
        return BoardLayout(KEPT, alone[0].scale, (alone[0],), region, keep)
    as_one = place_in_region(every, region, margin_m).scale
    fit = _fit(every, room, wide, [top] if as_one >= top else [])
    if fit is not None:
        return _one(KEPT, figs, fit, centre_in, region, keep)
    fit = _fit(every, room, wide, _scales(min(as_one, top), smallest))
    if fit is not None:
        return _one(SCALED, figs, fit, centre_in, region, keep)
    order = reading_order(figs)
    best: tuple[float, list[tuple[float, NDArray[np.float64]]]] | None = None
    n = len(figs)
    for cols in range(1, n + 1):
        rows = -(-n // cols)
        w, h = room.size_m[0] / cols, room.size_m[1] / rows
        cells = [Region(room.u0_m + c * w, room.v1_m - (r + 1) * h, room.u0_m + (c + 1) * w,
                        room.v1_m - r * h) for r in range(rows) for c in range(cols)]
        scales = _scales(top, smallest)
        for s in scales if best is None else [x for x in scales if x > best[0]]:
            fits = [_fit(figs[i], cell, wide, [s]) for i, cell in zip(order, cells, strict=False)]
            if all(f is not None for f in fits):
                placed = [f for f in fits if f is not None]
                best = (s, [placed[order.index(i)] for i in range(n)])
                break
    if best is not None:
        scale, at = best
        return BoardLayout(RELAID, scale,
                           tuple(_placed(f, scale, np.mean(strokes_box(f), axis=0), c)
                                 for f, (_, c) in zip(figs, at, strict=True)), region, keep)
    drawable = 0
    for i in order:
        if _fit(figs[i], room, wide, [smallest]) is None:
            break
        drawable += 1
    raise RuntimeFailure(
        f"the program of {n} figure(s) cannot be drawn in the pen's comfortable region "
        f"{region.size_m[0] * 100:.1f} x {region.size_m[1] * 100:.1f} cm"
        f"{' beside its keep-out regions' if keep else ''} with every figure legible "
        f"(at least {', '.join(f'{m * 100:.1f}' for m in least)} cm): {drawable} of them, "
        f"in reading order, would fit alone at that scale")


def _one(mode: str, figs: list[list[NDArray[np.float64]]], fit: tuple[float, NDArray[np.float64]],
         centre_in: NDArray[np.float64], region: Region,
         keep: tuple[tuple[float, float, float, float], ...]) -> BoardLayout:
    """The layout as one: every figure moved by the same scale and translation."""
    s, centre_out = fit
    return BoardLayout(mode, s, tuple(_placed(f, s, centre_in, centre_out) for f in figs),
                       region, keep)

"""Straight and gently curved pieces of a path, and the chain of pieces that explains it best.

This is the explained-path measure that segmentation and recognition share. A path is N points
q (N, 2) on the drawing plane, with their distances from the plane (N,) and the length of each
step (N - 1,) (`PathMeasure`). `piece_tables` fits and prices every piece (i, j) of
consecutive points; `chain_costs` / `chain_breaks` find the cheapest chain of k pieces (a
polyline with free corners) from a to b, for every (a, b).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

# A point's weight is never zero (a repeated point still counts), by far less than the path's
# precision (metres); a Kasa arc's normal equations (units of m^2 to m^4) are singular below
# this determinant, as for points on a line.
_TINY_M = 1e-9
_SINGULAR_DET = 1e-15
# A sphere of known radius through a figure has three parameters (where its nearest point to
# the plane lies, and how deep): it is fitted to more points than that (`sphere_depth`).
SPHERE_PARAMS = 3


@dataclass(frozen=True, eq=False)
class PathMeasure:
    """A path prepared for measuring: points on the plane and what a step costs.

    Attributes
    ----------
    q : (N, 2) points on the plane, metres.
    depth : (N,) distance of each point from the plane, metres (zeros for board strokes).
    step : (N - 1,) length of each step as it is charged (3-D for hand paths), metres.
    tau : in-plane tolerance, metres: a point this far from a model is unexplained.
    tau_depth : out-of-plane tolerance, metres.
    swing_radius_m : for a hand path, the radius of the hand's swing about the shoulder: a
        straight stroke may bow back out of the plane as a swing of that radius does (None:
        strokes lie in the plane, as a board's do).
    drawn : (N,) for a hand path, the points where the hand draws, in front of the body
        (`segment.where_drawn`): a figure may lie on the sphere of its swing there
        (`sphere_depth`); None: everywhere.
    """

    q: NDArray[np.float64]
    depth: NDArray[np.float64]
    step: NDArray[np.float64]
    tau: float
    tau_depth: float
    swing_radius_m: float | None = None
    drawn: NDArray[np.bool_] | None = None

    @property
    def n(self) -> int:
        return int(len(self.q))

    @property
    def step2(self) -> NDArray[np.float64]:
        """(N - 1,) in-plane step lengths, metres."""
        return np.linalg.norm(np.diff(self.q, axis=0), axis=1)

    def rho(self, residual_m: NDArray[np.float64], index: slice | NDArray[np.intp],
            depth_m: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Robust residual (0..1) of points ``index`` at in-plane distances ``residual_m`` and
        out of the plane by ``depth_m`` (default: their distances from the plane)."""
        depth = self.depth[index] if depth_m is None else depth_m
        return np.minimum((residual_m / self.tau) ** 2 + (depth / self.tau_depth) ** 2, 1.0)

    def path_cost(self, rho: NDArray[np.float64], first: int) -> tuple[float, float]:
        """(cost, explained in-plane length) of the steps first.. of points with ``rho``."""
        r = 0.5 * (rho[1:] + rho[:-1])
        k = slice(first, first + len(rho) - 1)
        return float(np.sum(r * self.step[k])), float(np.sum((1.0 - r) * self.step2[k]))


@dataclass(frozen=True, eq=False)
class PieceTables:
    """Every piece (i, j) of a path, fitted as a straight stroke (and as a gentle arc).

    Attributes (all indexed [i, j], meaningful for j > i)
    ----------
    cost : (N, N) cost of the best straight stroke (or allowed arc) over points i..j, metres.
    line_cost : (N, N) cost of the straight stroke alone, metres.
    rho_cost : (N, N) the straight stroke's residual cost without the back-and-forth term.
    start, end : (N, N, 2) the straight stroke's end points, in the order drawn.
    mid, axis : (N, N, 2) its centroid and unit direction (not oriented).
    """

    cost: NDArray[np.float64]
    line_cost: NDArray[np.float64]
    rho_cost: NDArray[np.float64]
    start: NDArray[np.float64]
    end: NDArray[np.float64]
    mid: NDArray[np.float64]
    axis: NDArray[np.float64]


def _prefix(a: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.concatenate([[0.0], np.cumsum(a)])


def point_weights(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N,) the in-plane path length each point stands for (half of each adjacent step)."""
    s = np.linalg.norm(np.diff(q, axis=0), axis=1)
    return 0.5 * (np.concatenate([s, [0.0]]) + np.concatenate([[0.0], s])) + _TINY_M


def piece_tables(m: PathMeasure, max_arc_turn_rad: float = 0.0, arc_price_m: float = 0.0
                 ) -> PieceTables:
    """Fit every piece of the path (O(N^3) time, O(N^2) memory).

    For every piece (i, j), i < j, of consecutive points:

    - the total-least-squares line of points i..j (each point weighted by the path length it
      stands for, so that a pause does not pull the line), and the circular arc of least
      algebraic error (Kasa 1976) when an arc is allowed;
    - the piece's **cost** in metres: each step of the path costs its length times a robust
      residual rho = min((r / tau)^2 + (depth / tau_depth)^2, 1), so a well-fitting step costs
      nothing and a step the piece does not explain costs its length; travel along the piece
      beyond its own length (going back and forth along it) is not explained either. Travel is
      measured along the piece, so that jitter across it does not count as going back and
      forth. A hand path's straight piece may also bow back out of the plane as a swing of the
      arm about the shoulder does (`_swing_depth`): a wide swipe's ends come back towards the
      body.

    Parameters
    ----------
    m : the path.
    max_arc_turn_rad : pieces may also be circular arcs that turn by at most this angle about
        their centre (a straight stroke drawn in the air by turning the arm about the shoulder
        or the elbow is such an arc); 0: straight pieces only.
    arc_price_m : the price of an arc's extra parameter (its curvature), metres of path: an arc
        replaces the line only when it is cheaper by at least this much.
    """
    q, n = m.q, m.n
    w = point_weights(q)
    W, Sx, Sy = _prefix(w), _prefix(w * q[:, 0]), _prefix(w * q[:, 1])
    Sxx, Syy = _prefix(w * q[:, 0] ** 2), _prefix(w * q[:, 1] ** 2)
    Sxy = _prefix(w * q[:, 0] * q[:, 1])
    zz = q[:, 0] ** 2 + q[:, 1] ** 2
    Sz, Sxz, Syz = _prefix(w * zz), _prefix(w * q[:, 0] * zz), _prefix(w * q[:, 1] * zz)
    inf = np.full((n, n), np.inf)
    cost, line_cost, rho_cost = inf.copy(), inf.copy(), inf.copy()
    start, end = np.zeros((n, n, 2)), np.zeros((n, n, 2))
    mid, axis = np.zeros((n, n, 2)), np.zeros((n, n, 2))
    for i in range(n - 1):
        j = np.arange(i + 1, n)
        k = np.arange(i, n)
        tw = W[j + 1] - W[i]
        mx, my = (Sx[j + 1] - Sx[i]) / tw, (Sy[j + 1] - Sy[i]) / tw
        cxx = (Sxx[j + 1] - Sxx[i]) / tw - mx**2
        cyy = (Syy[j + 1] - Syy[i]) / tw - my**2
        cxy = (Sxy[j + 1] - Sxy[i]) / tw - mx * my
        theta = 0.5 * np.arctan2(2 * cxy, cxx - cyy)  # major axis of the weighted scatter
        ex, ey = np.cos(theta), np.sin(theta)
        dx = q[None, k, 0] - mx[:, None]
        dy = q[None, k, 1] - my[:, None]
        s = dx * ex[:, None] + dy * ey[:, None]  # (J, K) position along the line
        r = np.abs(dy * ex[:, None] - dx * ey[:, None])  # distance from the line
        inside = k[None, :] <= j[:, None]  # point k belongs to piece (i, j)
        smax = np.max(np.where(inside, s, -np.inf), axis=1)
        smin = np.min(np.where(inside, s, np.inf), axis=1)
        rho = m.rho(r, slice(i, None), _swing_depth(m, s, 0.5 * (smin + smax), inside, i))
        rho_part = _residual_cost(m, rho, inside, i)
        line = rho_part + np.maximum(_travel(rho, inside, s) - (smax - smin), 0.0)
        best = line
        if max_arc_turn_rad > 0:
            arc = _arc_cost(m, q, k, i, j, inside, tw, mx, my, Sxx, Syy, Sxy, Sz, Sxz, Syz,
                            max_arc_turn_rad)
            best = np.minimum(line, arc + arc_price_m)
        cost[i, j], line_cost[i, j], rho_cost[i, j] = best, line, rho_part
        forward = s[np.arange(len(j)), j - i] >= s[:, 0]  # last point ahead of the first
        u = np.stack([ex, ey], axis=-1)
        c = np.stack([mx, my], axis=-1)
        lo, hi = c + smin[:, None] * u, c + smax[:, None] * u
        start[i, j] = np.where(forward[:, None], lo, hi)
        end[i, j] = np.where(forward[:, None], hi, lo)
        mid[i, j], axis[i, j] = c, u
    return PieceTables(cost, line_cost, rho_cost, start, end, mid, axis)


def _swing_depth(m: PathMeasure, s: NDArray[np.float64], s_mid: NDArray[np.float64],
                 inside: NDArray[np.bool_], i: int) -> NDArray[np.float64] | None:
    """(J, K) out-of-plane distance of points i.. from each straight piece drawn as a swing.

    A hand that draws a straight stroke by swinging the arm about the shoulder moves on the
    sphere of its swing: seen from the front the stroke is straight, but its ends come back
    towards the body by the sagitta, (s - s_mid)^2 / (2 R) at distance s - s_mid from its middle
    (R the swing's radius: a swipe as wide as the arm is long comes back by an eighth of it at
    its ends). The swing's middle lies where it fits the piece's points best, within the depth
    tolerance of the plane: the figure still lies at the drawing's depth. A point is as far
    from the piece as the nearer of the plane and that swing, so no piece costs more than
    measured from the plane alone (a stroke drawn flat, on a board or with the elbow). None
    without a swing radius."""
    if m.swing_radius_m is None:
        return None
    d = m.depth[None, i:]
    on_swing = d + (s - s_mid[:, None]) ** 2 / (2.0 * m.swing_radius_m)
    count = np.maximum(inside.sum(axis=1), 1)
    middle = np.clip(np.where(inside, on_swing, 0.0).sum(axis=1) / count,
                     -m.tau_depth, m.tau_depth)
    return np.minimum(np.abs(d), np.abs(on_swing - middle[:, None]))


def sphere_depth(m: PathMeasure, first: int, last: int) -> NDArray[np.float64] | None:
    """(last - first + 1,) out-of-plane distance of points first..last from the sphere of the
    hand's swing through them (a figure drawn in the air), and where the hand does not draw
    (``drawn``) their distances from the plane; None without a swing radius (a board's
    strokes) or where too few points are drawn for a sphere.

    A hand drawing with its arm outstretched moves on a sphere about the shoulder (radius
    ``swing_radius_m``): points further from the sphere's nearest point q0 to the plane come
    back towards the body by the sagitta |q - q0|^2 / (2 R). q0 and the sphere's depth are
    fitted to the points where the hand draws (least squares on depth + |q|^2 / (2 R), linear
    in q; each point weighted by the path length it stands for): as a plane has, a sphere of
    known radius has three parameters. One sphere explains every part of the figure alike,
    whatever its strokes (a polygon's corner belongs to two sides: a stroke's own swing,
    `swing_depth`, would bend each side its own way). A circle drawn so lies in a plane
    already. The hand at rest or rising to draw is on the sphere too, but not in front of the
    body (`segment.where_drawn`): those points are measured from the plane, else a swipe from
    rest and back to it closes on the sphere as a triangle. No more points where the hand draws
    than the sphere has parameters (`SPHERE_PARAMS`) fit no sphere.
    """
    d = m.depth[first:last + 1]
    drawn = np.ones(len(d), dtype=bool) if m.drawn is None else m.drawn[first:last + 1]
    if m.swing_radius_m is None or np.count_nonzero(drawn) <= SPHERE_PARAMS:
        return None
    q = m.q[first:last + 1]
    sag = np.sum(q**2, axis=1) / (2.0 * m.swing_radius_m)
    basis = np.column_stack([np.ones(len(q)), q])
    w = np.sqrt(point_weights(q)) * drawn
    coef, *_ = np.linalg.lstsq(basis * w[:, None], (d + sag) * w, rcond=None)
    return np.where(drawn, np.abs(d + sag - basis @ coef), np.abs(d))


def _residual_cost(m: PathMeasure, rho: NDArray[np.float64], inside: NDArray[np.bool_], i: int
                   ) -> NDArray[np.float64]:
    """Residual cost of each piece (i, j): its steps' lengths times their robust residuals."""
    steps = 0.5 * (rho[:, 1:] + rho[:, :-1]) * m.step[None, i:]
    in_step = inside[:, 1:]  # step k -> k+1 lies in the piece when point k+1 does
    return np.sum(np.where(in_step, steps, 0.0), axis=1)


def _travel(rho: NDArray[np.float64], inside: NDArray[np.bool_], along: NDArray[np.float64]
            ) -> NDArray[np.float64]:
    """Explained travel along each piece: its steps' movement along the piece (``along``, the
    position of each point on it), weighted by how well the step is explained."""
    good = (1.0 - 0.5 * (rho[:, 1:] + rho[:, :-1])) * np.abs(np.diff(along, axis=1))
    return np.sum(np.where(inside[:, 1:], good, 0.0), axis=1)


def _arc_cost(m: PathMeasure, q: NDArray[np.float64], k: NDArray[np.intp], i: int,
              j: NDArray[np.intp], inside: NDArray[np.bool_], tw: NDArray[np.float64],
              mx: NDArray[np.float64], my: NDArray[np.float64], Sxx: NDArray[np.float64],
              Syy: NDArray[np.float64], Sxy: NDArray[np.float64], Sz: NDArray[np.float64],
              Sxz: NDArray[np.float64], Syz: NDArray[np.float64], max_turn: float
              ) -> NDArray[np.float64]:
    """Cost of the Kasa arc of each piece (i, j), inf where it turns too far or is undefined."""
    def mean(S: NDArray[np.float64]) -> NDArray[np.float64]:
        return (S[j + 1] - S[i]) / tw

    A = np.stack([np.stack([mean(Sxx), mean(Sxy), mx], -1),
                  np.stack([mean(Sxy), mean(Syy), my], -1),
                  np.stack([mx, my, np.ones_like(mx)], -1)], axis=-2)
    rhs = -np.stack([mean(Sxz), mean(Syz), mean(Sz)], -1)
    ok = (np.abs(np.linalg.det(A)) > _SINGULAR_DET) & (j - i >= 2)
    A[~ok] = np.eye(A.shape[-1])
    sol = np.linalg.solve(A, rhs[..., None])[..., 0]
    cx, cy = -sol[:, 0] / 2, -sol[:, 1] / 2
    r2 = cx**2 + cy**2 - sol[:, 2]
    radius = np.sqrt(np.maximum(r2, 0.0))
    ok &= r2 > 0
    dist = np.hypot(q[None, k, 0] - cx[:, None], q[None, k, 1] - cy[:, None])
    res = np.abs(dist - radius[:, None])
    rho = m.rho(res, slice(i, None))
    c = _residual_cost(m, rho, inside, i)
    ang = np.arctan2(q[None, k, 1] - cy[:, None], q[None, k, 0] - cx[:, None])
    ref = np.arctan2(my - cy, mx - cx)
    rel = np.angle(np.exp(1j * (ang - ref[:, None])))
    span = (np.max(np.where(inside, rel, -np.inf), axis=1)
            - np.min(np.where(inside, rel, np.inf), axis=1))
    travel = _travel(rho, inside, rel * radius[:, None])
    c = c + np.maximum(travel - span * radius, 0.0)
    return np.where(ok & (span <= max_turn), c, np.inf)


def chain_costs(cost: NDArray[np.float64], pieces: int
                ) -> tuple[NDArray[np.float64], list[NDArray[np.intp]]]:
    """Cheapest chain of ``pieces`` consecutive pieces from a to b, for every (a, b).

    Dynamic programming over the piece costs (Bellman 1961, "On the approximation of curves by
    line segments using dynamic programming").

    Returns
    -------
    best : (N, N) total cost of the cheapest chain from a to b (inf if none).
    back : ``pieces - 1`` arrays (N, N) of the last break point, for `chain_breaks`.
    """
    best = cost.copy()
    back = []
    for _ in range(pieces - 1):
        total = best[:, :, None] + cost[None, :, :]  # (a, break, b)
        arg = np.argmin(total, axis=1)
        best = np.take_along_axis(total, arg[:, None, :], axis=1)[:, 0, :]
        back.append(arg)
    return best, back


def chain_breaks(back: list[NDArray[np.intp]], a: int, b: int) -> list[int]:
    """The break points [a, ..., b] of the cheapest chain found by `chain_costs`."""
    points = [b]
    for arg in reversed(back):
        points.append(int(arg[a, points[-1]]))
    points.append(a)
    return points[::-1]


def turning(q: NDArray[np.float64], min_step_m: float, hooks: bool = False
            ) -> NDArray[np.float64]:
    """(N,) cumulative signed turning of the path's direction at its points (radians, > 0
    counter-clockwise): ``turning[k]`` sums the turns made at points 1..k.

    The direction is measured over chords of at least ``min_step_m``, so that neither the jitter
    of a pause nor a slow, densely sampled path is mistaken for turning: walking along the path,
    each point at least ``min_step_m`` from the last anchor gives a new heading (anchor -> point)
    and becomes the anchor; the turn from the previous heading is counted at that point. The
    path turns by about ``turning[b - 1] - turning[a]`` between points a and b.

    With ``hooks``, a chord that turns back on the previous one and ends within ``min_step_m``
    of its line (a reversal, such as the hook where a hand overshoots a polygon's corner and
    comes back along the next side) is read against the heading before the previous one, the
    way the path came into the corner: its own sign is one the tolerance cannot tell. Without,
    it keeps that sign: a wave's sweeps reverse along one line, and read against the sweep
    before they would add up to turns (a hand waving traces flat loops) and pass for a closed
    round figure; a circle has no corner to hook.

    >>> sq = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [1, 2], [0, 2], [0, 1], [0, 0]])
    >>> round(float(np.degrees(turning(sq.astype(float), 0.5)[-2])))  # three corners of four
    270
    >>> hook = np.array([[0, 2], [0, 1], [0, 0], [-0.5, 0.05], [0.5, 0.1], [1.5, 0.1]])
    >>> round(float(np.degrees(turning(hook, 0.4, hooks=True)[-1])))  # down, then right: left
    90
    >>> round(float(np.degrees(turning(hook, 0.4)[-1])))  # the reversal's own sign
    -270
    """
    out = np.zeros(len(q))
    anchor = q[0]
    headings: list[float] = []
    total = 0.0
    for k in range(1, len(q)):
        d = q[k] - anchor
        if float(np.hypot(d[0], d[1])) >= min_step_m:
            h = float(np.arctan2(d[1], d[0]))
            if headings:
                turn = float(np.angle(np.exp(1j * (h - headings[-1]))))
                back = np.array([np.cos(headings[-1]), np.sin(headings[-1])])
                across = abs(float(back[0] * d[1] - back[1] * d[0]))
                if hooks and len(headings) > 1 and float(back @ d) < 0 and across < min_step_m:
                    before = headings[-2]  # the turn from the heading before, less the last
                    turn = (float(np.angle(np.exp(1j * (h - before))))
                            - float(np.angle(np.exp(1j * (headings[-1] - before)))))
                total += turn
            headings.append(h)
            anchor = q[k]
        out[k] = total
    return out

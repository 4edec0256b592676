"""Scripted figures for the demonstrator: a wrist path on the board and the arm that draws it.

The thesis's figures (section 4.6.3, Figs. 4.23-4.28) are ``hline``, ``vline`` and ``circle``,
drawn by the right hand on a board; DESIGN.md §14 adds one per recognised kind and direction
(lines in four directions, circles both ways, triangle, square, cross, wave: `FIGURE_TRUTH`).
The `Board` is a vertical plane to the demonstrator's front right, with 2-D coordinates u (to
their right) and v (up). `make_figure` gives the arm's motion (with ``from_rest`` the arm rises
from hanging and returns, as a person does; `figure_frames` gives the figure's true first and
last frame); the arm comes from `two_segment_ik`.

    motion = make_figure(parse_figure_spec("circle"))
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.arc_length import resample_by_arc_length
from robotlib.common.errors import BadInput
from robotlib.motion.records import ArmMotion
from robotlib.motion.registration import slerp
from robotlib.motion.resample import DEFAULT_FPS, check_fps

FIGURES: tuple[str, ...] = (
    "hline", "vline", "circle",
    "line-left", "line-right", "line-up", "line-down", "circle-cw", "circle-ccw",
    "triangle", "square", "cross", "wave",
)
# What each scripted figure is, as the recogniser names it: (kind, direction, corners). The
# circles' and polygons' direction follows ``FigureSpec.clockwise`` where it is not in the name.
FIGURE_TRUTH: dict[str, tuple[str, str | None, int | None]] = {
    "hline": ("line", "right", None),
    "vline": ("line", "down", None),
    "circle": ("circle", None, None),
    "line-left": ("line", "left", None),
    "line-right": ("line", "right", None),
    "line-up": ("line", "up", None),
    "line-down": ("line", "down", None),
    "circle-cw": ("circle", "cw", None),
    "circle-ccw": ("circle", "ccw", None),
    "triangle": ("triangle", None, 3),
    "square": ("square", None, 4),
    "cross": ("cross", None, None),
    "wave": ("wave", None, None),
}
WAVE_SWEEPS = 4  # a wave goes across and back twice
REST_HOLD_S = 0.5  # from rest: the arm hangs this long before and after the figure
REST_MOVE_S = 1.2  # and takes this long to rise to the figure and to fall back
# A hand comes onto its board square to it and leaves it the same way, as a pen does, and
# never passes through it: the rise is a cubic Bezier curve from hanging to the figure's first
# point whose last control point is PEN_LIFT_M behind that point, along the board's normal,
# and the fall its mirror. A curve stays inside its control points' hull, and these are all
# within the arm's reach and behind the board. (Swung straight to the board, each segment
# along its great circle, the wrist went 1.5-5.3 cm through the board on every scripted figure
# and row of figures, and a rise through the board in line with a vertical stroke read as
# the stroke.) How far a hand comes square onto its board is a choice, not chosen on data.
PEN_LIFT_M = 0.10
# Between a cross's strokes the pen is lifted: the wrist leaves the board and comes back, as
# far off it as PEN_UP_M halfway (a sine's arch over the move). Slid over the board instead,
# the move lay in the plane of the strokes, as a Z drawn in one go does, and the first stroke,
# the move and half the second made a triangle: a row of three 0.094 m crosses read as
# triangles. Chosen on those programs (tests/test_figure_program.py): 2 cm reads them as
# crosses; more bends the elbow too far where the move runs up the figure's left side, nearest
# the shoulder (5 cm took the Nao V3.2's elbow roll to its stop; 2 cm leaves the V5 2.4 deg).
PEN_UP_M = 0.02
HANGING = (0.0, 0.0, -1.0)  # body frame: both segments straight down


@dataclass(frozen=True)
class Board:
    """Where the board is, relative to the right shoulder, in the body frame (x fwd, y left, z up).

    The defaults put the drawing area ahead of the shoulder and to its right, chosen on a grid
    (board distance, origin, swivel) for the default 0.20 m figures under two constraints:

    - the Nao must be able to make the same stick figures: its elbow roll stops at 89.5° (V3.2)
      and 88.5° (V5), so the demonstrator's elbow may not bend much more than that, and its
      elbow yaw stops at ±119.5°. At 0.40 m ahead and 0.25 m to the right, with a 15° swivel,
      every figure is reachable with at least 6.4° (V3.2) and 5.1° (V5) to spare on every
      joint, and the wrist stays 4 cm inside the arm's reach; at 0.20 m the elbow bends to 118°
      and the Nao cannot follow (the circle came out 19° wrong in the forearm);
    - the arm must stay visible from behind: every segment then shows at least about half of
      its length, elbow and wrist stay right of the shoulder, and the forearm and upper arm
      never fold onto one another in the image (tests/test_motion_figures.py checks this).
    """

    distance_m: float = 0.40  # the board plane is x = distance_m ahead of the right shoulder
    origin_y_m: float = -0.25  # board origin (u = v = 0): this far to the left (+) / right (-)
    origin_z_m: float = 0.0  # and this far above (+) / below (-) the shoulder

    def to_body(self, uv_m: ArrayLike) -> NDArray[np.float64]:
        """Board points (..., 2) -> body-frame points (..., 3) relative to the right shoulder."""
        uv = np.asarray(uv_m, dtype=float)
        return np.stack(
            [
                np.full(uv.shape[:-1], self.distance_m),
                self.origin_y_m - uv[..., 0],
                self.origin_z_m + uv[..., 1],
            ],
            axis=-1,
        )


@dataclass(frozen=True)
class ArmGeometry:
    """The demonstrator puppet's right arm (DESIGN.md §5)."""

    upper_arm_m: float = 0.30  # shoulder to elbow
    forearm_m: float = 0.27  # elbow to wrist
    swivel_deg: float = 15.0  # elbow about the shoulder-wrist axis: 0 down, + outwards (right)


@dataclass(frozen=True)
class FigureSpec:
    """One scripted figure.

    Give either ``speed_m_s`` (wrist speed along the path) or ``duration_s``; the default is
    0.10 m/s. ``tremor_m`` is the standard deviation of independent in-plane wrist jitter per
    frame, drawn from ``seed``.
    """

    kind: str
    # line length or circle diameter; triangles, squares and crosses are inscribed in the circle
    # of this diameter (the default circle is where the Nao's margins were checked), and a wave
    # is this wide
    size_m: float = 0.20
    centre_m: tuple[float, float] = (0.0, 0.0)  # figure centre on the board (u, v)
    speed_m_s: float | None = None
    duration_s: float | None = None
    tremor_m: float = 0.0
    clockwise: bool = False  # circles, as seen from behind (by the robot and the demonstrator)
    start_deg: float = 90.0  # circles: where they start, 0 = rightmost point, 90 = top
    seed: int | np.random.Generator = field(default=0, compare=False)
    from_rest: bool = False  # rise from hanging to the figure, draw, fall back (see module)


def figure_truth(spec: FigureSpec) -> tuple[str, str | None, int | None]:
    """(kind, direction, corners) that ``spec`` should be recognised as."""
    if spec.kind not in FIGURE_TRUTH:
        raise BadInput(f"unknown figure {spec.kind!r}; figures are {', '.join(FIGURES)}")
    kind, direction, corners = FIGURE_TRUTH[spec.kind]
    if direction is None and kind in ("circle", "triangle", "square"):
        direction = "cw" if spec.clockwise else "ccw"
    return kind, direction, corners


def figure_frames(motion: ArmMotion) -> tuple[int, int]:
    """The first and last frame of the drawn figure: where the wrist is on the board.

    Frames between them may be off the board (a cross's pen-up move belongs to the figure).

    Raises
    ------
    BadInput
        A motion without a board path (a recording), or one that never touches the board.
    """
    if motion.wrist_board_m is None:
        raise BadInput(f"{motion.source}: not a scripted figure (no wrist path on the board)")
    on = np.flatnonzero(np.all(np.isfinite(motion.wrist_board_m), axis=1))
    if on.size == 0:
        raise BadInput(f"{motion.source}: the wrist never touches the board")
    return int(on[0]), int(on[-1])


_DEFAULT_SPEED_M_S = 0.10


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise BadInput(f"{name} must be a positive number, got {value}")
    return value


def figure_path(spec: FigureSpec, fps: float = DEFAULT_FPS) -> NDArray[np.float64]:
    """The wrist path on the board (N, 2), metres, one point per frame at ``fps``.

    A cross's pen-up move between its strokes is NaN: nothing is drawn there.
    """
    uv, on = _figure(spec, fps)
    return uv if on.all() else np.where(on[:, None], uv, np.nan)


def _length(kind: str, size: float) -> float:
    """Path length of a figure of ``size``, metres."""
    if kind in ("circle", "circle-cw", "circle-ccw"):
        return np.pi * size
    # inscribed in the circle of diameter ``size``; a cross: the two diagonals of the inscribed
    # square and the pen-up move up its left side
    return {"triangle": 1.5 * np.sqrt(3) * size, "square": 2 * np.sqrt(2) * size,
            "cross": (2 + np.sqrt(0.5)) * size, "wave": WAVE_SWEEPS * size}.get(kind, size)


def _figure(spec: FigureSpec, fps: float) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The board path (N, 2) and which frames are on the board (N,); off the board (a cross's
    pen-up move) the path is where the wrist is over the board."""
    fps = check_fps(fps)
    if spec.kind not in FIGURES:
        raise BadInput(f"unknown figure {spec.kind!r}; figures are {', '.join(FIGURES)}")
    size = _positive("the figure size", spec.size_m)
    cu, cv = (float(c) for c in spec.centre_m)
    if not (np.isfinite(cu) and np.isfinite(cv)):
        raise BadInput(f"the figure centre must be finite, got {spec.centre_m}")
    length = np.pi * size if spec.kind == "circle" else _length(spec.kind, size)
    if spec.speed_m_s is not None and spec.duration_s is not None:
        raise BadInput("give the figure's speed or its duration, not both")
    if spec.duration_s is not None:
        duration = _positive("the duration", spec.duration_s)
    else:
        speed = _DEFAULT_SPEED_M_S if spec.speed_m_s is None else spec.speed_m_s
        duration = length / _positive("the speed", speed)
    n = max(2, int(round(duration * fps)) + 1)
    s = np.linspace(0.0, 1.0, n)
    on = np.ones(n, dtype=bool)
    if spec.kind == "hline":
        uv = np.stack([cu - size / 2 + size * s, np.full(n, cv)], axis=1)
    elif spec.kind == "vline":
        uv = np.stack([np.full(n, cu), cv + size / 2 - size * s], axis=1)
    elif spec.kind == "circle":
        sign = -1.0 if spec.clockwise else 1.0
        theta = np.radians(spec.start_deg) + sign * 2.0 * np.pi * s
        uv = np.stack([cu + size / 2 * np.cos(theta), cv + size / 2 * np.sin(theta)], axis=1)
    else:
        uv, on = _new_figure(spec.kind, size, cu, cv, s, spec)
    tremor = float(spec.tremor_m)
    if not (np.isfinite(tremor) and tremor >= 0):
        raise BadInput(f"the tremor amplitude must be >= 0, got {tremor}")
    if tremor > 0:
        rng = np.random.default_rng(spec.seed)
        uv = uv + rng.normal(0.0, tremor, size=uv.shape)
    return uv, on


_LINES = {"line-left": (1.0, 0.0, -1.0, 0.0), "line-right": (-1.0, 0.0, 1.0, 0.0),
          "line-up": (0.0, -1.0, 0.0, 1.0), "line-down": (0.0, 1.0, 0.0, -1.0)}


def _new_figure(kind: str, size: float, cu: float, cv: float, s: NDArray[np.float64],
                spec: FigureSpec) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Board path of the figures beyond the thesis's three, at path fractions s (N,)."""
    n = len(s)
    on = np.ones(n, dtype=bool)
    half = size / 2
    if kind in _LINES:
        u0, v0, u1, v1 = (half * c for c in _LINES[kind])
        return np.stack([cu + u0 + (u1 - u0) * s, cv + v0 + (v1 - v0) * s], axis=1), on
    if kind in ("circle-cw", "circle-ccw"):
        sign = -1.0 if kind == "circle-cw" else 1.0
        theta = np.radians(spec.start_deg) + sign * 2.0 * np.pi * s
        return np.stack([cu + half * np.cos(theta), cv + half * np.sin(theta)], axis=1), on
    if kind == "wave":  # eased at the turning points, like a hand waving
        phase = np.pi * WAVE_SWEEPS * s
        return np.stack([cu - half * np.cos(phase), np.full(n, cv)], axis=1), on
    corners = figure_waypoints(FigureSpec(kind, size_m=size, centre_m=(cu, cv),
                                          clockwise=spec.clockwise))
    if kind in ("triangle", "square"):
        return resample_by_arc_length(corners[0], n), on
    # cross: stroke, pen-up move (off the board), stroke, at one speed
    first, second = corners
    lift = np.linalg.norm(second[0] - first[-1])
    stroke = np.linalg.norm(first[-1] - first[0])
    total = 2 * stroke + lift
    t = s * total
    uv = np.empty((n, 2))
    a = t <= stroke
    b = t >= stroke + lift
    uv[a] = first[0] + (t[a] / stroke)[:, None] * (first[1] - first[0])
    uv[b] = second[0] + ((t[b] - stroke - lift) / stroke)[:, None] * (second[1] - second[0])
    mid = ~(a | b)
    frac = (t[mid] - stroke) / lift
    uv[mid] = first[1] + frac[:, None] * (second[0] - first[1])
    on[mid] = False
    return uv, on


def figure_waypoints(spec: FigureSpec) -> tuple[NDArray[np.float64], ...]:
    """The figure's pen-down strokes as corner points on the board, in drawing order.

    Lines: start and end; triangle and square: closed (K + 1, 2) corner lists; cross: its two
    strokes (the first from top right to bottom left, the second from top left to bottom
    right, as UTD-MHAD's performers draw an X). Circles and waves: their sampled paths.
    """
    size, (cu, cv) = float(spec.size_m), (float(c) for c in spec.centre_m)
    half = size / 2
    if spec.kind == "triangle":  # equilateral, first corner at the top
        r = half
        sign = -1.0 if spec.clockwise else 1.0
        ang = np.pi / 2 + sign * 2 * np.pi / 3 * np.arange(4)
        return (np.stack([cu + r * np.cos(ang), cv + r * np.sin(ang)], axis=1),)
    corner = half / np.sqrt(2)  # the inscribed square's half side
    if spec.kind == "square":  # from the top-left corner
        c = np.array([[-1, 1], [-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
        if spec.clockwise:
            c = c[::-1]
        return (np.array([cu, cv]) + corner * c,)
    if spec.kind == "cross":
        return (np.array([[cu + corner, cv + corner], [cu - corner, cv - corner]]),
                np.array([[cu - corner, cv + corner], [cu + corner, cv - corner]]))
    if spec.kind in _LINES:
        u0, v0, u1, v1 = (half * c for c in _LINES[spec.kind])
        return (np.array([[cu + u0, cv + v0], [cu + u1, cv + v1]]),)
    path = figure_path(FigureSpec(spec.kind, size_m=size, centre_m=spec.centre_m,
                                  clockwise=spec.clockwise, start_deg=spec.start_deg))
    return (path,)


def two_segment_ik(
    wrist_m: ArrayLike, geometry: ArmGeometry = ArmGeometry()
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Unit upper-arm and forearm directions (each (N, 3)) that put the wrist at ``wrist_m``.

    ``wrist_m`` (N, 3) is relative to the shoulder, in the body frame. The elbow lies on the
    circle of points at ``upper_arm_m`` from the shoulder and ``forearm_m`` from the wrist; the
    swivel angle picks its place, measured from the lowest point of the circle towards the
    demonstrator's right.

    Raises
    ------
    BadInput
        A target farther than the arm's reach or closer than |upper - forearm|.

    The arm directions come from two-segment inverse kinematics: with the shoulder-wrist distance
    d, the law of cosines gives the angle between the upper arm and the shoulder-wrist axis, and
    the elbow's place on its circle about that axis is the swivel angle (0 = hanging straight down,
    positive = rotated outwards, to the demonstrator's right). This is the usual analytic
    redundancy parameter of a 7-DoF human arm (e.g. Tolani, Goswami and Badler, "Real-time inverse
    kinematics techniques for anthropomorphic limbs", Graphical Models 62, 2000).
    """
    l1 = _positive("the upper-arm length", geometry.upper_arm_m)
    l2 = _positive("the forearm length", geometry.forearm_m)
    w = np.atleast_2d(np.asarray(wrist_m, dtype=float))
    if w.ndim != 2 or w.shape[1] != 3 or not np.all(np.isfinite(w)):
        raise BadInput(f"wrist targets must be finite (N, 3) points, got shape {w.shape}")
    d = np.linalg.norm(w, axis=1)
    bad = np.flatnonzero((d > l1 + l2 + 1e-12) | (d < abs(l1 - l2) - 1e-12) | (d == 0))
    if bad.size:
        k = int(bad[0])
        raise BadInput(
            f"wrist target {np.round(w[k], 4).tolist()} m is {d[k]:.3f} m from the shoulder, "
            f"outside the arm's reach [{abs(l1 - l2):.3f}, {l1 + l2:.3f}] m "
            f"({bad.size} of {len(w)} points unreachable)"
        )
    axis = w / d[:, None]
    down = np.array([0.0, 0.0, -1.0])
    a = down - (axis @ down)[:, None] * axis
    na = np.linalg.norm(a, axis=1)
    # Straight above or below the shoulder the "down" reference is undefined: use "right".
    right = np.array([0.0, -1.0, 0.0])
    a_alt = right - (axis @ right)[:, None] * axis
    a = np.where(na[:, None] > 1e-9, a, a_alt)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(a, axis)  # a turned a quarter towards the demonstrator's right
    phi = np.radians(geometry.swivel_deg)
    normal = np.cos(phi) * a + np.sin(phi) * b
    cos_alpha = np.clip((l1**2 + d**2 - l2**2) / (2 * l1 * d), -1.0, 1.0)
    sin_alpha = np.sqrt(1.0 - cos_alpha**2)
    upper = cos_alpha[:, None] * axis + sin_alpha[:, None] * normal
    lower = w - l1 * upper
    lower /= np.linalg.norm(lower, axis=1, keepdims=True)
    return upper, lower


def make_figure(
    spec: FigureSpec,
    fps: float = DEFAULT_FPS,
    board: Board = Board(),
    geometry: ArmGeometry = ArmGeometry(),
) -> ArmMotion:
    """The arm motion that draws ``spec`` on ``board`` at ``fps`` frames per second.

    With ``spec.from_rest`` the arm hangs for `REST_HOLD_S`, rises in `REST_MOVE_S` to the
    figure's first pose, draws, and falls back the same way; `figure_frames` gives the drawing's
    frames. During a cross's pen-up move the wrist leaves the board (`PEN_UP_M`) and comes
    back at the second stroke's start; it is marked off the board (NaN) since nothing is drawn.
    """
    fps = check_fps(fps)
    uv, on = _figure(spec, fps)
    body = board.to_body(uv)
    body[~on, 0] -= PEN_UP_M * _arch(on)  # the board's normal is the body's x
    upper, lower = two_segment_ik(body, geometry)
    wrist = uv if on.all() else np.where(on[:, None], uv, np.nan)
    if spec.from_rest:
        upper, lower, wrist = _from_rest(upper, lower, wrist, fps, body[[0, -1]], geometry)
    times = np.arange(len(upper)) / fps
    source = f"figure:{spec.kind} size={spec.size_m:g}m centre={tuple(spec.centre_m)}"
    if spec.from_rest:
        source += " from rest"
    return ArmMotion(times, upper, lower, source, fps, wrist_board_m=wrist)


def _arch(on: NDArray[np.bool_]) -> NDArray[np.float64]:
    """(frames off the board,) how high the pen is over each of them, as a fraction of its
    highest: a sine's arch over each run of frames off the board."""
    out: list[NDArray[np.float64]] = []
    off = np.flatnonzero(~on)
    for run in np.split(off, np.flatnonzero(np.diff(off) > 1) + 1) if off.size else []:
        out.append(np.sin(np.pi * np.arange(1, len(run) + 1) / (len(run) + 1)))
    return np.concatenate(out) if out else np.zeros(0)


def rest_frames(fps: float) -> tuple[int, int]:
    """(hold, move): the frames the arm hangs (`REST_HOLD_S`) and the frames it takes to rise
    or fall (`REST_MOVE_S`) at ``fps``, as a figure from rest has them at each end."""
    return max(1, int(round(REST_HOLD_S * fps))), max(2, int(round(REST_MOVE_S * fps)))


def eased_fractions(frames: int) -> NDArray[np.float64]:
    """(frames,) fractions strictly between 0 and 1, eased by smoothstep 3s^2 - 2s^3: how far
    along a move each of its frames is."""
    s = np.arange(1, frames + 1) / (frames + 1)
    return np.asarray(3 * s**2 - 2 * s**3)


def _from_rest(upper: NDArray[np.float64], lower: NDArray[np.float64], uv: NDArray[np.float64],
               fps: float, ends_m: NDArray[np.float64], geometry: ArmGeometry
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Prepend a hang and a rise, append a fall and a hang: the wrist moves from hanging onto
    the figure's first point (``ends_m[0]``, body frame) and off its last (``ends_m[1]``)
    along `_reach`, eased (`eased_fractions`)."""
    hold, move = rest_frames(fps)
    eased = eased_fractions(move)
    hang = np.asarray(HANGING) * (geometry.upper_arm_m + geometry.forearm_m)
    first, last = ends_m
    up_u, up_l = two_segment_ik(_reach(hang, first, eased), geometry)
    off_u, off_l = two_segment_ik(_reach(hang, last, eased)[::-1], geometry)
    rest = np.repeat(np.asarray(HANGING)[None], hold, axis=0)
    off = np.full((hold + move, 2), np.nan)
    return (np.concatenate([rest, up_u, upper, off_u, rest]),
            np.concatenate([rest, up_l, lower, off_l, rest]),
            np.concatenate([off, uv, off]))


def _reach(hang_m: NDArray[np.float64], point_m: NDArray[np.float64],
           fractions: NDArray[np.float64]) -> NDArray[np.float64]:
    """Wrist points (N, 3) at ``fractions`` of the way from the hanging wrist ``hang_m`` to
    ``point_m`` on the board: a cubic Bezier curve that leaves along the arm's swing forward
    (its first control point a third of the way round, at full reach) and arrives along the
    board's normal (its last `PEN_LIFT_M` behind the point, see there)."""
    reach = float(np.linalg.norm(hang_m))
    behind = point_m - np.array([PEN_LIFT_M, 0.0, 0.0])  # the board's normal is the body's x
    swing = reach * slerp(hang_m / reach, behind / np.linalg.norm(behind), np.array([1 / 3]))[0]
    swing[0] = min(swing[0], behind[0])
    t = fractions[:, None]
    return np.asarray((1 - t) ** 3 * hang_m + 3 * (1 - t) ** 2 * t * swing
                      + 3 * (1 - t) * t ** 2 * behind + t ** 3 * point_m)


_SPEC_KEYS = {
    "size": "size_m",
    "speed": "speed_m_s",
    "duration": "duration_s",
    "tremor": "tremor_m",
    "seed": "seed",
    "u": "u",
    "v": "v",
    "clockwise": "clockwise",
    "start": "start_deg",
    "rest": "from_rest",
}
_TRUE, _FALSE = ("1", "true", "yes", "on"), ("0", "false", "no", "off")


def parse_figure_spec(text: str) -> FigureSpec:
    """Parse ``KIND[:key=value,...]`` (a command-line figure) into a `FigureSpec`.

    Keys: size (m), speed (m/s), duration (s), tremor (m), seed (int), u and v (the centre on
    the board, m), clockwise (yes/no), start (deg), rest (yes/no: from rest and back).

    >>> parse_figure_spec("circle:size=0.15,u=0.02,clockwise=yes")
    FigureSpec(kind='circle', size_m=0.15, centre_m=(0.02, 0.0), speed_m_s=None, \
duration_s=None, tremor_m=0.0, clockwise=True, start_deg=90.0, seed=0, from_rest=False)
    >>> parse_figure_spec("cross:rest=yes").from_rest
    True
    """
    kind, _, rest = text.strip().partition(":")
    kind = kind.strip()
    if kind not in FIGURES:
        raise BadInput(f"unknown figure {kind!r}; figures are {', '.join(FIGURES)}")
    fields: dict[str, object] = {}
    centre = [0.0, 0.0]
    for item in filter(None, (i.strip() for i in rest.split(","))):
        key, sep, value = (p.strip() for p in item.partition("="))
        if not sep or key not in _SPEC_KEYS:
            raise BadInput(
                f"figure option {item!r} is not KEY=VALUE with KEY one of {', '.join(_SPEC_KEYS)}"
            )
        if key in ("clockwise", "rest"):
            if value.lower() not in _TRUE + _FALSE:
                raise BadInput(f"{key} must be yes or no, got {value!r}")
            fields[_SPEC_KEYS[key]] = value.lower() in _TRUE
            continue
        try:
            number = int(value) if key == "seed" else float(value)
        except ValueError:
            raise BadInput(f"figure option {key} needs a number, got {value!r}") from None
        if key in ("u", "v"):
            centre["uv".index(key)] = float(number)
        else:
            fields[_SPEC_KEYS[key]] = number
    return FigureSpec(kind, centre_m=(centre[0], centre[1]), **fields)  # type: ignore[arg-type]

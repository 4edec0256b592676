"""The simulated world behind an interface: what the main job, the colour-table training, the
benchmark, the camera view and the fuzzy imitation ask of a simulator (DESIGN.md §2).

A `SimWorld` holds named bodies (``robot``, ``demonstrator``; ``actor``, ``imitator`` on a fuzzy
stage), poses their joints kinematically, renders a body's camera with its ground truth
(`RenderedView`: the image, which marker each pixel shows, the true marker centres), and gives
a position-controlled `RobotBackend` for an arm. `open_world` builds the main job's scene; it
and `robotlib.backends.stage.open_stage` are the only ways to get a world: only
`robotlib/backends/` constructs or imports the PyBullet world (tests/test_architecture.py).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from types import TracebackType
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.backends.base import RobotBackend
from robotlib.common.errors import BadInput
from robotlib.robots.description import Marker

if TYPE_CHECKING:
    from robotlib.backends.scene import Scene

ROBOT, DEMONSTRATOR = "robot", "demonstrator"
GRAVITY_M_S2 = 9.81  # every world has gravity (DESIGN.md §15)


#: A keep-out region of a board: (u0, v0, u1, v1), metres, u0 < u1 and v0 < v1.
KeepOut = tuple[float, float, float, float]
MAX_BOARD_TILT_DEG = 90.0  # tilted back as far as a table (its surface facing up)


@dataclass(frozen=True)
class BoardPose:
    """A rigid drawing board: the centre of its surface in V, the yaw of the direction it faces
    away from (a vertical board's surface faces -x of its frame, towards the drawer, who looks
    along +x), its width and height, its tilt back (radians about u: 0 vertical, its top edge
    going away from the drawer as it grows; pi/2 a table, its surface facing up and v pointing
    away from the drawer) and its keep-out regions (`KeepOut` rectangles in board u, v: already
    inked or covered, never drawn in). Board coordinates (u, v), metres from the centre: u to
    the drawer's right, v up the board (away from the drawer on a table)."""

    centre_m: tuple[float, float, float]
    yaw_rad: float
    size_m: tuple[float, float]
    tilt_rad: float = 0.0
    keep_out_m: tuple[KeepOut, ...] = ()

    @property
    def axes(self) -> NDArray[np.float64]:
        """(3, 3) rows: the drawer's viewing direction (into the board), u (right), v (up the
        board)."""
        c, s = np.cos(self.yaw_rad), np.sin(self.yaw_rad)
        into, u, up = np.array([c, s, 0.0]), np.array([s, -c, 0.0]), np.array([0.0, 0.0, 1.0])
        ct, st = np.cos(self.tilt_rad), np.sin(self.tilt_rad)
        return np.array([ct * into - st * up, u, ct * up + st * into])

    def to_board(self, points_m: ArrayLike) -> NDArray[np.float64]:
        """Points in V (..., 3) -> (depth behind the surface, u, v) (..., 3), metres."""
        return (np.asarray(points_m, dtype=float) - np.array(self.centre_m)) @ self.axes.T

    def moved(self, depth_m: float) -> BoardPose:
        """The same board ``depth_m`` further along its normal (away from the drawer;
        negative: towards them)."""
        centre = np.array(self.centre_m) + float(depth_m) * self.axes[0]
        cx, cy, cz = (float(v) for v in centre)
        return replace(self, centre_m=(cx, cy, cz))

    def to_world(self, uv_m: ArrayLike, depth_m: float = 0.0) -> NDArray[np.float64]:
        """Board points (..., 2) at ``depth_m`` behind the surface -> points in V (..., 3)."""
        uv = np.asarray(uv_m, dtype=float)
        d = np.concatenate([np.full(uv.shape[:-1] + (1,), depth_m), uv], axis=-1)
        return d @ self.axes + np.array(self.centre_m)

    def to_list(self) -> list[float]:
        """The board as a flat list (a robot's memory holds lists of numbers): centre, yaw,
        size, tilt, then four numbers per keep-out rectangle."""
        return [*map(float, self.centre_m), float(self.yaw_rad), *map(float, self.size_m),
                float(self.tilt_rad), *(float(x) for k in self.keep_out_m for x in k)]

    @classmethod
    def from_list(cls, values: Sequence[float]) -> BoardPose:
        """The board of `to_list` (six numbers, without tilt and keep-outs, is a vertical board
        without any, as written before the tilt). The list crosses the NAOqi protocol: BadInput,
        in one line, for anything else than 6, 7 or 7 + 4k finite numbers."""
        try:
            x = [float(v) for v in values]
        except (TypeError, ValueError):
            raise BadInput(f"a board is a list of numbers, got {values!r:.80}") from None
        if len(x) < 6 or (len(x) > 7 and (len(x) - 7) % 4) or not np.all(np.isfinite(x)):
            raise BadInput(f"a board is 6, 7 or 7 + 4k finite numbers (centre, yaw, size, tilt, "
                           f"keep-outs), got {len(x)}: {x!r:.80}")
        rest = x[7:]
        keep = tuple((rest[i], rest[i + 1], rest[i + 2], rest[i + 3])
                     for i in range(0, len(rest) - 3, 4))
        return cls((x[0], x[1], x[2]), x[3], (x[4], x[5]), x[6] if len(x) > 6 else 0.0, keep)

    def describe(self) -> dict[str, Any]:
        """The board as metrics.json and the logs state it: centre, yaw and tilt (degrees),
        size and keep-out rectangles."""
        return {"centre_m": list(self.centre_m), "yaw_deg": float(np.degrees(self.yaw_rad)),
                "tilt_deg": float(np.degrees(self.tilt_rad)), "size_m": list(self.size_m),
                "keep_out_m": [list(k) for k in self.keep_out_m]}


@dataclass(frozen=True, eq=False)
class PenTrace:
    """What the pen did, sampled at every physics step (DESIGN.md §15): contact force on the
    board (N), where the tip touched it (board u, v, m), how far the tip sank into it (m), the
    spring's compression (m). ``down``: the force exceeded the pen's inking threshold."""

    times_s: NDArray[np.float64]  # (K,)
    uv_m: NDArray[np.float64]  # (K, 2), NaN where the tip does not touch
    force_n: NDArray[np.float64]  # (K,)
    penetration_m: NDArray[np.float64]  # (K,)
    compression_m: NDArray[np.float64]  # (K,)
    down: NDArray[np.bool_]  # (K,)
    board: BoardPose

    def strokes(self) -> list[NDArray[np.int64]]:
        """Index runs of consecutive pen-down samples, one per stroke."""
        return runs(self.down)


MAX_LISTED_CONTACTS = 20  # contacts listed one by one in a summary (all are counted)
BOARD = "board"  # what a link touched: the robot's board, or another link of its own


@dataclass(frozen=True, eq=False)
class CollisionTrace:
    """The contacts of a robot's links with its board or its own body that are not drawing
    (the pen's tip on the board) and not between adjacent links (DESIGN.md §15): one row per
    physics step and pair of things in contact, with the pair's total normal force and its
    deepest point (on the board's face for the board, else on ``link``). ``other`` is `BOARD`
    or the robot's other link."""

    steps: NDArray[np.int64]  # (K,) the physics step
    times_s: NDArray[np.float64]  # (K,)
    link: tuple[str, ...]  # (K,) the robot's link
    other: tuple[str, ...]  # (K,)
    force_n: NDArray[np.float64]  # (K,)
    point_m: NDArray[np.float64]  # (K, 3) in V

    @property
    def pairs(self) -> list[tuple[str, str]]:
        """Each row's pair, as (link, other)."""
        return list(zip(self.link, self.other, strict=True))

    def episodes(self) -> list[NDArray[np.int64]]:
        """Row indices of each contact: a pair touching over consecutive physics steps, in the
        order the contacts began."""
        out: list[NDArray[np.int64]] = []
        pairs = self.pairs
        for pair in dict.fromkeys(pairs):
            rows = np.array([i for i, p in enumerate(pairs) if p == pair], dtype=np.int64)
            out += [rows[r] for r in runs_of_steps(self.steps[rows])]
        return sorted(out, key=lambda r: int(self.steps[r[0]]))

    def summary(self) -> dict[str, Any]:
        """metrics.json's ``execution.collisions``: how many contacts (`episodes`), when the
        first began, the largest normal force, the robot's links that touched, and each
        contact's pair, start, physics steps, largest force and where it pressed hardest (the
        first `MAX_LISTED_CONTACTS`)."""
        eps = self.episodes()
        contacts = []
        for rows in eps[:MAX_LISTED_CONTACTS]:
            k = rows[np.argmax(self.force_n[rows])]
            contacts.append({"link": self.link[k], "other": self.other[k],
                             "start_s": float(self.times_s[rows[0]]),
                             "steps": int(len(rows)), "max_force_n": float(self.force_n[k]),
                             "point_m": [float(v) for v in self.point_m[k]]})
        return {"count": len(eps),
                "first_time_s": float(self.times_s[eps[0][0]]) if eps else None,
                "max_force_n": float(self.force_n.max()) if eps else 0.0,
                "links": sorted(set(self.link) | {o for o in self.other if o != BOARD}),
                "contacts": contacts}


def runs_of_steps(steps: NDArray[np.int64]) -> list[NDArray[np.int64]]:
    """Index runs of consecutive step numbers (sorted, distinct).

    >>> [r.tolist() for r in runs_of_steps(np.array([3, 4, 5, 9, 10]))]
    [[0, 1, 2], [3, 4]]
    """
    if not len(steps):
        return []
    cut = np.flatnonzero(np.diff(steps) != 1) + 1
    return list(np.split(np.arange(len(steps)), cut))


def runs(mask: NDArray[np.bool_]) -> list[NDArray[np.int64]]:
    """Index runs of consecutive True values.

    >>> [r.tolist() for r in runs(np.array([True, False, True, True]))]
    [[0], [2, 3]]
    """
    d = np.diff(np.concatenate([[0], np.asarray(mask, dtype=np.int8), [0]]))
    return [np.arange(a, b) for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1),
                                             strict=True)]


@dataclass(frozen=True, eq=False)
class RenderedView:
    """One rendered camera image and its ground truth."""

    rgb: NDArray[np.uint8]  # (H, W, 3)
    marker_index: NDArray[np.int8]  # (H, W): index into `markers`, -1 where no marker shows
    object_ids: NDArray[np.int32]  # (H, W): the body each pixel shows (-1: background)
    markers: tuple[Marker, ...]  # of the body the labels refer to
    marker_positions: dict[str, NDArray[np.float64]]  # role -> (3,) true centre in V, metres
    camera_pose: NDArray[np.float64]  # 4x4 camera link pose in V (x forward, z up)
    board_ids: tuple[int, ...] = ()  # the object ids of the boards in view

    def class_labels(self, class_names: tuple[str, ...]) -> NDArray[np.uint8]:
        """(H, W) class indices into ``class_names`` (0 where no marker shows)."""
        out = np.zeros(self.marker_index.shape, dtype=np.uint8)
        for i, m in enumerate(self.markers):
            out[self.marker_index == i] = class_names.index(m.colour)
        return out

    @property
    def board_mask(self) -> NDArray[np.bool_]:
        """(H, W): pixels that show a board."""
        return np.isin(self.object_ids, self.board_ids)


class SimWorld(Protocol):
    """A simulated world (see the module doc). A context manager: it owns a physics client."""

    def pose(self, body: str, joints: Mapping[str, float]) -> None:
        """Put a body's joints at these positions at once (radians; set-up, not motion)."""

    def render(self, camera: str = "top", viewer: str = ROBOT, target: str = DEMONSTRATOR
               ) -> RenderedView:
        """``viewer``'s camera image, labelled with ``target``'s markers."""

    def backend(self, arm: str, body: str = ROBOT, max_speed_rad_s: float | None = None
                ) -> RobotBackend:
        """A position-controlled backend for one arm of a body in this world."""

    def add_board(self, pose: BoardPose) -> None:
        """Stand a rigid drawing board in the world (for the robot's pen)."""

    def render_view(self, eye_m: ArrayLike, target_m: ArrayLike, width_px: int, height_px: int,
                    fov_deg: float = 50.0) -> NDArray[np.uint8]:
        """An RGB image (H, W, 3) from a free camera (a scene view), with the ink shown."""

    def close(self) -> None: ...

    def __enter__(self) -> SimWorld: ...

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None: ...


def open_world(scene: Scene, with_demonstrator: bool = True) -> SimWorld:
    """The main job's world: the robot, and (unless not asked for) the demonstrator and their
    board, as `scene` places them."""
    from robotlib.backends.pybullet_backend import World

    return World(scene, with_demonstrator=with_demonstrator)

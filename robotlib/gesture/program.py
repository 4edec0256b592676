"""Read a demonstration of several figures as a program: its figures in order, repetitions
compressed, and where each figure was relative to the others.

`read_program` cuts a hand path where the arm rests between figures (`rest_cuts`) and reads
each piece as one demonstration (`read_gesture`); a path without a rest in it is read as one
figure, exactly as `read_gesture` reads it. `read_ink_program` reads a robot's ink strokes
with the same recogniser, a figure being strokes that lie together (`group_strokes`).
`Program` writes the figures with repetition (``[{"repeat": 3, "figure": {...}}]``) and
`Layout` their centres and sizes in units of the first figure's size.

    reading = read_program(path_m, in_air=True); reading.program.as_json()
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput
from robotlib.gesture.clean import strokes_box
from robotlib.gesture.read import pen_down_strokes, read_gesture
from robotlib.gesture.recognise import recognise_strokes
from robotlib.gesture.records import Figure, FigureName, GestureReading

# A rest is the hand hanging: at most this fraction of the path's farthest reach ahead of the
# shoulder, below it. On the 111 UTD-MHAD clips' true hand paths (world frame, 15 fps) the
# hand at rest at a clip's ends is at -0.15..0.09 of the farthest reach, and a clip's frames
# between its first and last drawing frame never come back nearer than 0.27 of it (a1_s4_*);
# a scripted arm hangs at 0.
REST_FORWARD_FRACTION = 0.2
MIN_REST_FRAMES = 3  # a rest that cuts two figures apart lasts this long (0.2 s at 15 fps)
# A piece between rests is a figure only if its drawing part is at least this fraction of the
# largest one's size (a fidget between two rests is not a figure).
MIN_SIZE_FRACTION = 0.25
# Two ink strokes belong to one figure when their boxes come nearer than this fraction of the
# larger box's diagonal (a cross's two strokes cross; a program's figures stand apart).
GROUP_GAP_FRACTION = 0.1


@dataclass(frozen=True, eq=False)
class ProgramItem:
    """One step of a program: a figure drawn ``repeat`` times in a row."""

    figure: Figure  # the first of them as read
    repeat: int = 1

    def as_dict(self) -> dict[str, object]:
        return {"repeat": int(self.repeat), "figure": self.figure.as_dict()}


@dataclass(frozen=True, eq=False)
class Program:
    """Figures in order, consecutive ones of the same name written once with a repeat."""

    items: tuple[ProgramItem, ...]

    @classmethod
    def of(cls, figures: Sequence[Figure]) -> Program:
        """The program of figures read in order, repetitions compressed."""
        items: list[ProgramItem] = []
        for f in figures:
            if items and items[-1].figure.name == f.name:
                items[-1] = ProgramItem(items[-1].figure, items[-1].repeat + 1)
            else:
                items.append(ProgramItem(f))
        return cls(tuple(items))

    @property
    def names(self) -> tuple[FigureName, ...]:
        """Every figure's name, repetitions written out."""
        return tuple(i.figure.name for i in self.items for _ in range(i.repeat))

    @property
    def text(self) -> str:
        """``circle ccw*3, line left``."""
        return ", ".join(i.figure.name.label + (f"*{i.repeat}" if i.repeat > 1 else "")
                         for i in self.items)

    def as_json(self) -> list[dict[str, object]]:
        return [i.as_dict() for i in self.items]


@dataclass(frozen=True, eq=False)
class Layout:
    """Where each figure was: centres (K, 2) and sizes (K,) on one plane, metres."""

    centres_m: NDArray[np.float64]
    sizes_m: NDArray[np.float64]

    @classmethod
    def of(cls, strokes: Sequence[Sequence[NDArray[np.float64]]]) -> Layout:
        """Each figure's box centre and size (its larger side) from its strokes on a common
        plane."""
        boxes = [strokes_box(s) for s in strokes]
        return cls(np.array([0.5 * (lo + hi) for lo, hi in boxes]).reshape(-1, 2),
                   np.array([float(np.max(hi - lo)) for lo, hi in boxes]))

    def as_dict(self) -> dict[str, object]:
        """Centres relative to the first figure's, and sizes, in units of the first figure's
        size (``unit_m``), and the whole program's box in the same units."""
        unit = float(self.sizes_m[0]) if len(self.sizes_m) and self.sizes_m[0] > 0 else 1.0
        rel = (self.centres_m - self.centres_m[0]) / unit
        half = 0.5 * self.sizes_m[:, None] / unit
        box = (rel + half).max(axis=0) - (rel - half).min(axis=0)
        return {"unit_m": round(unit, 4),
                "figures": [{"centre": [round(float(c[0]), 3), round(float(c[1]), 3)],
                             "size": round(float(s / unit), 3)}
                            for c, s in zip(rel, self.sizes_m, strict=True)],
                "box": [round(float(box[0]), 3), round(float(box[1]), 3)]}


@dataclass(frozen=True, eq=False)
class ProgramReading:
    """A demonstration read as a program: each figure's reading in order (its own plane and
    drawing part), the program, and the layout on the first figure's plane."""

    readings: tuple[GestureReading, ...]
    program: Program
    layout: Layout

    def strokes(self, clean: bool) -> tuple[tuple[NDArray[np.float64], ...], ...]:
        """Each figure's strokes to draw, laid out as demonstrated: the clean figure's
        (``clean``; the path's for a drawing read as ``other``) or the path's pen-down
        strokes, each on its own plane, moved so that its box centre is where the layout has
        it. A single figure's are its reading's, unmoved."""
        own = tuple(tuple(r.figure.strokes) if clean and r.figure.kind != "other"
                    else pen_down_strokes(r) for r in self.readings)
        if len(own) == 1:
            return own
        out = []
        for strokes, centre in zip(own, self.layout.centres_m, strict=True):
            lo, hi = strokes_box(strokes)
            shift = centre - 0.5 * (lo + hi)
            out.append(tuple(np.asarray(s, dtype=float) + shift for s in strokes))
        return tuple(out)


def rest_cuts(path_m: ArrayLike) -> list[int]:
    """The frames where a hand path is cut into figures: the middle of each rest
    (`REST_FORWARD_FRACTION`, at least `MIN_REST_FRAMES`) with moving frames before and after
    it."""
    p = np.asarray(path_m, dtype=float)
    ok = np.all(np.isfinite(p), axis=1)
    if ok.sum() == 0:
        return []
    x = np.where(ok, p[:, 0], np.nan)
    reach = float(np.nanmax(x))
    rest = ok & (x <= REST_FORWARD_FRACTION * max(reach, 0.0)) & (np.where(ok, p[:, 2], 0) < 0)
    moving = np.flatnonzero(ok & ~rest)
    if moving.size == 0:
        return []
    cuts = []
    i, last = int(moving[0]), int(moving[-1])
    while i < last:
        if rest[i]:
            j = i
            while rest[j + 1]:
                j += 1
            if j - i + 1 >= MIN_REST_FRAMES:
                cuts.append((i + j) // 2)
            i = j + 1
        else:
            i += 1
    return cuts


def read_program(path_m: ArrayLike, in_air: bool = False) -> ProgramReading:
    """Read a demonstration's hand path as a program (see the module doc).

    Each piece between two cuts (`rest_cuts`) keeps its rests at both ends, as a single
    demonstration from rest has, and is read by `read_gesture`; a piece whose hand does not
    move enough to be read, or whose drawing is much smaller than the largest
    (`MIN_SIZE_FRACTION`), is no figure. ``path_m`` and ``in_air`` as `read_gesture` takes
    them; the readings' frames index ``path_m``.

    Raises
    ------
    BadInput
        No piece could be read (see `read_gesture`).
    """
    p = np.asarray(path_m, dtype=float)
    cuts = rest_cuts(p)
    if not cuts:
        reading = read_gesture(p, in_air)
        return _program_of((reading,))
    finite = np.flatnonzero(np.all(np.isfinite(p), axis=1)) if p.ndim == 2 else np.array([])
    bounds = [int(finite[0]), *cuts, int(finite[-1])]
    readings: list[GestureReading] = []
    failures: list[str] = []
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        piece = np.full_like(p, np.nan)
        piece[a:b + 1] = p[a:b + 1]
        try:
            readings.append(read_gesture(piece, in_air))
        except BadInput as exc:
            failures.append(f"frames {a}-{b}: {exc}")
    if not readings:
        raise BadInput("no figure could be read between the rests (" + "; ".join(failures)
                       + ")")
    sizes = [_extent(r) for r in readings]
    kept = tuple(r for r, s in zip(readings, sizes, strict=True)
                 if s >= MIN_SIZE_FRACTION * max(sizes))
    return _program_of(kept)


def _extent(reading: GestureReading) -> float:
    lo, hi = strokes_box((reading.path_uv_m,))
    return float(np.max(hi - lo))


def _program_of(readings: tuple[GestureReading, ...]) -> ProgramReading:
    """The program and the layout of readings in order; the layout on the first one's plane
    (each drawing part's path projected onto it)."""
    plane = readings[0].plane
    strokes = [(r.path_uv_m,) if k == 0 else (plane.project(r.plane.lift(r.path_uv_m)),)
               for k, r in enumerate(readings)]
    return ProgramReading(readings, Program.of([r.figure for r in readings]),
                          Layout.of(strokes))


def _drawn(strokes: Sequence[ArrayLike]) -> Iterator[tuple[int, NDArray[np.float64]]]:
    """The strokes that hold a line, each with its index: its finite points, (K, 2), K >= 2."""
    for i, s in enumerate(strokes):
        a = np.asarray(s, dtype=float)
        a = a[np.all(np.isfinite(a), axis=1)] if a.ndim == 2 else a
        if a.ndim == 2 and a.shape[1] == 2 and len(a) >= 2:
            yield i, a


def group_strokes(strokes: Sequence[ArrayLike]) -> list[list[NDArray[np.float64]]]:
    """Ink strokes in the order drawn, grouped into figures: a stroke joins the figure before
    it when their boxes come within `GROUP_GAP_FRACTION` of the larger one's diagonal."""
    groups: list[list[NDArray[np.float64]]] = []
    for _, a in _drawn(strokes):
        if groups:
            lo, hi = strokes_box(groups[-1])
            slo, shi = a.min(axis=0), a.max(axis=0)
            gap = np.maximum(np.maximum(slo - hi, lo - shi), 0.0)
            size = max(float(np.linalg.norm(hi - lo)), float(np.linalg.norm(shi - slo)))
            if float(np.linalg.norm(gap)) <= GROUP_GAP_FRACTION * size:
                groups[-1].append(a)
                continue
        groups.append([a])
    return groups


@dataclass(frozen=True, eq=False)
class InkProgram:
    """A robot's ink read as a program: each figure (`recognise_strokes`), the program, and
    the layout on the board."""

    figures: tuple[Figure, ...]
    program: Program
    layout: Layout


def read_ink_program(strokes: Sequence[ArrayLike], drawn_in: Sequence[int] | None = None
                     ) -> InkProgram:
    """The robot's ink strokes (each (K, 2) board points, in the order drawn) as a program:
    grouped into figures, each read by the recogniser that reads a single figure's ink.

    ``drawn_in`` says, for each stroke, in which of the robot's figures (by the time it was
    drawn: between the robot's moves from one figure to the next) it was laid down; strokes
    of the same figure in a row are one group. Without it, strokes group by where they lie
    (`group_strokes`), which tells apart figures drawn side by side only.

    Raises
    ------
    BadInput
        No stroke of two points or more, or a group the recogniser cannot read.
    """
    if drawn_in is not None:
        if len(drawn_in) != len(strokes):
            raise BadInput(f"{len(drawn_in)} figure numbers for {len(strokes)} strokes")
        groups: list[list[NDArray[np.float64]]] = []
        last: int | None = None
        for i, a in _drawn(strokes):
            k = drawn_in[i]
            if groups and k == last:
                groups[-1].append(a)
            else:
                groups.append([a])
            last = k
    else:
        groups = group_strokes(strokes)
    if not groups:
        raise BadInput("the ink holds no stroke of two points or more")
    figures = tuple(recognise_strokes(g) for g in groups)
    return InkProgram(figures, Program.of(figures), Layout.of(groups))

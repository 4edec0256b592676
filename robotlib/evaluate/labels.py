"""Which action a demonstration shows, the figure it should give, and the figure a run
recognised (DESIGN.md §14, §16).

A motion's action is its ``--labels`` CSV row, else its UTD-MHAD-style name (``a9_s1_t2.trc``
shows ``a9``), and its subject likewise (the CSV's ``subject`` column, else the name's ``s1``);
a scripted figure is its own action, with no subject. What an action should give is the table of
actions (`robotlib.gesture.actions`), as a `FigureName` and as a drawing class (hline, vline,
circle, other). `Recognised.of` reads a run's metrics.json ``drawing`` section (the figures
where present, else the classes) and judges it in the same vocabulary.

>>> utd_action("a10_s2_t4.trc"), utd_subject("a10_s2_t4.trc"), utd_action("walk.bvh") is None
('a10', 's2', True)
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from robotlib.common.errors import BadInput
from robotlib.gesture.actions import action_table
from robotlib.gesture.records import FigureName
from robotlib.motion.figures import figure_truth
from robotlib.motion.program import parse_program

UTD_NAME = re.compile(r"^(a\d+)_(s\d+)_t\d+$")
SIDES = ("demo", "robot")  # the demonstrator's drawing and the robot's, as metrics.json names them


@dataclass(frozen=True)
class Label:
    """A demonstration's action and what it should give (None where it gives no figure)."""

    action: str
    name: str | None = None
    figure: FigureName | None = None
    drawing_class: str | None = None  # in the vocabulary of drawing.demo_class/robot_class
    subject: str | None = None  # who demonstrated it, where known
    # a demonstration of several figures: what each should be read as, in order, and what
    # kind of composition it is (`composition_kind`)
    program: tuple[FigureName, ...] | None = None
    composition: str | None = None

    @property
    def expects(self) -> bool:
        """Whether the label says what figure the demonstration should give."""
        return self.figure is not None or self.drawing_class is not None


def program_names(program: Any) -> tuple[FigureName, ...] | None:
    """The figures of a program in its metrics.json form (`Program.as_json`), repetitions
    written out; None when it is not one."""
    if not isinstance(program, list):
        return None
    out: list[FigureName] = []
    for item in program:
        name = FigureName.of(item.get("figure")) if isinstance(item, dict) else None
        repeat = item.get("repeat") if isinstance(item, dict) else None
        if name is None or not isinstance(repeat, int):
            return None
        out += [name] * repeat
    return tuple(out)


def program_correct(expected: tuple[FigureName, ...] | None,
                    read: tuple[FigureName, ...] | None) -> bool | None:
    """Whether a program was read as expected: as many figures, each matching its label
    (`FigureName.matches`); None when nothing is expected."""
    if expected is None:
        return None
    return read is not None and len(read) == len(expected) and all(
        e.matches(r) for e, r in zip(expected, read, strict=True))


def known_label(action: str) -> Label:
    """An action with what the table of actions says of it (only its name if it says nothing)."""
    entry = action_table().get(action)
    if entry is None:
        return Label(action)
    return Label(action, entry.name, entry.figure, entry.drawing_class)


def utd_action(path: str | Path) -> str | None:
    """The action of a UTD-MHAD-style file name, or None."""
    m = UTD_NAME.match(Path(path).stem)
    return m.group(1) if m else None


def utd_subject(path: str | Path) -> str | None:
    """The subject of a UTD-MHAD-style file name (``s3``), or None."""
    m = UTD_NAME.match(Path(path).stem)
    return m.group(2) if m else None


class Labels:
    """The actions of recorded motions: a labels CSV's rows, by file, over the file names."""

    def __init__(self, rows: dict[str, Label] | None = None) -> None:
        self.rows = dict(rows or {})

    @classmethod
    def read(cls, path: Path) -> Labels:
        """A CSV with a header: ``motion`` (a file's name, stem, or path from the current
        folder) and ``action``; optional
        ``figure`` (``kind`` or ``kind direction``) and ``class`` (hline, vline, circle, other),
        which default to what the table of actions says of the action, and ``subject`` (who
        demonstrated it; default the file's UTD-style name's)."""
        try:
            with Path(path).open(newline="") as f:
                reader = csv.DictReader(f)
                fields = set(reader.fieldnames or ())
                if not {"motion", "action"} <= fields:
                    raise BadInput(f"--labels {path}: needs a header with the columns motion "
                                   f"and action, got {', '.join(sorted(fields)) or 'none'}")
                rows: dict[str, Label] = {}
                for i, row in enumerate(reader, start=2):
                    motion, action = (row.get("motion") or "").strip(), (
                        row.get("action") or "").strip()
                    if not motion or not action:
                        raise BadInput(f"--labels {path}:{i}: a row needs a motion and an action")
                    known = known_label(action)
                    figure = (row.get("figure") or "").strip()
                    drawing_class = (row.get("class") or "").strip()
                    subject = (row.get("subject") or "").strip() or utd_subject(motion)
                    label = Label(action, known.name,
                                  FigureName.parse(figure) if figure else known.figure,
                                  drawing_class or known.drawing_class, subject)
                    rows[motion] = label
                    if "/" in motion:  # a path, as --motions takes them (from here)
                        rows[str(Path(motion).expanduser().resolve())] = label
        except OSError as exc:
            raise BadInput(f"--labels {path}: {exc.strerror or exc}") from None
        except (UnicodeDecodeError, csv.Error) as exc:
            raise BadInput(f"--labels {path}: not a readable CSV ({exc})") from None
        return cls(rows)

    def of_motion(self, path: str | Path) -> Label | None:
        """The label of a motion file: its CSV row (by path, name or stem), else its UTD-style
        name, else None."""
        p = Path(path)
        for key in (str(path), str(p.resolve()), p.name, p.stem):
            if key in self.rows:
                return self.rows[key]
        action = utd_action(p)
        return replace(known_label(action), subject=utd_subject(p)) if action else None


#: The kinds of demonstration `composition_kind` tells apart.
SINGLE, PAIR, TRIPLE, PROGRAM = "single", "pair", "triple", "program"


def composition_kind(parts: list[str]) -> str:
    """``single`` (one recording or figure), ``pair`` (two different ones), ``triple`` (one
    three times), or ``program`` (any other sequence)."""
    if len(parts) == 1:
        return SINGLE
    if len(parts) == 2 and parts[0] != parts[1]:
        return PAIR
    if len(parts) == 3 and len(set(parts)) == 1:
        return TRIPLE
    return PROGRAM


def of_cell(source: str, demo: str, labels: Labels) -> Label | None:
    """The label of a cell's demonstration (``source`` "figure" or "motion"); a scripted
    figure's is what its script says it is (`robotlib.motion.figures.figure_truth`). A
    composition of recordings (paths joined by ``+``) or a scripted program of several figures
    is labelled with the sequence of its parts' figures (None where one part has none)."""
    if source != "figure":
        parts = demo.split("+")
        if len(parts) == 1:
            return labels.of_motion(demo)
        each = [labels.of_motion(p) for p in parts]
        figures = [x.figure if x is not None else None for x in each]
        subjects = {x.subject for x in each if x is not None}
        return Label("+".join(x.action if x else "?" for x in each), None, None, None,
                     subjects.pop() if len(subjects) == 1 else None,
                     tuple(f for f in figures if f is not None)
                     if all(f is not None for f in figures) else None,
                     composition_kind(parts))
    specs = parse_program(demo).specs
    if len(specs) > 1:
        truth = parse_program(demo).truth()
        return Label(demo, f"scripted program {demo}", None, None, None,
                     tuple(FigureName(k, d) for k, d, _ in truth),
                     composition_kind([s.kind for s in specs]))
    known = known_label(specs[0].kind)
    kind, direction, _ = figure_truth(specs[0])
    return Label(demo, known.name or f"scripted {demo}", FigureName(kind, direction),
                 known.drawing_class)


@dataclass(frozen=True)
class Recognised:
    """What a run recognised on one side (the demonstrator's drawing or the robot's)."""

    label: str | None  # as shown in tables: a figure's "kind direction", or a class
    figure: FigureName | None  # the figure level's, where metrics.json has it
    drawing_class: str | None
    nothing: bool = False  # the robot drew nothing (``drawing.no_drawing_reason``): wrong

    @classmethod
    def of(cls, drawing: dict[str, Any], side: str) -> Recognised:
        figure = FigureName.of(drawing.get(f"{side}_figure"))
        cls_ = drawing.get(f"{side}_class")
        drawing_class = cls_ if isinstance(cls_, str) else None
        if side == "robot" and drawing.get("no_drawing_reason") is not None:
            return cls("nothing", None, None, nothing=True)
        return cls(figure.label if figure else drawing_class, figure, drawing_class)

    def correct(self, label: Label | None) -> bool | None:
        """Whether this is what the label says, in the richest vocabulary both have; None where
        the label expects nothing (no label, or one that gives no figure). Against a label
        that expects a figure, nothing recognised (no ink, nothing read) or a reading that
        cannot name it (only a class, for a wave) is wrong."""
        if label is None or not label.expects:
            return None
        if self.nothing:
            return False
        if self.figure is not None and label.figure is not None:
            return label.figure.matches(self.figure)
        if self.drawing_class is not None and label.drawing_class is not None:
            return self.drawing_class == label.drawing_class
        return False

"""Which action a demonstration shows, the figure it should give, and the figure a run
recognised (DESIGN.md §14, §16).

- A recorded motion's action comes from a ``--labels`` CSV if it names the file, else from a
  UTD-MHAD-style file name ``a<action>_s<subject>_t<trial>`` (``a9_s1_t2.trc`` shows ``a9``); a
  scripted figure is its own action (``circle``). Its subject (who demonstrated it, for the
  per-subject figures) likewise: the CSV's optional ``subject`` column, else the name's
  ``s<subject>``; a scripted figure has none.
- The figure an action should give is data (``actions.toml``), in two vocabularies: the figure
  level's (`Figure`: ``kind`` and an optional ``direction``, such as ``circle cw``) and the
  older class of ``drawing.demo_class`` / ``drawing.robot_class`` (``hline``, ``vline``,
  ``circle``, ``other``).
- What a run recognised is read from its metrics.json ``drawing`` section: ``demo_figure`` /
  ``robot_figure`` (``{"kind", "direction", ...}``) where present, else ``demo_class`` /
  ``robot_class``; it is judged in the same vocabulary.

>>> utd_action("a10_s2_t4.trc")
'a10'
>>> utd_action("walk.bvh") is None
True
>>> utd_subject("a10_s2_t4.trc"), utd_subject("walk.bvh")
('s2', None)
>>> Figure.parse("circle cw").matches(Figure("circle", "cw")), Figure("line").label
(True, 'line')
"""

from __future__ import annotations

import csv
import re
import tomllib
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path
from typing import Any

from robotlib.common.errors import BadInput
from robotlib.motion import FigureSpec
from robotlib.motion.figures import figure_truth

ACTIONS_FILE = Path(__file__).with_name("actions.toml")
UTD_NAME = re.compile(r"^(a\d+)_(s\d+)_t\d+$")
SIDES = ("demo", "robot")  # the demonstrator's drawing and the robot's, as metrics.json names them


@dataclass(frozen=True)
class Figure:
    """A figure as the figure level names it: ``kind`` (line, circle, triangle, square, cross,
    wave, other) and, where it has one, ``direction`` (left, up-left, cw, ...)."""

    kind: str
    direction: str | None = None

    @classmethod
    def parse(cls, text: str) -> Figure:
        """``"kind"`` or ``"kind direction"``."""
        parts = text.split()
        if not 1 <= len(parts) <= 2:
            raise BadInput(f"a figure is 'kind' or 'kind direction', got {text!r}")
        return cls(parts[0], parts[1] if len(parts) == 2 else None)

    @property
    def label(self) -> str:
        return self.kind if self.direction is None else f"{self.kind} {self.direction}"

    def matches(self, recognised: Figure) -> bool:
        """The recognised figure is this one: the same kind, and the same direction if this one
        has a direction."""
        return recognised.kind == self.kind and (
            self.direction is None or recognised.direction == self.direction)


@dataclass(frozen=True)
class Label:
    """A demonstration's action and what it should give (None where it gives no figure)."""

    action: str
    name: str | None = None
    figure: Figure | None = None
    drawing_class: str | None = None  # in the vocabulary of drawing.demo_class/robot_class
    subject: str | None = None  # who demonstrated it, where known

    @property
    def expects(self) -> bool:
        """Whether the label says what figure the demonstration should give."""
        return self.figure is not None or self.drawing_class is not None


@cache
def _table() -> dict[str, dict[str, Any]]:
    with ACTIONS_FILE.open("rb") as f:
        data = tomllib.load(f)
    return {name: entry for section in ("utd", "figures") for name, entry in
            data.get(section, {}).items()}


def known_label(action: str) -> Label:
    """An action with what ``actions.toml`` says of it (only its name if it says nothing)."""
    entry = _table().get(action)
    if entry is None:
        return Label(action)
    figure = entry.get("figure")
    return Label(action, entry.get("name"), Figure.parse(figure) if figure else None,
                 entry.get("class"))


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
        which default to what ``actions.toml`` says of the action, and ``subject`` (who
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
                                  Figure.parse(figure) if figure else known.figure,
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


def of_cell(source: str, demo: str, labels: Labels) -> Label | None:
    """The label of a cell's demonstration (``source`` "figure" or "motion"); a scripted
    figure's is what its script says it is (`robotlib.motion.figures.figure_truth`)."""
    if source != "figure":
        return labels.of_motion(demo)
    known = known_label(demo)
    kind, direction, _ = figure_truth(FigureSpec(kind=demo))
    return Label(demo, known.name or f"scripted {demo}", Figure(kind, direction),
                 known.drawing_class)


@dataclass(frozen=True)
class Recognised:
    """What a run recognised on one side (the demonstrator's drawing or the robot's)."""

    label: str | None  # as shown in tables: a figure's "kind direction", or a class
    figure: Figure | None  # the figure level's, where metrics.json has it
    drawing_class: str | None
    nothing: bool = False  # the robot drew nothing (``drawing.no_drawing_reason``): wrong

    @classmethod
    def of(cls, drawing: dict[str, Any], side: str) -> Recognised:
        fig = drawing.get(f"{side}_figure")
        figure = None
        if isinstance(fig, dict) and isinstance(fig.get("kind"), str):
            direction = fig.get("direction")
            figure = Figure(fig["kind"], direction if isinstance(direction, str) else None)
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

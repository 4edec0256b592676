"""The table of actions, ``actions.toml``: what each demonstration shows and the figure it
should give, read by the figure-level evaluation (`robotlib.gesture.evaluate`) and by the grid's
labels (`robotlib.evaluate.labels`) alike.

`action_table()` gives every action (UTD-MHAD's by number, ``a9``; the scripted figures by
name, ``circle``); ``action_table("utd")`` one section of the file.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from robotlib.gesture.records import FigureName

ACTIONS_FILE = Path(__file__).with_name("actions.toml")
SECTIONS = ("utd", "figures")


@dataclass(frozen=True)
class Action:
    """One row of the table: the action's name, the figure it should give and the same in the
    vocabulary of ``drawing.demo_class`` (None where the table names none)."""

    name: str | None
    figure: FigureName | None
    drawing_class: str | None


@cache
def _read() -> dict[str, dict[str, Action]]:
    with ACTIONS_FILE.open("rb") as f:
        data = tomllib.load(f)
    return {section: {action: Action(entry.get("name"),
                                     FigureName.parse(entry["figure"]) if entry.get("figure")
                                     else None, entry.get("class"))
                      for action, entry in data.get(section, {}).items()}
            for section in SECTIONS}


def action_table(section: str | None = None) -> dict[str, Action]:
    """The actions of one section of the table (``utd`` or ``figures``), or of both."""
    table = _read()
    if section is not None:
        return dict(table[section])
    return {action: row for rows in table.values() for action, row in rows.items()}

"""The scenes, as data: where the robots, the demonstrator and the boards stand (DESIGN.md §5).

One TOML file per kind of scene, beside this module: ``imitation.toml`` (the main job's scene,
and the variant for recorded motion), ``fuzzy.toml`` (where the imitator stands and looks for
each actor of the fuzzy imitation) and ``msi.toml`` (the 2-D board of the mental-state-inference
toy simulator). `load` reads one of them as plain data; the typed records are their users'
(`robotlib.backends.scene.Scene`, `robotlib.fuzzy.scenes.FuzzyScene`,
`robotlib.msi.world.WorldLayout`). Lengths in metres, angles in degrees or radians as the key
names say.
"""

from __future__ import annotations

import tomllib
from functools import cache
from importlib import resources
from typing import Any

from robotlib.common.errors import BadInput

KINDS = ("imitation", "fuzzy", "msi")


@cache
def _read(kind: str) -> dict[str, Any]:
    text = resources.files(__name__).joinpath(f"{kind}.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def load(kind: str) -> dict[str, Any]:
    """The scene data of ``kind`` (a fresh copy: callers may not change the cached one)."""
    if kind not in KINDS:
        raise BadInput(f"unknown scene kind {kind!r}; the kinds are {', '.join(KINDS)}")
    import copy

    return copy.deepcopy(_read(kind))

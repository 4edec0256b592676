"""Variants chosen by name: a small registry per step (perception, inverse model, backend, level)
of the main job (`robotlib.pipeline`).

A `Registry` maps a name to a factory. Looking up an unknown name is a `BadInput` that lists
the known ones, so a job's configuration can be checked when it is built, before any work.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Generic, TypeVar

from robotlib.common.errors import BadInput

T = TypeVar("T")


class Registry(Generic[T]):
    """Name -> entry, in registration order.

    >>> r = Registry("colour", {"red": 1, "green": 2})
    >>> r["green"], r.names
    (2, ('red', 'green'))
    >>> r["blue"]
    Traceback (most recent call last):
    ...
    robotlib.common.errors.BadInput: unknown colour 'blue'; choose one of red, green
    """

    def __init__(self, kind: str, entries: Mapping[str, T] | None = None) -> None:
        self.kind = kind
        self._entries: dict[str, T] = dict(entries or {})

    def register(self, name: str, entry: T) -> None:
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is registered twice")
        self._entries[name] = entry

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._entries)

    def check(self, name: str) -> str:
        """``name`` if it is registered, else BadInput."""
        if name not in self._entries:
            raise BadInput(f"unknown {self.kind} {name!r}; choose one of "
                           f"{', '.join(self._entries)}")
        return name

    def __getitem__(self, name: str) -> T:
        return self._entries[self.check(name)]

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

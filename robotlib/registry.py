"""Variants chosen by name: a small registry per step (perception, inverse model, backend, level)
of the main job (`robotlib.pipeline`); `Registry.of_type` selects the entries one user runs.

A registry maps a name to a factory; an unknown name is a `BadInput` listing the known ones,
so a job's configuration is checked when it is built, before any work.

>>> r = Registry("colour", {"red": 1, "green": 2})
>>> r["blue"]
Traceback (most recent call last):
...
robotlib.common.errors.BadInput: unknown colour 'blue'; choose one of red, green
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any, Generic, TypeVar

from robotlib.common.errors import BadInput

T = TypeVar("T")
S = TypeVar("S")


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

    def entries(self) -> Mapping[str, T]:
        """Every entry by name, in registration order."""
        return self._entries

    def register(self, name: str, entry: T) -> None:
        if name in self.entries():
            raise ValueError(f"{self.kind} {name!r} is registered twice")
        self._entries[name] = entry

    def of_type(self, kind: str, entry_type: type[S]) -> Registry[S]:
        """The entries that are ``entry_type`` instances, as a registry of ``kind`` that follows
        this one (one step's variants that one user can run).

        >>> r = Registry("number", {"one": 1, "half": 0.5})
        >>> r.of_type("whole number", int).names
        ('one',)
        """
        return _Selection(kind, self, entry_type)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.entries())

    def check(self, name: str) -> str:
        """``name`` if it is registered, else BadInput."""
        if name not in self.entries():
            raise BadInput(f"unknown {self.kind} {name!r}; choose one of "
                           f"{', '.join(self.entries())}")
        return name

    def __getitem__(self, name: str) -> T:
        return self.entries()[self.check(name)]

    def __contains__(self, name: object) -> bool:
        return name in self.entries()

    def __iter__(self) -> Iterator[str]:
        return iter(self.entries())


class _Selection(Registry[S]):
    """The entries of another registry that are of one type (`Registry.of_type`)."""

    def __init__(self, kind: str, source: Registry[Any], entry_type: type[S]) -> None:
        super().__init__(kind)
        self.source = source
        self.entry_type = entry_type

    def entries(self) -> Mapping[str, S]:
        return {n: e for n, e in self.source.entries().items() if isinstance(e, self.entry_type)}

    def register(self, name: str, entry: S) -> None:
        self.source.register(name, entry)

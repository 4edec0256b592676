"""The main job's steps, declared: each `Step` names the record types it requires and the ones
it provides, and each level (and the perception) is a registered `Chain` of steps (`chains()`).

A chain runs on `Records` (one record per type) holding its inputs; each step adds what it
provides (a step may provide a type again: it refines it). `unlinked` says which requirements
no earlier step nor the chain's inputs give; `listing` is what `robotlib steps` prints.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

from robotlib.common.errors import BadInput
from robotlib.registry import Registry

if TYPE_CHECKING:
    from robotlib.pipeline.config import ImitationConfig
    from robotlib.pipeline.inverse import InverseModel
    from robotlib.pipeline.messages import Sink
    from robotlib.pipeline.records import Observation, PerceivedFrame
    from robotlib.robots import Arm
    from vision.colour_table import ColourTable

R = TypeVar("R")
Progress = Callable[[int, int], None]


@dataclass
class Context:
    """What every step may use besides its records: the configuration, the robot's arm, the
    artefacts already loaded, where the messages go and whom to tell about progress."""

    config: ImitationConfig
    arm: Arm
    table: ColourTable | None = None
    model: InverseModel | None = None
    sink: Sink | None = None
    progress: Progress | None = None
    until: Callable[[Observation, PerceivedFrame], bool] | None = None  # a live camera's end
    seconds: dict[str, float] = field(default_factory=dict)  # each step's, as it ran


class Records:
    """The records of a run so far, one per type."""

    def __init__(self, *records: object) -> None:
        self._by_type: dict[type, object] = {}
        self.add(*records)

    def add(self, *records: object) -> None:
        for r in records:
            self._by_type[type(r)] = r

    def __contains__(self, kind: type) -> bool:
        return kind in self._by_type

    def __getitem__(self, kind: type[R]) -> R:
        found = self._by_type[kind]
        assert isinstance(found, kind)
        return found

    def get(self, kind: type[R]) -> R | None:
        return self[kind] if kind in self else None


class Step(Protocol):
    """One step: what it requires and provides, and where it is implemented."""

    @property
    def name(self) -> str: ...

    @property
    def requires(self) -> tuple[type, ...]: ...

    @property
    def provides(self) -> tuple[type, ...]: ...

    @property
    def module(self) -> str: ...

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        """The records it provides, in the order of ``provides``."""
        ...


@dataclass(frozen=True)
class Chain:
    """Steps run in order on records that hold ``inputs``."""

    name: str
    about: str
    inputs: tuple[type, ...]
    steps: tuple[Step, ...]

    def run(self, records: Records, context: Context) -> Records:
        missing = [k.__name__ for k in self.inputs if k not in records]
        if missing:
            raise BadInput(f"the {self.name} chain needs {', '.join(missing)}")
        for step in self.steps:
            t0 = time.perf_counter()
            out = step.run(records, context)
            context.seconds[step.name] = time.perf_counter() - t0
            if tuple(type(r) for r in out) != step.provides:
                raise TypeError(f"step {step.name} provided {[type(r).__name__ for r in out]}, "
                                f"not {[k.__name__ for k in step.provides]}")
            records.add(*out)
        return records

    def after(self, name: str) -> Chain:
        """The rest of the chain after step ``name``, on inputs that hold what the steps up
        to it gave (and those of the chain's inputs that the rest still needs)."""
        k = [s.name for s in self.steps].index(name) + 1
        given = [t for s in self.steps[:k] for t in s.provides]
        needed = {t for s in self.steps[k:] for t in s.requires}
        return Chain(f"{self.name} after {name}", self.about,
                     tuple(t for t in dict.fromkeys((*self.inputs, *given)) if t in needed),
                     self.steps[k:])


def unlinked(chain: Chain) -> list[str]:
    """Each requirement of a step that neither the chain's inputs nor an earlier step
    provides, as ``step: Type``."""
    have = set(chain.inputs)
    out = []
    for step in chain.steps:
        out += [f"{step.name}: {k.__name__}" for k in step.requires if k not in have]
        have.update(step.provides)
    return out


CHAINS: Registry[Chain] = Registry("chain")


def chains() -> Registry[Chain]:
    """The registry, with every chain in it (the modules that declare them register them)."""
    import robotlib.pipeline.reproduce  # noqa: F401
    import robotlib.pipeline.watch  # noqa: F401

    return CHAINS


def _names(kinds: Iterable[type]) -> str:
    return ", ".join(k.__name__ for k in kinds) or "-"


def listing(registry: Registry[Any] | None = None) -> str:
    """Each chain, its inputs and its steps in order: requires -> provides, and the module."""
    reg = chains() if registry is None else registry
    lines = []
    for name in reg:
        chain = reg[name]
        lines.append(f"{name}: {chain.about} (from {_names(chain.inputs)})")
        for step in chain.steps:
            lines.append(f"  {step.name:12s} {_names(step.requires)} -> {_names(step.provides)}"
                         f"  [{step.module}]")
    return "\n".join(lines)

"""The plugin host: what a plugin is, how plugins are found, and how messages reach them.

A `Plugin` declares ``name``, a one-line ``title`` and the ``topics`` it consumes, reads its
options in `Plugin.setup`, takes each message of its topics (`consume`) and draws a `View`
(`render`: an RGB image and a short text). To seek, the host makes the plugins afresh
(`PluginHost.reset`) and replays the log up to that time (station/timeline.py); a plugin needs
no seek code. A `ResultPlugin` shows a command's result folder instead (``fuzzy``, ``msi``).
Plugins are found through the entry-point group ``station.plugins`` (name = the plugin's name,
value = ``module:Class``, as in `simonw/llm`); `BUILTIN_ENTRY_POINTS` repeats the built-ins of
pyproject.toml for a source tree whose installed metadata predates them. An installed entry
point of that name wins; a plugin that fails to load is reported, not fatal to the others.
"""

from __future__ import annotations

import importlib.metadata as md
import json
from abc import ABC, abstractmethod
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from station.protocol import Message

GROUP = "station.plugins"

#: The built-in plugins, exactly as pyproject.toml registers them.
BUILTIN_ENTRY_POINTS: tuple[md.EntryPoint, ...] = tuple(
    md.EntryPoint(name, value, GROUP) for name, value in (
        ("raw", "station.plugins.raw:RawImage"),
        ("vision", "station.plugins.vision_tester:VisionTester"),
        ("stick", "station.plugins.stick:StickFigures"),
        ("imitation", "station.plugins.imitation:Imitation"),
        ("drawing", "station.plugins.drawing:Drawing"),
        ("fuzzy", "station.plugins.fuzzy:Fuzzy"),
        ("msi", "station.plugins.msi:Msi"),
    ))

MAX_RESULT_BYTES = 64 * 1024 * 1024


@dataclass(frozen=True, eq=False)
class View:
    """A rendered view: an RGB image (H, W, 3) uint8 and a short text summary."""

    image: NDArray[np.uint8]
    text: str = ""

    def __post_init__(self) -> None:
        img = self.image
        if not isinstance(img, np.ndarray) or img.dtype != np.uint8 or img.ndim != 3 \
                or img.shape[2] != 3 or 0 in img.shape:
            raise TypeError(f"a View's image is (H, W, 3) uint8, got "
                            f"{getattr(img, 'dtype', type(img))} {getattr(img, 'shape', '')}")


class Plugin(ABC):
    """Base class of station plugins (see the module docstring).

    ``options`` are strings from the command line (``--option key=value``) or the web page;
    a plugin reads the ones it knows and raises BadInput for a bad value.
    """

    name: ClassVar[str]
    title: ClassVar[str] = ""
    topics: ClassVar[tuple[str, ...]]

    def __init__(self, options: Mapping[str, str] | None = None) -> None:
        self.options: dict[str, str] = dict(options or {})
        self.consumed = 0
        self.log_start_ns: int | None = None
        self.setup()

    def setup(self) -> None:  # noqa: B027 - a hook, empty unless a plugin needs it
        """Read the options (BadInput for a bad value) and make the plugin's state; called
        once ``self.options`` is set."""

    @abstractmethod
    def consume(self, message: Message) -> None:
        """Take one message of one of ``topics`` (in log-time order)."""

    @abstractmethod
    def render(self) -> View:
        """The view of everything consumed so far (also before any message came)."""


class ResultPlugin(Plugin):
    """A plugin that shows the result files of a command (a folder written by ``--out DIR``)
    instead of log messages: ``result_file`` in that folder, of format ``result_format`` (a
    JSON object whose ``format`` field says so), written by ``produced_by``.

    `load` takes the checked JSON; `set_cursor` limits the view to the first ``steps`` samples
    (None: all of them); `n_steps` and `step_time_s` say what the samples are, so that
    ``station render --at T`` and ``--every N`` work as they do over a log.
    """

    topics: ClassVar[tuple[str, ...]] = ()
    result_file: ClassVar[str]
    result_format: ClassVar[str]
    produced_by: ClassVar[str]

    def __init__(self, options: Mapping[str, str] | None = None) -> None:
        self.cursor: int | None = None
        super().__init__(options)

    def consume(self, message: Message) -> None:  # no topics: never called
        pass

    @abstractmethod
    def load(self, data: dict[str, Any], folder: Path) -> None:
        """Take the result file's JSON (its format already checked); BadInput if it is wrong."""

    @property
    @abstractmethod
    def n_steps(self) -> int:
        """How many samples the loaded result has."""

    def step_time_s(self, k: int) -> float:
        """The time of sample ``k`` (seconds, or the step number where there is no clock)."""
        return float(k)

    def set_cursor(self, steps: int | None) -> None:
        if steps is not None and not 1 <= steps <= max(1, self.n_steps):
            raise BadInput(f"a cursor is 1..{self.n_steps} samples, got {steps}")
        self.cursor = steps


def read_result(cls: type[ResultPlugin], path: str | Path) -> tuple[dict[str, Any], Path]:
    """The result file of ``cls`` at ``path`` (its folder or the file itself), checked: size,
    strict JSON (finite numbers, bounded nesting), its ``format``; BadInput otherwise."""
    path = Path(path)
    file = path / cls.result_file if path.is_dir() else path
    if not file.exists():
        raise BadInput(f"{path}: no {cls.result_file} here; plugin {cls.name!r} shows the "
                       f"output folder of `{cls.produced_by}`")
    if not file.is_file():
        raise BadInput(f"{file} is not a regular file")
    try:
        size = file.stat().st_size
        if size > MAX_RESULT_BYTES:
            raise BadInput(f"{file}: {size} bytes, more than a result file has "
                           f"({MAX_RESULT_BYTES})")
        raw = file.read_bytes()
    except OSError as exc:
        raise BadInput(f"cannot read {file}: {exc.strerror or exc}") from None

    def no_constant(c: str) -> Any:
        raise BadInput(f"{file}: {c} in the file; numbers must be finite")

    try:
        data = json.loads(raw.decode("utf-8"), parse_constant=no_constant)
    except BadInput:
        raise
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError, ValueError):
        raise BadInput(f"{file} is not a JSON file (plugin {cls.name!r} reads the "
                       f"{cls.result_file} of `{cls.produced_by}`)") from None
    if not isinstance(data, dict) or data.get("format") != cls.result_format:
        got = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise BadInput(f"{file}: format {got!r}, plugin {cls.name!r} reads "
                       f"{cls.result_format!r} (from `{cls.produced_by}`)"[:200])
    return data, file.parent


@dataclass(frozen=True)
class PluginInfo:
    """A plugin found through the entry points: its name, where it lives, title and topics
    (or, for a result plugin, the file it reads), or why it could not be loaded."""

    name: str
    value: str
    title: str = ""
    topics: tuple[str, ...] = ()
    error: str | None = None
    builtin: bool = False
    result_file: str | None = None
    produced_by: str | None = None


def _entry_points() -> list[md.EntryPoint]:
    found = {ep.name: ep for ep in md.entry_points(group=GROUP)}
    for ep in BUILTIN_ENTRY_POINTS:
        found.setdefault(ep.name, ep)
    return [found[k] for k in sorted(found)]


def _load(ep: md.EntryPoint) -> type[Plugin]:
    obj = ep.load()
    if not (isinstance(obj, type) and issubclass(obj, Plugin)):
        raise TypeError(f"{ep.value} is not a station.plugins.Plugin subclass")
    if not isinstance(getattr(obj, "topics", None), tuple):
        raise TypeError(f"{ep.value} does not declare its topics (a tuple)")
    return obj


def discover() -> list[PluginInfo]:
    """Every plugin of the entry-point group, loaded to read its title and topics."""
    builtin = {ep.value for ep in BUILTIN_ENTRY_POINTS}
    out = []
    for ep in _entry_points():
        try:
            cls = _load(ep)
        except Exception as exc:  # noqa: BLE001 - a broken third-party plugin is reported
            out.append(PluginInfo(ep.name, ep.value, error=f"{type(exc).__name__}: {exc}",
                                  builtin=ep.value in builtin))
            continue
        res = issubclass(cls, ResultPlugin)
        out.append(PluginInfo(ep.name, ep.value, cls.title, tuple(cls.topics),
                              builtin=ep.value in builtin,
                              result_file=cls.result_file if res else None,  # type: ignore
                              produced_by=cls.produced_by if res else None))  # type: ignore
    return out


def plugin_class(name: str) -> type[Plugin]:
    """The plugin class registered as ``name``; BadInput if there is none or it is broken."""
    eps = {ep.name: ep for ep in _entry_points()}
    if name not in eps:
        raise BadInput(f"unknown plugin {name!r}; the plugins are: {', '.join(sorted(eps))}")
    try:
        return _load(eps[name])
    except Exception as exc:  # noqa: BLE001
        raise BadInput(f"plugin {name!r} ({eps[name].value}) cannot be loaded: "
                       f"{type(exc).__name__}: {exc}") from None


def parse_options(items: Iterable[str]) -> dict[str, str]:
    """``["key=value", ...]`` -> dict; BadInput for an item without '='."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise BadInput(f"a plugin option is key=value, got {item!r}")
        out[key.strip()] = value.strip()
    return out


@dataclass
class PluginHost:
    """Routes messages to the plugins that consume their topics and renders their views."""

    plugins: dict[str, Plugin] = field(default_factory=dict)
    messages: int = 0
    options: dict[str, str] = field(default_factory=dict)
    log_start_ns: int | None = None

    @classmethod
    def create(cls, names: Sequence[str], options: Mapping[str, str] | None = None,
               log_start_ns: int | None = None) -> PluginHost:
        if not names:
            raise BadInput("no plugin was chosen")
        host = cls({n: plugin_class(n)(options) for n in dict.fromkeys(names)},
                   options=dict(options or {}))
        host.set_log_start(log_start_ns)
        return host

    def set_log_start(self, log_start_ns: int | None) -> None:
        self.log_start_ns = log_start_ns
        for p in self.plugins.values():
            p.log_start_ns = log_start_ns

    def reset(self) -> None:
        """Every plugin made afresh with the same options (before a seek's replay)."""
        self.plugins = {n: type(p)(self.options) for n, p in self.plugins.items()}
        self.messages = 0
        self.set_log_start(self.log_start_ns)


    @property
    def topics(self) -> tuple[str, ...]:
        return tuple(sorted({t for p in self.plugins.values() for t in p.topics}))

    def dispatch(self, message: Message) -> None:
        self.messages += 1
        for p in self.plugins.values():
            if message.topic in p.topics:
                p.consume(message)
                p.consumed += 1

    def render(self, name: str) -> View:
        if name not in self.plugins:
            raise BadInput(f"plugin {name!r} is not running here; running: "
                           f"{', '.join(self.plugins)}")
        return self.plugins[name].render()


__all__ = ["BUILTIN_ENTRY_POINTS", "GROUP", "Plugin", "PluginHost", "PluginInfo",
           "ResultPlugin", "View", "discover", "parse_options", "plugin_class", "read_result"]

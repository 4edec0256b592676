"""The main job (DESIGN.md §3): the perception chain, the level's chain, the execution and the
measures, for `imitate`, `replay` (from a log's frames) and `record` (watching only).

Every input is read before any output is touched; results are staged and moved into the
output folder only when the run succeeded. The commands show progress (``watching``,
``executing``: `Progress` callbacks) and the summary (``report``); `robotlib steps` lists
the chains (`robotlib.pipeline.steps`).
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.common.output_files import (
    Kind,
    check_destination,
    check_output_folder,
    staged_outputs,
)
from robotlib.log import LogReader
from robotlib.models import load_colour_table
from robotlib.pipeline import messages
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.demonstration import demonstration
from robotlib.pipeline.execute import OpenBackend
from robotlib.pipeline.frame import observe_log
from robotlib.pipeline.inverse import INVERSE_MODELS, InverseModel
from robotlib.pipeline.measure import draw, measure, write_results
from robotlib.pipeline.reproduce import reproduce
from robotlib.pipeline.steps import Progress
from robotlib.pipeline.stick_figure import SOURCES
from robotlib.pipeline.watch import Watched, watch, watch_log
from robotlib.robots import load_robot
from vision.colour_table import ColourTable

#: The files `imitate` writes to its folder (a previous run's refused without ``force``).
IMITATE_OUTPUTS = ("metrics.json", "drawing.png", "joints.png", "scene.png", "perception.mcap")
#: The files `replay` writes (its log is never among them, nor replaced).
REPLAY_OUTPUTS = ("metrics.json", "drawing.png", "joints.png", "scene.png")
Report = Callable[[dict[str, Any]], None]
Step = Callable[[float, NDArray[np.float64]], None]


@dataclass(frozen=True, eq=False)
class Inputs:
    """What a run reads, loaded before any output is touched: the colour table (when the
    perception sees frames) and the inverse model."""

    table: ColourTable | None
    model: InverseModel


def load_inputs(config: ImitationConfig) -> Inputs:
    """Read the run's artefacts (BadInput, one line, for a missing or damaged one)."""
    table = load_colour_table(config.colour_table) if SOURCES[
        config.perception].needs_frames else None
    arm = load_robot(config.robot).arm("right")
    return Inputs(table, INVERSE_MODELS[config.inverse].build(arm, config.inverse_models,
                                                               config.inverse_workspace))


def finish(watched: Watched, config: ImitationConfig, out: Path,
           sink: messages.Sink | None = None, source: str | None = None,
           t_start: float | None = None, model: InverseModel | None = None,
           open_backend: OpenBackend | None = None, extra: dict[str, Any] | None = None,
           config_extra: dict[str, Any] | None = None, executing: Step | None = None,
           report: Report | None = None) -> dict[str, Any]:
    """Steps 6-11 of what was watched: the results written to ``out``, the execution's
    messages to ``sink``; ``extra``, ``config_extra``: more of metrics.json."""
    t0 = time.perf_counter()
    rep = reproduce(watched, config, on_step=executing, model=model, open_backend=open_backend)
    drawing = draw(watched, rep, config)
    metrics = measure(watched, rep, drawing, config)
    timing = replace(metrics.timing, reproduce_s=time.perf_counter() - t0,
                     total_s=None if t_start is None else time.perf_counter() - t_start)
    metrics = replace(metrics, timing=timing, replayed_from=source,
                      extra={**metrics.extra, **(extra or {})},
                      config={**metrics.config, **(config_extra or {})})
    if sink is not None:
        messages.write_execution(sink, watched.demo.n_frames, config.camera_fps,
                                 rep.targets, rep.execution)
    write_results(out, watched, rep, drawing, metrics, config,
                  (config_extra or {}).get("backend", config.backend))
    m = metrics.to_json()
    if report is not None:
        report(m)
    return m


def imitate(config: ImitationConfig, out: Path, write_log: bool = True,
            stream: Callable[[], contextlib.AbstractContextManager[messages.Sink]] | None = None,
            quiet: bool = False, force: bool = False, names: tuple[str, ...] = IMITATE_OUTPUTS,
            extra: Callable[[Path], None] | None = None, watching: Progress | None = None,
            executing: Step | None = None, report: Report | None = None) -> dict[str, Any]:
    """The whole job into the folder ``out`` (``names``: its files; ``extra``: a command's
    own files beside them); ``stream``: opens a live stream, once every input is read."""
    config.check_files()
    t_start = time.perf_counter()
    inputs_read = [p for p in (config.motion_path, config.colour_table,
                               config.inverse_models) if p is not None]
    out = check_output_folder(Path(out), names, force=force, inputs=inputs_read)
    demo = demonstration(config)
    inputs = load_inputs(config)
    logged = write_log and SOURCES[config.perception].needs_frames
    with contextlib.ExitStack() as streams:
        sinks = [streams.enter_context(stream())] if stream is not None else []
        with staged_outputs(out, names, force=force, inputs=inputs_read) as staging, \
                contextlib.ExitStack() as stack:
            if logged:
                sinks.append(stack.enter_context(
                    messages.open_log(staging.path / "perception.mcap", config)))
            sink = messages.Sinks(sinks) if sinks else None
            watched = watch(config, sink, watching, demo=demo, table=inputs.table)
            m = finish(watched, config, staging.path, sink, t_start=t_start,
                       model=inputs.model, executing=executing, report=report)
            if extra is not None:
                extra(staging.path)
    if not quiet:
        print(f"wrote {out}: {', '.join(staging.written)}")
    return m


def recorded_config(path: Path) -> ImitationConfig:
    """The configuration of the run that recorded a log (defaults if it does not say)."""
    with LogReader(path) as reader:
        raw = reader.info.metadata.get(messages.CONFIG_KEY)
    return ImitationConfig(figure=None) if raw is None else ImitationConfig.from_json(
        raw, str(path))


def replay(path: Path, out: Path, overrides: dict[str, Any], force: bool = False,
           perceiving: Progress | None = None, executing: Step | None = None,
           report: Report | None = None) -> dict[str, Any]:
    """Perceive a log's frames again and imitate, into ``out`` as `imitate` (the log itself
    never replaced); a damaged log is replayed from what can be read."""
    out = check_output_folder(Path(out), REPLAY_OUTPUTS, force=force, inputs=[path])
    config = replace(recorded_config(path), **{k: v for k, v in overrides.items()
                                               if v is not None})
    config.check_files(motion=False)
    inputs_read = [path, *(p for p in (config.colour_table, config.inverse_models)
                           if p is not None)]
    check_output_folder(out, REPLAY_OUTPUTS, force=force, inputs=inputs_read)
    inputs = load_inputs(config)
    logged = observe_log(Path(path), config)
    if logged.recovery is not None:
        print(f"{path}: {logged.recovery.describe()}", file=sys.stderr)
    with staged_outputs(out, REPLAY_OUTPUTS, force=force, inputs=inputs_read) as staging:
        watched = watch_log(logged, config, inputs.table, perceiving)
        m = finish(watched, config, staging.path, source=str(path), model=inputs.model,
                   executing=executing, report=report)
    print(f"wrote {out}: {', '.join(staging.written)}")
    return m


def check_record_destination(path: Path, kind: Kind, overwrite: bool = True) -> Path:
    """Where `record` writes its log: `check_destination`, except that missing parent folders
    are fine (made once every input is read) if the nearest existing one is a folder."""
    if path.parent.exists():
        return check_destination(path, kind, overwrite=overwrite)
    ancestor = path.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if ancestor.is_symlink() or not ancestor.is_dir():
        raise BadInput(f"{path}: {ancestor} is not a folder")
    return path


def record(config: ImitationConfig, out: Path, force: bool = False,
           watching: Progress | None = None) -> Watched:
    """Watch a demonstration and log it, without imitating it (the log visibly partial while
    it is written; an old one replaced, with ``force``, only when it is complete)."""
    config.check_files()
    if not SOURCES[config.perception].needs_frames:
        raise BadInput(f"--perception {config.perception} sees no frames: nothing to record")
    if out.suffix != ".mcap":
        raise BadInput(f"--out must name a .mcap file, got {out}")
    check_record_destination(out, "file", overwrite=force)
    demo = demonstration(config)
    table = load_colour_table(config.colour_table)
    out.parent.mkdir(parents=True, exist_ok=True)
    with messages.open_log(out, config, overwrite=force) as writer:
        watched = watch(config, writer, watching, demo=demo, table=table)
    seen = sum(p.has_figure for p in watched.perception.frames)
    print(f"wrote {out}: {watched.demo.n_frames} frames, {seen} with a stick figure")
    return watched

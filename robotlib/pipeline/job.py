"""The main job (DESIGN.md §3), `imitate`: the perception chain, the level's chain, the
execution and the measures (`finish`, which `robotlib.pipeline.recorded` replays a log with).

Every input is read before any output is touched; results are staged and moved into the
output folder only when the run succeeded. A command shows progress and the summary through
`Hooks`; `robotlib steps` lists the chains (`robotlib.pipeline.steps`).
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotlib.common.output_files import check_output_folder, staged_outputs
from robotlib.models import load_colour_table
from robotlib.pipeline import messages
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.demonstration import demonstration
from robotlib.pipeline.execute import OpenBackend
from robotlib.pipeline.ink_file import INK_FILE
from robotlib.pipeline.inverse import INVERSE_MODELS, InverseModel
from robotlib.pipeline.measure import draw, measure, write_results
from robotlib.pipeline.reproduce import reproduce
from robotlib.pipeline.steps import Progress
from robotlib.pipeline.stick_figure_step import SOURCES
from robotlib.pipeline.watch import Watched, watch
from robotlib.robots import load_robot
from vision.colour_table import ColourTable

#: The files `imitate` writes to its folder (a previous run's refused without ``force``).
IMITATE_OUTPUTS = ("metrics.json", INK_FILE, "drawing.png", "joints.png", "scene.png",
                   "perception.mcap")
Report = Callable[[dict[str, Any]], None]
ControlStep = Callable[[float, NDArray[np.float64]], None]  # the time and the joints


@dataclass(frozen=True)
class Hooks:
    """What a command shows as the job runs (by default nothing: an evaluation's cell)."""

    watching: Progress | None = None  # each frame watched (or perceived, from a log)
    executing: ControlStep | None = None  # each control step of the execution
    report: Report | None = None  # the metrics, once measured
    wrote: Callable[[Path, Sequence[str]], None] | None = None  # the files moved into place


NO_HOOKS = Hooks()


@dataclass(frozen=True)
class Extra:
    """More of metrics.json: the log replayed, when the run started (``total_s``), more
    sections and more of the configuration."""

    replayed_from: str | None = None
    t_start: float | None = None
    sections: dict[str, Any] = field(default_factory=dict)
    config: dict[str, Any] = field(default_factory=dict)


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
           sink: messages.Sink | None = None, model: InverseModel | None = None,
           open_backend: OpenBackend | None = None, extra: Extra = Extra(),
           hooks: Hooks = NO_HOOKS) -> dict[str, Any]:
    """Steps 6-11 of what was watched: the results written to ``out``, the execution's
    messages to ``sink`` (``model``: the inverse model, loaded; ``open_backend``: the robot
    to draw on, if not the configured backend)."""
    t0 = time.perf_counter()
    rep = reproduce(watched, config, on_step=hooks.executing, model=model,
                    open_backend=open_backend)
    drawing = draw(watched, rep, config)
    metrics = measure(watched, rep, drawing, config)
    total_s = None if extra.t_start is None else time.perf_counter() - extra.t_start
    timing = replace(metrics.timing, reproduce_s=time.perf_counter() - t0, total_s=total_s)
    metrics = replace(metrics, timing=timing, replayed_from=extra.replayed_from,
                      extra={**metrics.extra, **extra.sections},
                      config={**metrics.config, **extra.config})
    if sink is not None:
        messages.write_execution(sink, watched.demo.n_frames, config.camera_fps,
                                 rep.targets, rep.execution)
    write_results(out, watched, rep, drawing, metrics, config,
                  extra.config.get("backend", config.backend))
    m = metrics.to_json()
    if hooks.report is not None:
        hooks.report(m)
    return m


def imitate(config: ImitationConfig, out: Path, write_log: bool = True,
            stream: Callable[[], contextlib.AbstractContextManager[messages.Sink]] | None = None,
            force: bool = False, names: tuple[str, ...] = IMITATE_OUTPUTS,
            extra: Callable[[Path], None] | None = None, hooks: Hooks = NO_HOOKS
            ) -> dict[str, Any]:
    """The whole job into the folder ``out`` (``names``: its files; ``extra``: a command's
    own files beside them); ``stream``: opens a live stream, once every input is read."""
    config.check_files()
    t_start = time.perf_counter()
    inputs_read = [p for p in (*config.motion_paths, config.colour_table,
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
            watched = watch(config, sink, hooks.watching, demo=demo, table=inputs.table)
            m = finish(watched, config, staging.path, sink, inputs.model,
                       extra=Extra(t_start=t_start), hooks=hooks)
            if extra is not None:
                extra(staging.path)
    if hooks.wrote is not None:
        hooks.wrote(out, staging.written)
    return m

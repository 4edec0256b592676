"""The jobs around a perception log: `record` (watching only, into a log) and `replay` (a
log's frames perceived again, then the rest of the main job, as `robotlib.pipeline.job`).
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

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
from robotlib.pipeline.frame_step import observe_log
from robotlib.pipeline.ink_file import INK_FILE
from robotlib.pipeline.job import NO_HOOKS, Extra, Hooks, finish, load_inputs
from robotlib.pipeline.steps import Progress
from robotlib.pipeline.stick_figure_step import SOURCES
from robotlib.pipeline.watch import Watched, watch, watch_log

#: The files `replay` writes (its log is never among them, nor replaced).
REPLAY_OUTPUTS = ("metrics.json", INK_FILE, "drawing.png", "joints.png", "scene.png")


def recorded_config(path: Path) -> ImitationConfig:
    """The configuration of the run that recorded a log (defaults if it does not say)."""
    with LogReader(path) as reader:
        raw = reader.info.metadata.get(messages.CONFIG_KEY)
    return ImitationConfig(figure=None) if raw is None else ImitationConfig.from_json(
        raw, str(path))


def replay(path: Path, out: Path, overrides: dict[str, Any], force: bool = False,
           hooks: Hooks = NO_HOOKS) -> dict[str, Any]:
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
        watched = watch_log(logged, config, inputs.table, hooks.watching)
        m = finish(watched, config, staging.path, model=inputs.model,
                   extra=Extra(replayed_from=str(path)), hooks=hooks)
    if hooks.wrote is not None:
        hooks.wrote(out, staging.written)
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
        return watch(config, writer, watching, demo=demo, table=table)

"""Watching (steps 1-5 of DESIGN.md §3): the ``perception`` chain, frame -> markers -> stick
figure -> gaps, and the ways into it: `watch` (a simulated demonstration), `watch_log` (a
recorded log's frames) and `perceive` (observations as a camera delivers them).

The markers and stick-figure steps run frame by frame, one after the other, as the frames
come: a live camera's demonstration ends where a perceived frame says so (`Context.until`).
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

from robotlib.common.errors import BadInput
from robotlib.log import Recovery
from robotlib.models import load_colour_table
from robotlib.pipeline import messages
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.demonstration import Demonstration, demonstration
from robotlib.pipeline.frame_step import LoggedDemonstration, RenderClock, observe
from robotlib.pipeline.marker_step import MarkerObservation
from robotlib.pipeline.records import Observation, Observations, PerceivedFrame, Perception
from robotlib.pipeline.steps import CHAINS, Chain, Context, Progress, Records
from robotlib.pipeline.stick_figure_step import (
    SOURCES,
    StickFigureSource,
    bridge_gaps,
    max_gap_frames,
)
from robotlib.robots import load_robot
from vision.colour_table import ColourTable


@dataclass(frozen=True, eq=False)
class Watched:
    """What the robot saw: the demonstration and its perception, and what watching cost."""

    demo: Demonstration
    perception: Perception
    render_s: float = 0.0
    watch_s: float | None = None
    log_recovery: Recovery | None = None  # a replayed log that was damaged: what was lost


@dataclass(frozen=True, eq=False)
class MarkerFrames:
    """Steps 2-4 as the frames come: each observation with its markers (None where the source
    sees none or the frame was lost) and what finding them cost; ``source`` goes on to step
    5 (it registers on the first frames, then tracks)."""

    source: StickFigureSource
    frames: Iterable[tuple[Observation, MarkerObservation | None, float]]
    n_frames: int
    progress_told: bool


class Frame:
    name, module = "frame", "robotlib.pipeline.frame_step"
    requires, provides = (Demonstration,), (Observations,)

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        demo, config = records[Demonstration], context.config
        with_frames = SOURCES[config.perception].needs_frames
        clock = RenderClock()
        frames: Iterable[Observation] = observe(demo, config, with_frames, clock)
        if not with_frames:
            return (Observations(frames, demo.n_frames, demo.registration_frames,
                                 lambda: clock.seconds),)
        # The camera's frames first, then perception over them back to back, as from a
        # camera's frame buffer (the thesis, too, ran its networks on its logs, §4.6): the
        # renderer stands in for the camera, which costs the robot's CPU nothing; rendered
        # between two frames it left the perceiving core cold (`robotlib bench vision`).
        rendered = []
        for obs in frames:
            rendered.append(obs)
            if context.progress is not None:
                context.progress(obs.index + 1, demo.n_frames)
        return (Observations(rendered, demo.n_frames, demo.registration_frames,
                             lambda: clock.seconds, progress_told=True),)


class Markers:
    name, module = "markers", "robotlib.pipeline.marker_step"
    requires, provides = (Observations,), (MarkerFrames,)

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        seen = records[Observations]
        source = SOURCES[context.config.perception].build(context.table, seen.n_register)

        def frames() -> Iterator[tuple[Observation, MarkerObservation | None, float]]:
            for obs in seen.frames:
                t0 = time.perf_counter()
                found = None if obs.lost else source.markers(obs)
                yield obs, found, time.perf_counter() - t0

        return (MarkerFrames(source, frames(), seen.n_frames, seen.progress_told),)


class StickFigure:
    name, module = "stick figure", "robotlib.pipeline.stick_figure_step"
    requires, provides = (MarkerFrames,), (Perception,)

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        found = records[MarkerFrames]
        source, config = found.source, context.config
        progress = None if found.progress_told else context.progress
        names = load_robot("demonstrator").arm("right").joint_names
        out: list[PerceivedFrame] = []
        # the loop makes short-lived objects only: a full garbage collection of everything
        # loaded so far (numba's, PyBullet's) would land inside some frame's perception
        gc.collect()
        gc.freeze()
        try:
            for obs, seen, seconds in found.frames:
                p = source.lost(obs) if obs.lost else source.figure(obs, seen, seconds)
                out.append(p)
                if context.sink is not None and not obs.lost:
                    messages.write_frame(context.sink, obs, p, config.camera_fps, names)
                if progress is not None:
                    progress(obs.index + 1, found.n_frames)
                if context.until is not None and context.until(obs, p):
                    break
        finally:
            gc.unfreeze()
        finder = getattr(source, "finder", None)
        tracking = finder.counts.as_dict() if finder is not None else None
        return (Perception(tuple(out), tracking, source.segment_lengths()),)


class Gaps:
    name, module = "gaps", "robotlib.pipeline.stick_figure_step"
    requires, provides = (Perception, MarkerFrames), (Perception,)

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        p, source = records[Perception], records[MarkerFrames].source
        frames = bridge_gaps(p.frames, max_gap_frames(context.config.camera_fps),
                             source.upper_directions, source.wrist_ray)
        return (Perception(frames, p.tracking, p.segment_lengths),)


PERCEPTION = Chain("perception", "steps 1-5: what the robot's camera saw, as stick figures",
                   (Demonstration,), (Frame(), Markers(), StickFigure(), Gaps()))
CHAINS.register(PERCEPTION.name, PERCEPTION)


def perceive(observations: Iterable[Observation], config: ImitationConfig, n_register: int,
             table: ColourTable | None, sink: messages.Sink | None = None,
             progress: Progress | None = None, n_frames: int = 0,
             until: Callable[[Observation, PerceivedFrame], bool] | None = None) -> Perception:
    """Steps 2-5 over the observations, then the gaps bridged; every frame's messages go to
    ``sink``; ``until(observation, perceived)``: whether that frame ends the demonstration
    (the frame is kept)."""
    context = Context(config, load_robot(config.robot).arm("right"), table=table, sink=sink,
                      progress=progress, until=until)
    given = Records(Observations(observations, n_frames, n_register))
    return PERCEPTION.after("frame").run(given, context)[Perception]


def watch(config: ImitationConfig, sink: messages.Sink | None = None,
          progress: Progress | None = None, demo: Demonstration | None = None,
          table: ColourTable | None = None) -> Watched:
    """The demonstration, as the robot saw and perceived it (the perception chain); ``demo``
    and ``table`` when they are already loaded."""
    t0 = time.perf_counter()
    demo = demonstration(config) if demo is None else demo
    with_frames = SOURCES[config.perception].needs_frames
    if with_frames and table is None:
        table = load_colour_table(config.colour_table)
    context = Context(config, load_robot(config.robot).arm("right"), table=table,
                      sink=sink if with_frames else None, progress=progress)
    records = PERCEPTION.run(Records(demo), context)
    return Watched(demo, records[Perception], records[Observations].rendered_s(),
                   watch_s=time.perf_counter() - t0)


def watch_log(logged: LoggedDemonstration, config: ImitationConfig, table: ColourTable | None,
              progress: Progress | None = None) -> Watched:
    """A recorded log's demonstration, perceived again with this configuration."""
    if not SOURCES[config.perception].needs_frames and not logged.demo.has_truth:
        raise BadInput(f"the log has no ground truth: --perception {config.perception} "
                       "needs it")
    perception = perceive(logged.observations, config, logged.demo.registration_frames,
                          table, progress=progress, n_frames=logged.demo.n_frames)
    return Watched(logged.demo, perception, log_recovery=logged.recovery)

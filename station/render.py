"""Offline rendering of a plugin's views from a log (or, for a result plugin, from a command's
output folder): PNG files, or one MP4 video.

A view is taken after a camera frame's step (the frame and every message logged before the next
frame, so the frame's blobs, markers and stick figure are in it): at a time (``at_s``, seconds
from the log start: the state the page shows after seeking there, station/timeline.py), after
every ``every``-th frame, or once at the end of the log. Videos use
OpenCV's ``mp4v`` writer (in opencv-python-headless); a view whose size changes is padded or
cut to the first view's size.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.common.output_files import check_output_folder, staged_outputs
from robotlib.log import topics
from station.outputs import check_output_file, write_png_atomic
from station.plugins import PluginHost, ResultPlugin, View, plugin_class, read_result
from station.sources import LogSource, frame_steps
from station.timeline import Timeline, seek


@dataclass(frozen=True)
class Rendered:
    """What a render wrote: the files, how many views, messages read, and the last view."""

    paths: tuple[Path, ...]
    n_views: int
    n_messages: int
    last: View | None


def write_png(path: Path, image: NDArray[np.uint8]) -> None:
    write_png_atomic(path, image)


def output_names(plugin: str) -> tuple[str, ...]:
    """The files a render of ``plugin`` writes (a previous render's are refused without
    ``force``: `robotlib.common.output_files.check_output_folder`)."""
    return (f"{plugin}.png", f"{plugin}_*.png", f"{plugin}.mp4")


def _utf8(path: Path) -> bool:
    try:
        os.fsencode(path).decode("utf-8")
    except UnicodeDecodeError:
        return False
    return True


@contextlib.contextmanager
def _rendering(out_dir: str | Path, plugin: str, force: bool, source: str | Path
               ) -> Iterator[tuple[Path, Path]]:
    """(staging folder, output folder): the views are written to the first and moved into
    the second on success (`robotlib.common.output_files.staged_outputs`)."""
    out = Path(out_dir)
    with staged_outputs(out, output_names(plugin), force=force, inputs=[source]) as st:
        yield st.path, out


def _fit_to(image: NDArray[np.uint8], shape: tuple[int, ...]) -> NDArray[np.uint8]:
    h, w = shape[:2]
    out = np.full((h, w, 3), 255, np.uint8)
    hh, ww = min(h, image.shape[0]), min(w, image.shape[1])
    out[:hh, :ww] = image[:hh, :ww]
    return out


class _VideoOut:
    """An MP4 written to a temporary file beside ``path``, renamed into place by `finish`."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path, self.fps = check_output_file(path, "video"), fps
        self.tmp = path.with_name(f".{path.stem}.part-{os.getpid()}{path.suffix}")
        self._tmp_dir: str | None = None
        if not _utf8(self.tmp):  # OpenCV's writer is handed the path as UTF-8: not this one
            self._tmp_dir = tempfile.mkdtemp(prefix="station-video-")
            self.tmp = Path(self._tmp_dir) / f"video{path.suffix}"
        self.writer: cv2.VideoWriter | None = None
        self.shape: tuple[int, ...] = ()

    def add(self, image: NDArray[np.uint8]) -> None:
        if self.writer is None:
            h, w = image.shape[0] + image.shape[0] % 2, image.shape[1] + image.shape[1] % 2
            self.shape = (h, w, 3)
            self.writer = cv2.VideoWriter(str(self.tmp), cv2.VideoWriter.fourcc(*"mp4v"),
                                          self.fps, (w, h))
            if not self.writer.isOpened():
                raise BadInput(f"cannot write video {self.path} (OpenCV mp4v writer)")
        self.writer.write(cv2.cvtColor(_fit_to(image, self.shape), cv2.COLOR_RGB2BGR))

    def close(self) -> None:
        if self.writer is not None:
            self.writer.release()
            self.writer = None

    def finish(self) -> None:
        self.close()
        if not self.tmp.is_file():
            raise BadInput(f"no video frames were written to {self.path}")
        check_output_file(self.path, "video")
        if self._tmp_dir is None:
            os.replace(self.tmp, self.path)
        else:
            shutil.move(self.tmp, self.path)

    def discard(self) -> None:
        self.close()
        self.tmp.unlink(missing_ok=True)
        if self._tmp_dir is not None:
            shutil.rmtree(self._tmp_dir, ignore_errors=True)


def _add_view(image: NDArray[np.uint8], vid: _VideoOut | None, png: Path,
              paths: list[Path]) -> None:
    """One view: a frame of the video when there is one, else the PNG ``png`` (listed)."""
    if vid is not None:
        vid.add(image)
    else:
        write_png(png, image)
        paths.append(png)


def _finish(vid: _VideoOut | None, paths: list[Path]) -> None:
    """Move the video (if any) into place and list it."""
    if vid is not None:
        vid.finish()
        paths.append(vid.path)


def render(source: str | Path, plugin: str, out_dir: str | Path,
           options: Mapping[str, str] | None = None, at_s: float | None = None,
           every: int | None = None, video: bool = False, fps: float = 15.0,
           force: bool = False) -> Rendered:
    """Render ``plugin``'s views of ``source``: a perception log for the log plugins, the
    output folder (or result file) of a command for a result plugin (``fuzzy``, ``msi``).
    The views are written into the folder ``out_dir``, leaving its other files alone; one
    that holds a previous render's files of this plugin is refused unless ``force``."""
    check_output_folder(out_dir, output_names(plugin), force=force, inputs=[source])
    cls = plugin_class(plugin)
    if issubclass(cls, ResultPlugin):
        return render_result(source, plugin, out_dir, options, at_s, every, video, fps, force)
    if Path(source).is_dir():
        raise BadInput(f"plugin {plugin!r} shows a perception log (.mcap), and {source} is a "
                       "folder")
    return render_log(source, plugin, out_dir, options, at_s, every, video, fps, force)


def _moved(paths: list[Path], stage: Path, out: Path) -> tuple[Path, ...]:
    return tuple(out / p.relative_to(stage) for p in paths)


def render_result(source: str | Path, plugin: str, out_dir: str | Path,
                  options: Mapping[str, str] | None = None, at_s: float | None = None,
                  every: int | None = None, video: bool = False, fps: float = 15.0,
                  force: bool = False) -> Rendered:
    """Render a result plugin's view of a command's output: the whole result, the state at
    ``at_s`` (seconds for fuzzy, the step for msi), every ``every``-th sample, or a video."""
    if at_s is not None and every is not None:
        raise BadInput("give either --at or --every, not both")
    if every is not None and every < 1:
        raise BadInput(f"--every must be >= 1, got {every}")
    if at_s is not None and (at_s < 0 or at_s != at_s):
        raise BadInput(f"--at must be >= 0, got {at_s}")
    if at_s is not None and video:
        raise BadInput("--at renders one view; --video wants --every or the whole result")
    cls = plugin_class(plugin)
    assert issubclass(cls, ResultPlugin)
    data, folder = read_result(cls, source)
    view_plugin = cls(options)
    view_plugin.load(data, folder)
    n = view_plugin.n_steps
    check_output_folder(out_dir, output_names(plugin), force=force, inputs=[source])
    paths: list[Path] = []
    last: View | None = None
    with _rendering(out_dir, plugin, force, source) as (stage, out):
        if at_s is not None:
            k = max((i for i in range(n) if view_plugin.step_time_s(i) <= at_s + 1e-9),
                    default=0)
            view_plugin.set_cursor(k + 1)
            last = view_plugin.render()
            p = stage / f"{plugin}_at_{at_s:g}.png"
            write_png(p, last.image)
            paths.append(p)
            n_views = 1
        elif every is None and not video:
            last = view_plugin.render()
            p = stage / f"{plugin}.png"
            write_png(p, last.image)
            paths.append(p)
            n_views = 1
        else:
            step = every or 1
            vid = _VideoOut(stage / f"{plugin}.mp4", fps) if video else None
            n_views = 0
            try:
                for k in range(step, n + 1, step):
                    view_plugin.set_cursor(k)
                    last = view_plugin.render()
                    n_views += 1
                    _add_view(last.image, vid, stage / f"{plugin}_{k:06d}.png", paths)
                _finish(vid, paths)
            finally:
                if vid is not None:
                    vid.discard()
    return Rendered(_moved(paths, stage, out), n_views, n, last)


def render_log(log_path: str | Path, plugin: str, out_dir: str | Path,
               options: Mapping[str, str] | None = None, at_s: float | None = None,
               every: int | None = None, video: bool = False, fps: float = 15.0,
               force: bool = False) -> Rendered:
    """Render ``plugin``'s views of a log into ``out_dir`` (see the module docstring)."""
    if at_s is not None and every is not None:
        raise BadInput("give either --at or --every, not both")
    if every is not None and every < 1:
        raise BadInput(f"--every must be >= 1, got {every}")
    if at_s is not None and at_s < 0:
        raise BadInput(f"--at must be >= 0 seconds, got {at_s}")
    if at_s is not None and video:
        raise BadInput("--at renders one view; --video wants --every or the whole log")
    host = PluginHost.create([plugin], options)
    shown = host.plugins[plugin]
    if isinstance(shown, ResultPlugin):
        raise BadInput(f"plugin {plugin!r} shows the output folder of `{shown.produced_by}`, "
                       "not a log")
    check_output_folder(out_dir, output_names(plugin), force=force, inputs=[log_path])
    paths: list[Path] = []
    n_views = n_messages = 0
    last: View | None = None
    with LogSource(log_path, sorted({*host.topics, topics.FRAME})) as source, \
            _rendering(out_dir, plugin, force, log_path) as (stage, out):
        host.set_log_start(source.info.start_ns)
        if at_s is not None:  # the state at a time: the same replay as the page's seek
            tl = Timeline.of(source)
            n_messages = seek(source, host, tl, tl.position_of_time(at_s))
            if n_messages == 0:
                raise BadInput(f"{log_path}: no messages for plugin {plugin!r} up to {at_s} s "
                               f"(topics {', '.join(host.topics)})")
            last = host.render(plugin)
            p = stage / f"{plugin}_at_{at_s:g}s.png"
            write_png(p, last.image)
            paths.append(p)
            n_views = 1
        else:
            vid = _VideoOut(stage / f"{plugin}.mp4", fps) if video else None
            try:
                frames_seen = 0
                for step in frame_steps(source):
                    for m in step:
                        n_messages += 1
                        host.dispatch(m)
                    frames_seen += any(m.topic == topics.FRAME for m in step)
                    if every is not None and frames_seen % every == 0 or (
                            every is None and vid is not None):
                        last = host.render(plugin)
                        n_views += 1
                        _add_view(last.image, vid, stage / f"{plugin}_{frames_seen:06d}.png",
                                  paths)
                if n_messages == 0:
                    raise BadInput(f"{log_path}: the log has no messages for plugin "
                                   f"{plugin!r} (topics {', '.join(host.topics)})")
                if every is None and vid is None:
                    last = host.render(plugin)
                    n_views += 1
                    p = stage / f"{plugin}.png"
                    write_png(p, last.image)
                    paths.append(p)
                _finish(vid, paths)
            finally:
                if vid is not None:
                    vid.discard()
    return Rendered(_moved(paths, stage, out), n_views, n_messages, last)

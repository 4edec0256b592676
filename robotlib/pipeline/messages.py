"""The run's records as perception-log messages (the topics of `robotlib.log.topics`), and the
sinks they go to: the log writer and/or the live stream to a station (DESIGN.md §10-§11).

Per demonstration frame, at t = frame / fps: the camera frame, the blobs, the markers, the
perceived stick figure with its status, the controller's phase, and the simulation's ground
truth (the demonstrator's joints, marker centres and stick figure). The execution's targets and
joint states follow after the last frame.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from robotlib.backends.world import PenTrace
from robotlib.log import LogWriter, topics
from robotlib.log.schema import CameraFrame
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.execute import Execution
from robotlib.pipeline.records import Observation, PerceivedFrame, Targets
from vision.blobs import Blob
from vision.markers import JOINTS

CONFIG_KEY = "imitation_config"  # the log metadata field that records the run's configuration


def open_log(path: Path, config: ImitationConfig, overwrite: bool = True) -> LogWriter:
    """A new perception log for this run, its configuration in the metadata (visibly partial
    until it is closed complete: `LogWriter`)."""
    return LogWriter(path, metadata={CONFIG_KEY: config.to_json()}, overwrite=overwrite)


class Sink(Protocol):
    def write(self, topic: str, message: Mapping[str, Any], log_time_ns: int) -> None: ...


class Sinks:
    """Where the run's messages go: the perception log and/or a live stream to a station."""

    def __init__(self, sinks: Sequence[Sink]) -> None:
        self.sinks = list(sinks)

    def write(self, topic: str, message: Mapping[str, Any], log_time_ns: int) -> None:
        for s in self.sinks:
            s.write(topic, message, log_time_ns)


def frame_time_ns(i: int, fps: float) -> int:
    return int(round(i * 1e9 / fps))


def blob_message(b: Blob) -> dict[str, Any]:
    """A blob as the log records it (its colour is the class index, as a string)."""
    return {"colour": str(b.colour),
            "centre_px": [float(c) for c in b.centre_px],
            "area_px": float(b.area_px), "orientation_rad": float(b.orientation_rad),
            "major_px": float(b.major_axis_px), "minor_px": float(b.minor_axis_px),
            "bbox_px": [float(b.bbox_px[0]), float(b.bbox_px[1]),
                        float(b.bbox_px[0] + b.bbox_px[2] - 1),
                        float(b.bbox_px[1] + b.bbox_px[3] - 1)]}


def write_frame(sink: Sink, obs: Observation, p: PerceivedFrame, fps: float,
                truth_joint_names: Sequence[str]) -> None:
    """One frame's messages (see the module doc)."""
    i = obs.index
    t = frame_time_ns(i, fps) if obs.time_s is None else int(round(obs.time_s * 1e9))
    if obs.frame is not None and obs.camera_record is not None:
        cf = CameraFrame(seq=i, camera=obs.camera_record, data=obs.frame.to_bytes())
        sink.write(topics.FRAME, cf.to_message(), t)
    sink.write(topics.BLOBS, {"frame_seq": i, "blobs": [blob_message(b) for b in p.blobs]},
               t + 1)
    markers: dict[str, Any] = {}
    for joint in JOINTS:
        mk = p.markers.marker(joint) if p.markers is not None else None
        markers[joint] = None if mk is None else {
            "u_px": float(mk.centre_px[0]), "v_px": float(mk.centre_px[1]),
            "area_px": float(mk.area_px)}
    sink.write(topics.MARKERS, {"frame_seq": i, **markers}, t + 2)
    stick = [float(x) for x in p.stick] if p.has_figure else None
    sink.write(topics.STICK_FIGURE, {"frame_seq": i, "status": p.status, "stick_rad": stick},
               t + 3)
    if obs.truth is not None:
        sink.write(topics.TRUTH_JOINTS, {"names": list(truth_joint_names), "positions_rad":
                                         [float(x) for x in obs.truth.demo_q]}, t + 4)
        pos = obs.truth.marker_positions_m
        if pos:
            sink.write(topics.TRUTH_MARKERS, {f"{j}_m": [float(x) for x in pos[j]]
                                              for j in JOINTS}, t + 5)
        sink.write(topics.TRUTH_STICK_FIGURE, {"stick_rad": [float(x) for x in
                                                              obs.truth.stick]}, t + 6)
    sink.write(topics.CONTROLLER_STATE, {"state": "watching", "detail": obs.phase}, t + 7)


def write_execution(sink: Sink, n_frames: int, fps: float, targets: Targets,
                    execution: Execution) -> None:
    """The planned targets, then at every control step the measured joints (and the pen's
    contacts during that step), then "done"."""
    base_ns = int(round(n_frames / fps * 1e9))
    names = list(targets.names)
    for i, target in enumerate(targets.q):
        sink.write(topics.JOINT_TARGETS, {"names": names, "positions_rad":
                                          [float(x) for x in target], "target_index": i},
                   base_ns + i)
    pen = execution.pen
    edges = (np.searchsorted(pen.times_s, execution.times_s, side="right")
             if pen is not None else None)
    start = 0
    for k, (t, q) in enumerate(zip(execution.times_s, execution.measured, strict=True)):
        t_ns = base_ns + len(targets.q) + int(round(t * 1e9))
        sink.write(topics.JOINT_STATE, {"names": names, "positions_rad": [float(x) for x in q]},
                   t_ns)
        if pen is not None and edges is not None:
            sink.write(topics.PEN, pen_message(pen, start, int(edges[k])), t_ns)
            start = int(edges[k])
    reached = f"{int(execution.reached_in_time.sum())}/{len(execution.reached)} targets reached"
    sink.write(topics.CONTROLLER_STATE, {"state": "done", "detail": reached},
               base_ns + len(targets.q) + int(round(float(execution.times_s[-1]) * 1e9)) + 1)


def _num(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


def pen_message(trace: PenTrace, start: int, end: int) -> dict[str, Any]:
    """The pen's samples [start, end) and its board, as a `topics.PEN` message."""
    b = trace.board
    return {"board": {"centre_m": list(b.centre_m), "yaw_rad": float(b.yaw_rad),
                      "size_m": list(b.size_m), "tilt_rad": float(b.tilt_rad),
                      "keep_out_m": [list(k) for k in b.keep_out_m]},
            "samples": [{"t_s": float(trace.times_s[k]), "u_m": _num(trace.uv_m[k, 0]),
                         "v_m": _num(trace.uv_m[k, 1]), "force_n": float(trace.force_n[k]),
                         "penetration_m": float(trace.penetration_m[k]),
                         "compression_m": float(trace.compression_m[k]),
                         "down": bool(trace.down[k])} for k in range(start, end)]}

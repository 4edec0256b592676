"""An evaluation's results on disk: each cell's files under ``cells/<id>/``, written atomically,
and ``results.csv``, one row per cell with stable column names (`COLUMNS`, described where
they are defined).

A cell's folder appears whole or not at all (`store`): its files are written to a hidden folder
beside it and renamed into place, ``cell.json`` (the record) among them; a folder without a
readable ``cell.json`` does not count as finished. Only the process that runs the evaluation
writes here (the workers return their files as bytes).
"""

from __future__ import annotations

import csv
import io
import json
import shutil
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from robotlib.common.output_files import atomic_write, staged_dir
from robotlib.evaluate.grid import Cell
from robotlib.evaluate.labels import SIDES, Label, Recognised, program_correct, program_names
from robotlib.gesture.records import FigureName

CELLS = "cells"
RECORD = "cell.json"
METRICS_FILE = "metrics.json"
RESULTS = "results.csv"

# The columns of ``results.csv`` (`COLUMNS`), in order:
#
# - the cell: ``cell`` (its id), ``source`` (figure, motion), ``demo`` (the figure, or the motion
#   file's path), ``level``, ``perception``, ``robot``, ``inverse``, ``backend``, ``seed``,
#   ``noise_sigma``, ``fps`` (the camera rate it ran at: its ``--fps``, or the scene's),
#   ``phase`` (where a recording's first frame fell, of a frame: ``--phases``),
#   ``motion_frame`` (a recording's arm frame: ``--motion-frame``, body or world), ``board``
#   (the robot's named board: ``--boards``);
# - its label: ``subject`` (who demonstrated it, where known), ``action``,
#   ``expected_figure``, ``expected_class`` (empty when unknown);
# - how it went: ``status`` (ok, bad-input, error), ``tries`` (how many times a worker started
#   it: more than 1 when a worker died under it), ``error`` (one line);
# - the headline metrics (`METRICS`: name, its path in metrics.json), then what was recognised
#   on each side (``recognised_demo``, ``recognised_robot``: a figure ``kind direction`` or a
#   class) and whether it is right (``correct_demo``, ``correct_robot``: true, false or empty),
#   and ``robot_ink`` (false when the robot left no ink to read: metrics.json's
#   ``drawing.robot_figure`` null; then nothing is recognised on the robot's side, and where
#   the label expects a figure ``correct_robot`` is false);
# - the run's cost, which differs between runs of the same grid (`VOLATILE`): ``cell_s``,
#   ``worker`` and the ``timing_*`` columns.
PARAMETERS = ("cell", "source", "demo", "level", "perception", "robot", "inverse", "backend",
              "seed", "noise_sigma", "fps", "phase", "motion_frame", "board")
LABELS = ("subject", "action", "expected_figure", "expected_class")
STATUS = ("status", "tries", "error")
#: Headline metrics: column -> path in metrics.json (DESIGN.md §8).
METRICS: dict[str, tuple[str, ...]] = {
    "frames_total": ("frames", "total"),
    "frames_demonstration": ("frames", "demonstration"),
    "frames_with_figure": ("frames", "with_figure"),
    "frames_shoulder_unseen": ("frames", "markers_unseen", "shoulder"),
    "frames_elbow_unseen": ("frames", "markers_unseen", "elbow"),
    "frames_wrist_unseen": ("frames", "markers_unseen", "wrist"),
    "perception_upper_mean_deg": ("perception", "stick_error_deg", "upper", "mean"),
    "perception_lower_mean_deg": ("perception", "stick_error_deg", "lower", "mean"),
    "perception_overall_mean_deg": ("perception", "stick_error_deg", "overall", "mean"),
    "perception_overall_rms_deg": ("perception", "stick_error_deg", "overall", "rms"),
    "reproduction_upper_mean_deg": ("reproduction", "stick_error_deg", "upper", "mean"),
    "reproduction_lower_mean_deg": ("reproduction", "stick_error_deg", "lower", "mean"),
    "reproduction_overall_mean_deg": ("reproduction", "stick_error_deg", "overall", "mean"),
    "reproduction_overall_rms_deg": ("reproduction", "stick_error_deg", "overall", "rms"),
    "reproduction_targets": ("reproduction", "targets"),
    "reproduction_targets_reached": ("reproduction", "targets_reached"),
    "reproduction_targets_clamped": ("reproduction", "targets_clamped"),
    "inverse_joint_rms_deg": ("inverse", "joint_error_deg", "rms"),
    "inverse_joint_max_deg": ("inverse", "joint_error_deg", "max"),
    "drawing_level": ("drawing", "level"),
    "drawing_shape_error": ("drawing", "shape_error"),
    "drawing_perceived_shape_error": ("drawing", "perceived_shape_error"),
    "drawing_plan_shape_error": ("drawing", "plan_shape_error"),
    "drawing_loop_shape_error": ("drawing", "loop_shape_error"),
    "drawing_figure_shape_error_max": ("drawing", "figure_shape_error_max"),
    "drawing_closure": ("drawing", "closure"),
    "drawing_demo_closure": ("drawing", "demo_closure"),
    "drawing_inked_fraction": ("drawing", "inked_fraction"),
    "drawing_ink_from_plan_max_mm": ("drawing", "pen", "ink_from_plan_max_mm"),
    "drawing_demo_class": ("drawing", "demo_class"),
    "drawing_robot_class": ("drawing", "robot_class"),
    "drawing_layout_mode": ("drawing", "board_layout", "mode"),
    "drawing_layout_scale": ("drawing", "board_layout", "scale"),
}
RECOGNITION = ("recognised_demo", "recognised_robot", "correct_demo", "correct_robot",
               "robot_ink")
#: The goal levels' extra columns: what the robot drew from, where the demonstrator's drawing
#: part was found, and for a scripted figure how far that is from the truth (frames).
GOAL = ("drawn_from", "segment_first", "segment_last", "segment_error_frames")
TIMING: dict[str, tuple[str, ...]] = {
    "timing_total_s": ("timing", "total_s"),
    "timing_watch_s": ("timing", "watch_s"),
    "timing_reproduce_s": ("timing", "reproduce_s"),
    "timing_render_ms_per_frame": ("timing", "render_ms_per_frame"),
    "timing_perception_ms_per_frame": ("timing", "perception_ms_per_frame"),
    "timing_execution_s": ("timing", "execution_s"),
}
#: Several figures (`robotlib.gesture.program`): the demonstration's ``composition`` (single,
#: pair, triple, program: `labels.composition_kind`), the program expected (its figures
#: joined by ``; ``), read from the demonstration and from the robot's ink, whether the
#: demonstration was read as expected (``correct_program``) and whether the robot's ink reads
#: as the same program as the demonstration was read (``robot_program_equal``: every figure's
#: kind and direction).
PROGRAM = ("composition", "expected_program", "recognised_program", "robot_program",
           "correct_program", "robot_program_equal")
VOLATILE = ("cell_s", "worker", *TIMING)
COLUMNS = (*PARAMETERS, *LABELS, *STATUS, *METRICS, *RECOGNITION, *GOAL, *PROGRAM, *VOLATILE)


def _get(d: Any, path: tuple[str, ...]) -> Any:
    for k in path:
        if not isinstance(d, Mapping) or k not in d:
            return None
        d = d[k]
    return d if isinstance(d, str | int | float | bool) else None


def row(cell: Cell, record: Mapping[str, Any], metrics: Mapping[str, Any] | None,
        label: Label | None) -> dict[str, Any]:
    """The cell's row of results.csv (values typed; `write_csv` formats them)."""
    out: dict[str, Any] = dict.fromkeys(COLUMNS)
    out.update(cell=cell.id, source=cell.source, demo=cell.demo, level=cell.level,
               perception=cell.perception, robot=cell.robot, inverse=cell.inverse,
               backend=cell.backend, seed=cell.seed, noise_sigma=cell.noise_sigma,
               fps=cell.camera_fps, phase=cell.phase, motion_frame=cell.frame,
               board=cell.board)
    if label is not None:
        out.update(subject=label.subject, action=label.action,
                   expected_figure=label.figure.label if label.figure else None,
                   expected_class=label.drawing_class)
    out.update(status=record.get("status"), tries=record.get("tries"),
               error=record.get("error"), cell_s=record.get("seconds"),
               worker=record.get("worker"))
    if metrics is not None:
        for col, path in (METRICS | TIMING).items():
            out[col] = _get(metrics, path)
        drawing = metrics.get("drawing")
        drawing = drawing if isinstance(drawing, Mapping) else {}
        inked = drawing.get("robot_figure") is not None if drawing else None
        for side in SIDES:
            rec = Recognised.of(dict(drawing), side)
            if side == "robot" and inked is False:  # no ink: nothing drawn, nothing read
                rec = Recognised(None, None, None)
            out[f"recognised_{side}"] = rec.label
            out[f"correct_{side}"] = rec.correct(label)
        out["robot_ink"] = inked
        out.update(_goal(drawing))
        out.update(_program(drawing, label))
    elif label is not None:
        out["composition"] = label.composition
    return out


def _names_text(names: tuple[FigureName, ...] | None) -> str | None:
    return None if names is None else "; ".join(n.label for n in names)


def _program(drawing: Mapping[str, Any], label: Label | None) -> dict[str, Any]:
    read = program_names(drawing.get("program"))
    robot = program_names(drawing.get("robot_program"))
    expected = label.program if label is not None else None
    return {"composition": label.composition if label is not None else None,
            "expected_program": _names_text(expected),
            "recognised_program": _names_text(read), "robot_program": _names_text(robot),
            "correct_program": program_correct(expected, read),
            "robot_program_equal": None if read is None else robot == read}


def _segment(figure: Any) -> tuple[int, int] | None:
    seg = figure.get("segment") if isinstance(figure, Mapping) else None
    if isinstance(seg, list) and len(seg) == 2 and all(isinstance(v, int) for v in seg):
        return int(seg[0]), int(seg[1])
    return None


def _goal(drawing: Mapping[str, Any]) -> dict[str, Any]:
    found, truth = _segment(drawing.get("demo_figure")), _segment(drawing.get("true_figure"))
    out: dict[str, Any] = {"drawn_from": drawing.get("drawn_from")}
    if found is not None:
        out.update(segment_first=found[0], segment_last=found[1])
        if truth is not None:
            out["segment_error_frames"] = max(abs(found[0] - truth[0]),
                                              abs(found[1] - truth[1]))
    return out


def _text(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def write_atomically(path: Path, text: str) -> None:
    """Write a text file whole or not at all (`output_files.atomic_write`, synced)."""
    with atomic_write(path, overwrite=True, fsync=True) as f:
        f.write(text.encode())


def write_csv(path: Path, rows: Iterable[Mapping[str, Any]]) -> None:
    """results.csv: `COLUMNS`, one row per cell."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow([_text(r.get(c)) for c in COLUMNS])
    write_atomically(path, buf.getvalue())


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def cell_dir(out: Path, cell_id: str) -> Path:
    return out / CELLS / cell_id


def store(out: Path, cell_id: str, record: Mapping[str, Any], files: Mapping[str, bytes]
          ) -> None:
    """Write a finished cell's record and files to ``cells/<id>/`` atomically, replacing an
    earlier result of the same cell."""
    (out / CELLS).mkdir(parents=True, exist_ok=True)
    with staged_dir(cell_dir(out, cell_id), overwrite=True) as tmp:
        for name, data in files.items():
            if name != Path(name).name or name.startswith(".") or name == RECORD:
                continue  # only plain file names from a worker
            (tmp / name).write_bytes(data)
        (tmp / RECORD).write_text(json.dumps(record, indent=2, default=str))


def load_record(out: Path, cell_id: str) -> dict[str, Any] | None:
    """A finished cell's record, or None (not run, or not finished)."""
    try:
        record = json.loads((cell_dir(out, cell_id) / RECORD).read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and isinstance(record.get("params"), dict) \
        else None


def load_metrics(out: Path, cell_id: str) -> dict[str, Any] | None:
    """A cell's metrics.json, or None if it is missing, not JSON, or lacks a section the
    headline metrics come from (`METRICS`): such a cell is not finished."""
    try:
        m = json.loads((cell_dir(out, cell_id) / METRICS_FILE).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(m, dict) or not all(isinstance(m.get(k), dict) for k in _SECTIONS):
        return None
    return m


#: The sections of metrics.json that `METRICS` reads.
_SECTIONS = sorted({path[0] for path in METRICS.values()})


def clean_partial(out: Path) -> int:
    """Remove what a killed run left half written (hidden folders and files); returns how
    many."""
    cells = out / CELLS
    n = 0
    if cells.is_dir():
        for p in cells.iterdir():
            if p.name.startswith((".tmp-", ".old-")):
                shutil.rmtree(p, ignore_errors=True)
                n += 1
    for p in out.glob(".*.tmp"):
        p.unlink(missing_ok=True)
        n += 1
    return n

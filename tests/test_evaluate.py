"""`robotlib evaluate`, the fast part: the grid and its ids, labels, one cell in this process,
the results table and summary, resume, bad input. Each run here uses an in-process Dask
cluster (threads) and the kinematic backend with oracle perception; tests/test_evaluate_dask.py
runs real Dask processes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from evaluate_support import FAST, comparable, finished_cells, write_motion

from robotlib.common.errors import BadInput
from robotlib.evaluate import summary as summ
from robotlib.evaluate.cells import run_cell
from robotlib.evaluate.grid import Cell, Grid
from robotlib.evaluate.labels import Labels, Recognised, known_label
from robotlib.evaluate.results import COLUMNS, VOLATILE, read_csv, row
from robotlib.evaluate.runner import evaluate
from robotlib.gesture import FigureName
from robotlib.pipeline.config import LEVELS


def fast_grid(**kw) -> Grid:
    args = dict(perception="oracle", backend="kinematic")
    args.update(kw)
    return Grid.build(**args)


def run(grid: Grid, out: Path, **kw):
    return evaluate(grid, out, workers=2, processes=False, dashboard_address=None,
                    stream=None, echo=lambda s: None, **kw)


# --- the grid ------------------------------------------------------------------------------

def test_grid_is_the_product_with_stable_ids():
    g = fast_grid(figures="hline,circle", inverse="all", seeds_text="0,2-3")
    cells = g.cells()
    assert len(cells) == 2 * 2 * 3
    ids = [c.id for c in cells]
    assert len(set(ids)) == len(ids)
    assert ids[0] == "hline.joints.oracle.nao.nets.kinematic.s0"
    assert ids == [c.id for c in fast_grid(figures="hline,circle", inverse="all",
                                           seeds_text="0,2-3").cells()]
    assert {c.seed for c in cells} == {0, 2, 3}
    assert Cell.from_json(json.loads(json.dumps(cells[5].to_json()))) == cells[5]


def test_camera_rates_are_a_dimension_of_the_grid():
    g = fast_grid(figures="hline", fps_text="15,30,15")
    cells = g.cells()
    assert [c.fps for c in cells] == [15.0, 30.0]
    assert [c.id for c in cells] == ["hline-15fps.joints.oracle.nao.nets.kinematic.s0",
                                     "hline-30fps.joints.oracle.nao.nets.kinematic.s0"]
    assert [c.config().camera_fps for c in cells] == [15.0, 30.0]
    assert Cell.from_json(json.loads(json.dumps(cells[1].to_json()))) == cells[1]
    # left out: the scene's rate, and the id without it (as before the option)
    default = fast_grid(figures="hline").cells()[0]
    assert default.fps is None and default.camera_fps == default.config().camera_fps == 15.0
    assert default.id == "hline.joints.oracle.nao.nets.kinematic.s0"
    assert fast_grid(figures="hline", fps_text="29.97").cells()[0].id.startswith(
        "hline-29p97fps.")


def test_sampling_phases_are_a_dimension_of_motion_grids(tmp_path):
    from robotlib.evaluate.grid import phases

    assert phases(None) == [0.0] and phases(4) == [0.0, 0.25, 0.5, 0.75]
    for bad in (0, -2, 1.5, True):
        with pytest.raises(BadInput, match="--phases: a count of phases is a whole number"):
            phases(bad)
    (tmp_path / "a9_s1_t1.trc").write_text("")
    cells = fast_grid(motions=[str(tmp_path / "*.trc")], phase_count=3, seeds_text="0,1").cells()
    assert [(c.phase, c.seed) for c in cells] == [(0.0, 0), (0.0, 1), (1 / 3, 0), (1 / 3, 1),
                                                  (2 / 3, 0), (2 / 3, 1)]
    ids = [c.id for c in cells]
    assert len(set(ids)) == len(ids)
    assert ids[0].startswith("a9_s1_t1.") and ids[2].startswith("a9_s1_t1-ph0p3333.")
    assert [c.config().phase for c in cells[::2]] == [0.0, 1 / 3, 2 / 3]
    assert Cell.from_json(json.loads(json.dumps(cells[3].to_json()))) == cells[3]
    with pytest.raises(BadInput, match="--phases applies to --motions"):
        fast_grid(figures="hline", phase_count=2)


def test_the_motion_frame_applies_to_every_cell_of_a_motion_grid(tmp_path):
    (tmp_path / "a9_s1_t1.trc").write_text("")
    motions = [str(tmp_path / "*.trc")]
    default = fast_grid(motions=motions, level="figure,joints").cells()
    assert [c.config().motion_frame for c in default] == ["world", "body"]
    assert [c.frame for c in default] == ["world", "body"]
    world = fast_grid(motions=motions, level="figure", motion_frame="world").cells()[0]
    body = fast_grid(motions=motions, level="figure", motion_frame="body").cells()[0]
    assert body.config().motion_frame == "body" and world.config().motion_frame == "world"
    # the frame is in the id only where it is not the level's default
    assert world.id == default[0].id
    assert body.id == default[0].id.replace("a9_s1_t1.", "a9_s1_t1-body.")
    assert world.same_run(default[0]) and not body.same_run(default[0])
    assert Cell.from_json(json.loads(json.dumps(body.to_json()))) == body
    # a cell recorded before the frame existed ran in the body frame
    old = {k: v for k, v in default[0].to_json().items() if k != "motion_frame"}
    assert Cell.from_json(old).frame == "body"
    with pytest.raises(BadInput, match="--motion-frame applies to --motions"):
        fast_grid(figures="hline", motion_frame="world")


@pytest.mark.parametrize("text, message", [
    ("0", "1..240 frames per second"), ("15,-30", "1..240 frames per second"),
    ("nan", "1..240 frames per second"), ("inf", "1..240 frames per second"),
    ("fast", "not a frame rate"), (",", "at least one"),
])
def test_bad_camera_rates_are_bad_input(text, message):
    with pytest.raises(BadInput, match=f"--fps.*{message}"):
        fast_grid(figures="hline", fps_text=text)


def test_level_names_come_from_the_registry():
    g = fast_grid(figures="circle", level="all")
    assert g.level == LEVELS
    with pytest.raises(BadInput, match="unknown name 'sideways'.*joints"):
        fast_grid(figures="circle", level="sideways")


@pytest.mark.parametrize("kw, message", [
    (dict(figures="circle", robot="aibo-ers7"), "--robot: unknown name"),
    (dict(figures="circle", perception="telepathy"), "--perception: unknown name"),
    (dict(figures="hexagon"), "--figures: unknown name"),
    (dict(figures="circle", seeds_text="1,x"), "--seeds"),
    (dict(figures="circle", seeds_text="5-2"), "empty"),
    (dict(figures="circle", backend=","), "at least one"),
    (dict(motions=["/no/such/place/*.trc"]), "matches no file"),
    (dict(), "either --motions or --figures"),
])
def test_bad_grids_are_bad_input(kw, message):
    with pytest.raises(BadInput, match=message):
        fast_grid(**kw)


def test_two_motions_of_one_name_are_refused(tmp_path):
    for d in ("x", "y"):
        (tmp_path / d).mkdir()
        (tmp_path / d / "clip.trc").write_text("")
    with pytest.raises(BadInput, match="two motions are named 'clip'"):
        fast_grid(motions=[str(tmp_path / "*" / "clip.trc")])


def test_motion_globs_in_natural_order(tmp_path):
    for name in ("a10_s1_t1.trc", "a2_s1_t1.trc", "a1_s1_t1.trc"):
        (tmp_path / name).write_text("")
    g = fast_grid(motions=[str(tmp_path / "*.trc"), str(tmp_path / "a1_*.trc")])
    assert [Path(d).name for d in g.demos] == ["a1_s1_t1.trc", "a2_s1_t1.trc", "a10_s1_t1.trc"]


# --- labels --------------------------------------------------------------------------------

def test_labels_from_utd_names_and_a_csv(tmp_path):
    labels = Labels()
    a9 = labels.of_motion("/data/a9_s2_t3.trc")
    assert a9 is not None and a9.subject == "s2" and a9.action == "a9"
    assert a9.figure == FigureName("circle", "cw")
    assert a9.drawing_class == "circle"
    assert labels.of_motion("walk.bvh") is None
    csv = tmp_path / "labels.csv"
    csv.write_text("motion,action,figure,subject\nwalk.bvh,my-swipe,line left,anna\n"
                   f"a9_s2_t3,a10,,\n{tmp_path / 'x' / '..' / 'clip.trc'},a2,,\n")
    labels = Labels.read(csv)
    assert labels.of_motion(tmp_path / "clip.trc").figure == FigureName("line", "right")
    assert labels.of_motion("/x/walk.bvh").figure == FigureName("line", "left")
    assert labels.of_motion("/data/a9_s2_t3.trc").action == "a10"  # the CSV wins
    # the CSV's subject, else the UTD-style name's
    assert labels.of_motion("/x/walk.bvh").subject == "anna"
    assert labels.of_motion("/data/a9_s2_t3.trc").subject == "s2"
    assert labels.of_motion(tmp_path / "clip.trc").subject is None
    (tmp_path / "bad.csv").write_text("file,label\nx,y\n")
    with pytest.raises(BadInput, match="motion and action"):
        Labels.read(tmp_path / "bad.csv")
    with pytest.raises(BadInput, match="--labels"):
        Labels.read(tmp_path / "absent.csv")


def test_summary_has_every_headline_per_subject_and_the_worst_beside_the_mean(tmp_path):
    """Two subjects' a1 clips: s1 three right (inks read right, shape errors 0.1 0.2 0.3), s2
    one right (its ink read wrong), one read wrong and one that failed (the worst shape
    error, 2.0)."""
    def r(subject, k, demo_ok, robot_ok, err, status="ok"):
        return {"level": "figure", "perception": "perspective", "robot": "nao",
                "inverse": "nets", "backend": "pybullet", "status": status, "tries": 1,
                "subject": subject, "action": "a1", "demo": f"/d/a1_{subject}_t{k}.trc",
                "expected_figure": "line left", "expected_class": "hline",
                "recognised_demo": "line left" if demo_ok else "cross", "correct_demo": demo_ok,
                "recognised_robot": "line left" if robot_ok else "line up",
                "correct_robot": robot_ok, "robot_ink": True, "drawing_shape_error": err}
    rows = [r("s1", 1, True, True, 0.1), r("s1", 2, True, True, 0.2),
            r("s1", 3, True, True, 0.3), r("s2", 1, True, False, 0.4),
            r("s2", 2, False, False, 0.5), r("s2", 3, None, None, None, status="error")]
    g = summ.summarise(rows)["groups"][0]
    subj = g["subjects"]
    assert subj["subjects"] == ["s1", "s2"]
    s1, s2 = subj["per_subject"]["s1"], subj["per_subject"]["s2"]
    assert (s1["recognition"]["demo"]["correct"], s1["recognition"]["demo"]["judged"]) == (3, 3)
    assert (s2["recognition"]["demo"]["correct"], s2["recognition"]["demo"]["judged"]) == (1, 3)
    assert s2["failed"] == 1 and s2["recognition"]["demo"]["per_action"]["a1"]["correct"] == 1
    assert s2["robot_of_recognised"] == {"judged": 1, "correct": 0, "accuracy": 0.0}
    assert s1["shape_error"]["median"] == pytest.approx(0.2, abs=1e-12)
    assert s2["shape_error"]["median"] == pytest.approx(0.5, abs=1e-12)  # 0.4, 0.5, 2.0
    assert subj["mean"]["demo_accuracy"] == pytest.approx((1 + 1 / 3) / 2, abs=1e-12)
    assert subj["worst"]["demo_accuracy"] == pytest.approx({"subject": "s2", "value": 1 / 3})
    assert subj["worst"]["shape_error_p90"]["subject"] == "s2"
    assert subj["worst"]["shape_error_p90"]["value"] == pytest.approx(2.0 - 0.2 * 1.5,
                                                                      abs=1e-12)
    # the group's own figure, over both subjects: 4 recognised, 3 of their inks read right
    assert g["robot_of_recognised"] == {"judged": 4, "correct": 3, "accuracy": 0.75}
    text = summ.subject_table(summ.summarise(rows))
    assert "s2" in text and "1/3" in text and "worst: demo s2 33%" in text
    from robotlib.evaluate.grid_plots import plot_subjects
    assert plot_subjects(tmp_path / "subjects.png", summ.summarise(rows))
    assert (tmp_path / "subjects.png").stat().st_size > 0
    assert not plot_subjects(tmp_path / "one.png", summ.summarise(rows[:3]))  # s1 alone
    # without a subject there is no table
    bare = [{k: v for k, v in x.items() if k != "subject"} for x in rows]
    assert summ.summarise(bare)["groups"][0]["subjects"] is None


def test_the_row_names_the_subject_of_a_utd_clip():
    cell = Cell("motion", "/d/a9_s3_t2.trc", "figure", "perspective", "nao", "nets",
                "pybullet", 0)
    out = row(cell, {"status": "ok"}, None, Labels().of_motion(cell.demo))
    assert out["subject"] == "s3" and out["action"] == "a9"


def test_recognised_reads_figures_where_present_else_classes():
    label = known_label("a1")  # swipe left: line left, class hline
    old = Recognised.of({"demo_class": "hline", "robot_class": "other"}, "demo")
    assert (old.label, old.correct(label)) == ("hline", True)
    new = Recognised.of({"robot_class": "hline", "robot_figure": {"kind": "line",
                                                                   "direction": "right"}},
                        "robot")
    assert (new.label, new.correct(label)) == ("line right", False)
    assert Recognised.of({}, "robot").correct(label) is False  # nothing read: wrong
    assert Recognised.of({"robot_class": "circle"}, "robot").correct(known_label("a4")) is None
    # a robot that drew nothing did not draw the labelled figure (not: cannot be compared)
    nothing = Recognised.of({"robot_class": None, "robot_figure": None,
                             "no_drawing_reason": "the pen never touched the board"}, "robot")
    assert (nothing.label, nothing.correct(label)) == ("nothing", False)
    assert nothing.correct(None) is None


# --- one cell -------------------------------------------------------------------------------

def test_a_cell_runs_in_this_process_and_loads_artefacts_once(tmp_path):
    cell = Cell("figure", "hline", LEVELS[0], "oracle", "nao", "nets", "kinematic", 0)
    first = run_cell(cell.to_json())
    second = run_cell(cell.to_json())
    assert first["record"]["status"] == "ok", first["record"]["error"]
    assert {"metrics.json", "drawing.png", "joints.png"} <= set(first["files"])
    m = json.loads(first["files"]["metrics.json"])
    assert m["config"]["figure"] == "hline" and m["drawing"]["demo_class"] == "hline"
    loads = second["record"]["artefact_loads"]
    nets = [p for p in loads if "inverse-nao-v32-right" in p]
    assert nets and all(loads[p] == 1 for p in nets)  # read on the first cell only


def test_a_cell_that_fails_says_why_in_one_line(tmp_path):
    bad = tmp_path / "a1_s1_t1.trc"
    bad.write_text("this is not a TRC file\n")
    res = run_cell(Cell("motion", str(bad), LEVELS[0], "oracle", "nao", "nets", "kinematic",
                        0).to_json())
    rec = res["record"]
    assert rec["status"] == "bad-input" and res["files"] == {}
    assert "a1_s1_t1.trc" in rec["error"] and "\n" not in rec["error"]


# --- results, summary ----------------------------------------------------------------------

def test_row_columns_are_stable_and_flat():
    cell = Cell("figure", "circle", "joints", "oracle", "nao", "nets", "kinematic", 1)
    metrics = {"perception": {"stick_error_deg": {"overall": {"mean": 1.5, "rms": 2.0}}},
               "drawing": {"shape_error": 0.1, "demo_class": "circle", "robot_class": "other"},
               "timing": {"total_s": 3.0}}
    r = row(cell, {"status": "ok", "tries": 2, "seconds": 4.0}, metrics, known_label("circle"))
    assert list(r) == list(COLUMNS)
    assert r["perception_overall_mean_deg"] == 1.5 and r["reproduction_overall_mean_deg"] is None
    assert (r["recognised_demo"], r["correct_demo"], r["correct_robot"]) == ("circle", True,
                                                                             False)
    assert r["tries"] == 2 and r["timing_total_s"] == 3.0
    assert set(VOLATILE) <= set(COLUMNS)


def test_summary_groups_counts_stats_and_confusion():
    def r(action, perception, rec_robot, correct, err, status="ok"):
        return {"level": "joints", "perception": perception, "robot": "nao", "inverse": "nets",
                "backend": "kinematic", "status": status, "tries": 1, "action": action,
                "expected_figure": None, "expected_class": "circle", "recognised_demo": None,
                "correct_demo": None, "recognised_robot": rec_robot, "correct_robot": correct,
                "perception_overall_mean_deg": err, "demo": f"/d/{action}_{err}.trc"}
    rows = [r("a9", "oracle", "circle", True, 1.0), r("a9", "oracle", "other", False, 3.0),
            r("a10", "oracle", "circle", True, 2.0), r("a9", "thesis", "other", False, 9.0),
            r("a9", "thesis", None, None, None, status="bad-input")]
    s = summ.summarise(rows)
    assert (s["cells"], s["ok"], s["failed"]) == (5, 4, 1)
    oracle, thesis = s["groups"]
    assert oracle["metrics"]["perception_overall_mean_deg"] == pytest.approx({
        "n": 3, "mean": 2.0, "median": 2.0, "p90": 2.8, "failed": 0, "no_ink": 0,
        "missing": 0, "worst": None})
    # an angle has no worst value: over the cells that measured it, the failed one beside it
    assert thesis["metrics"]["perception_overall_mean_deg"] == pytest.approx({
        "n": 1, "mean": 9.0, "median": 9.0, "p90": 9.0, "failed": 1, "no_ink": 0,
        "missing": 0, "worst": None})
    rec = oracle["recognition"]["robot"]
    assert (rec["correct"], rec["judged"]) == (2, 3)
    assert rec["per_action"]["a9"]["accuracy"] == 0.5
    assert rec["confusion"] == {"actions": ["a9", "a10"], "recognised": ["circle", "other"],
                                "counts": [[1, 1], [1, 0]]}
    assert (thesis["ok"], thesis["failed"], thesis["status"]) == (1, 1, {"ok": 1,
                                                                         "bad-input": 1})
    assert "oracle" in summ.table(s) and "2/3" in summ.table(s)
    per_action = summ.recognition_table(s)
    assert "a9" in per_action and "1/2" in per_action and "2/3 = 67%" in per_action
    assert "every time" not in per_action  # each demonstration ran once
    # the cell that failed is judged, and wrong; no demonstrator's drawing read is wrong too
    t = thesis["recognition"]["robot"]
    assert (t["judged"], t["correct"], t["failed"], t["no_ink"], t["unread"]) == (2, 0, 1, 0, 0)
    assert "0/3 = 0% (3 unread) / 2/3 = 67%" in per_action


def test_summary_counts_the_demonstrations_right_in_every_repeat():
    """Two clips of a1 at three phases each: one right every time, one right once."""
    def r(demo, correct):
        return {"level": "figure", "perception": "perspective", "robot": "nao",
                "inverse": "nets", "backend": "pybullet", "status": "ok", "tries": 1,
                "action": "a1", "demo": demo, "expected_figure": "line left",
                "expected_class": "hline", "recognised_demo": "line left" if correct else
                "line down-left", "correct_demo": correct, "recognised_robot": None,
                "correct_robot": None}
    rows = [r("/d/a1_s1_t1.trc", True)] * 3 + [r("/d/a1_s1_t4.trc", c)
                                               for c in (False, True, False)]
    s = summ.summarise(rows)
    a1 = s["groups"][0]["recognition"]["demo"]["per_action"]["a1"]
    assert (a1["correct"], a1["judged"], a1["demos"], a1["always_right"]) == (4, 6, 2, 1)
    text = summ.recognition_table(s)
    # the robot's side has no reading in these rows: judged, and wrong
    assert "4/6" in text and "every time 1/2 / 0/2" in text and "0/6 = 0% (6 unread)" in text
    assert "right in every cell" in text


def _a9_cells(n: int) -> list[Cell]:
    return [Cell("motion", f"/d/a9_s1_t{k}.trc", "figure", "perspective", "nao", "nets",
                 "pybullet", 0) for k in range(1, n + 1)]


def test_a_failed_cell_and_a_cell_without_ink_count_in_every_denominator():
    """Twelve clips of a9 (circle cw): ten drawn (shape errors 0.1 ... 1.0, nine inks read as
    circle cw, one as circle ccw), one that failed and one whose pen never touched (the
    pen backend's no contact: robot_figure and shape_error null). Rows made by `row` from
    metrics.json sections, as the runner makes them."""
    label = known_label("a9")
    cells = _a9_cells(12)
    rows = []
    for k, cell in enumerate(cells[:10]):
        drawing = {"shape_error": 0.1 * (k + 1), "inked_fraction": 1.0,
                   "demo_figure": {"kind": "circle", "direction": "cw"},
                   "robot_figure": {"kind": "circle", "direction": "ccw" if k == 3 else "cw"},
                   "robot_class": "circle"}
        metrics = {"perception": {"stick_error_deg": {"overall": {"mean": float(k)}}},
                   "drawing": drawing}
        rows.append(row(cell, {"status": "ok", "tries": 1}, metrics, label))
    rows.append(row(cells[10], {"status": "error", "tries": 1, "error": "it broke"}, None,
                    label))
    no_contact = {"shape_error": None, "inked_fraction": 0.0, "robot_figure": None,
                  "robot_class": "other", "demo_figure": {"kind": "circle", "direction": "cw"}}
    rows.append(row(cells[11], {"status": "ok", "tries": 1},
                    {"perception": {"stick_error_deg": {"overall": {"mean": 10.0}}},
                     "drawing": no_contact}, label))
    inkless = rows[-1]
    assert (inkless["robot_ink"], inkless["recognised_robot"], inkless["correct_robot"]) == (
        False, None, False)  # its class "other" is not read: there is nothing to read
    assert rows[0]["robot_ink"] is True and rows[10]["robot_ink"] is None

    s = summ.summarise(rows)
    (g,) = s["groups"]
    assert (s["cells"], s["ok"], s["failed"], s["no_ink"]) == (12, 11, 1, 1)
    assert (g["cells"], g["ok"], g["failed"], g["no_ink"]) == (12, 11, 1, 1)
    assert s["worst"]["drawing_shape_error"] == summ.WORST_SHAPE_ERROR == 2.0
    assert "all cells" in s["rule"]
    # 0.1 ... 1.0 and two cells at 2.0: median (0.6 + 0.7) / 2, p90 at 9.9 of 11 sorted steps
    # 1.0 + 0.9 * (2.0 - 1.0); over the ten drawn cells alone they would be 0.55 and 0.91
    shape = g["metrics"]["drawing_shape_error"]
    assert (shape["n"], shape["failed"], shape["no_ink"], shape["missing"]) == (12, 1, 1, 0)
    assert shape["median"] == pytest.approx(0.65, abs=1e-12)
    assert shape["p90"] == pytest.approx(1.9, abs=1e-12)
    assert shape["mean"] == pytest.approx((5.5 + 4.0) / 12, abs=1e-12)
    inked = g["metrics"]["drawing_inked_fraction"]
    assert (inked["n"], inked["worst"], inked["mean"]) == (12, 0.0, pytest.approx(10 / 12))
    angle = g["metrics"]["perception_overall_mean_deg"]  # measured in the inkless cell too
    assert (angle["n"], angle["failed"], angle["no_ink"], angle["worst"]) == (11, 1, 0, None)
    assert angle["median"] == pytest.approx(5.0, abs=1e-12)

    robot, demo = g["recognition"]["robot"], g["recognition"]["demo"]
    assert (robot["judged"], robot["correct"], robot["failed"], robot["no_ink"],
            robot["unread"]) == (12, 9, 1, 1, 0)
    assert robot["accuracy"] == pytest.approx(0.75, abs=1e-12)
    assert robot["per_action"]["a9"]["always_right"] == 9
    assert robot["confusion"] == {"actions": ["a9"], "recognised": [
        "(failed)", "(no ink)", "circle ccw", "circle cw"], "counts": [[1, 1, 1, 9]]}
    assert (demo["judged"], demo["correct"], demo["failed"], demo["unread"]) == (12, 11, 1, 0)
    text = summ.recognition_table(s)
    assert "11/12 = 92% (1 failed) / 9/12 = 75% (1 failed, 1 no ink)" in text
    assert "0.650/1.900" in summ.table(s)


def test_a_cell_without_a_value_for_other_reasons_is_missing_and_still_worst():
    """An ok cell whose ink was read but whose shape error is null (no reference) counts as
    the worst shape error, as missing, not as inkless; a label that expects nothing is not
    judged, whatever happened to the cell."""
    cells = _a9_cells(3)
    drawing = {"shape_error": 0.2, "robot_figure": {"kind": "circle", "direction": "cw"}}
    rows = [row(cells[0], {"status": "ok"}, {"drawing": drawing}, known_label("a9")),
            row(cells[1], {"status": "ok"}, {"drawing": drawing | {"shape_error": None}},
                known_label("a9")),
            row(cells[2], {"status": "bad-input"}, None, known_label("a4"))]  # a clap
    (g,) = summ.summarise(rows)["groups"]
    shape = g["metrics"]["drawing_shape_error"]
    assert (shape["n"], shape["failed"], shape["no_ink"], shape["missing"]) == (3, 1, 0, 1)
    assert shape["median"] == pytest.approx(2.0, abs=1e-12)
    robot = g["recognition"]["robot"]
    assert (robot["labelled"], robot["judged"], robot["correct"], robot["failed"]) == (
        3, 2, 2, 0)
    assert robot["confusion"]["counts"] == [[1, 0], [0, 2]]  # a4: failed, a9: circle cw


def test_the_error_plot_counts_failed_and_inkless_cells(tmp_path):
    from robotlib.evaluate.grid_plots import plot_errors

    cells = _a9_cells(3)
    drawing = {"shape_error": 0.2, "robot_figure": {"kind": "circle", "direction": "cw"}}
    rows = [row(cells[0], {"status": "ok"}, {"drawing": drawing}, known_label("a9")),
            row(cells[1], {"status": "ok"}, {"drawing": {"robot_figure": None}},
                known_label("a9")),
            row(cells[2], {"status": "error"}, None, known_label("a9"))]
    s = summ.summarise(rows)
    values, counts = summ.metric_values(rows, "drawing_shape_error")
    assert sorted(values) == [0.2, 2.0, 2.0] and (counts["failed"], counts["no_ink"]) == (1, 1)
    plot_errors(tmp_path / "errors.png", rows, s)
    assert (tmp_path / "errors.png").stat().st_size > 5_000


# --- whole runs (an in-process Dask cluster) -----------------------------------------------

def test_a_run_records_every_cell_and_resume_runs_none_twice(tmp_path):
    motions = tmp_path / "motions"
    motions.mkdir()
    write_motion(motions / "a9_s1_t1.c3d", "circle-cw")
    (motions / "a9_s1_t2.trc").write_text("Frame#\tTime\nnot a recording\n")  # unreadable
    write_motion(motions / "a1_s1_t1.c3d", "hline")
    grid = fast_grid(motions=[str(motions / "*")])
    out = tmp_path / "eval"
    res = run(grid, out)
    assert (res.cells, res.ran, res.ok, res.failed) == (3, 3, 2, 1)
    rows = {r["cell"]: r for r in read_csv(out / "results.csv")}
    bad = rows["a9_s1_t2.figure.oracle.nao.nets.kinematic.s0"]
    assert bad["status"] == "bad-input" and "a9_s1_t2.trc" in bad["error"]
    good = rows["a9_s1_t1.figure.oracle.nao.nets.kinematic.s0"]
    assert (good["status"], good["tries"], good["action"], good["expected_figure"]) == (
        "ok", "1", "a9", "circle cw")
    assert good["recognised_demo"] == "circle cw" and good["correct_demo"] == "true"
    assert (out / "cells" / good["cell"] / "drawing.png").is_file()
    s = json.loads((out / "summary.json").read_text())
    assert s["groups"][0]["recognition"]["demo"]["confusion"]["actions"] == ["a1", "a9"]
    for name in ("errors.png", "confusion.png", "accuracy.png"):
        assert (out / name).stat().st_size > 5_000
    before = finished_cells(out)
    table = comparable(out / "results.csv")

    with pytest.raises(BadInput, match="--resume"):
        run(grid, out)
    again = run(grid, out, resume=True)
    assert (again.skipped, again.ran) == (3, 0)  # bad input is not run again
    assert finished_cells(out) == before
    assert comparable(out / "results.csv") == table

    # a cell that failed for another reason is run again; the others are not
    rec_path = out / "cells" / good["cell"] / "cell.json"
    rec = json.loads(rec_path.read_text())
    rec_path.write_text(json.dumps(rec | {"status": "error", "error": "something broke"}))
    third = run(grid, out, resume=True)
    assert (third.skipped, third.ran, third.ok) == (2, 1, 2)
    after = finished_cells(out)
    assert after[good["cell"]]["run"] != before[good["cell"]]["run"]
    assert all(after[c] == before[c] for c in before if c != good["cell"])


def test_a_local_cluster_of_worker_processes(tmp_path):
    import os

    lines = []
    res = evaluate(fast_grid(figures="vline"), tmp_path / "eval", workers=1,
                   dashboard_address=None, stream=None, echo=lines.append)
    assert (res.ran, res.ok) == (1, 1) and res.startup_seconds > 0 and res.run_seconds > 0
    assert lines == ["local Dask cluster: 1 worker process"]
    (rec,) = finished_cells(tmp_path / "eval").values()
    assert rec["pid"] != os.getpid() and rec["worker"].startswith("tcp://127.0.0.1:")
    assert rec["tries"] == 1


def test_resume_refuses_a_folder_run_with_other_options(tmp_path):
    out = tmp_path / "eval"
    run(fast_grid(figures="hline"), out)
    with pytest.raises(BadInput, match="noise_sigma"):
        run(fast_grid(figures="hline", noise_sigma=0.0), out, resume=True)
    grown = run(fast_grid(figures="hline,vline"), out, resume=True)  # a grown grid is fine
    assert (grown.skipped, grown.ran) == (1, 1)


# --- the command ---------------------------------------------------------------------------

def _cli(tmp_path, *args):
    return subprocess.run([sys.executable, "-m", "robotlib.cli", "evaluate", *args,
                           "--out", str(tmp_path / "o")], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize("args, message", [
    (["--motions", "/no/such/dir/*.trc"], "matches no file"),
    (["--figures", "circle", "--level", "sideways"], "--level: unknown name 'sideways'"),
    (["--figures", "circle", "--robot", "r2d2"], "--robot: unknown name"),
    (["--figures", "circle", "--perception", "x"], "--perception: unknown name"),
    (["--figures", "circle", "--workers", "0"], "--workers"),
    (["--figures", "circle", "--fps", "0"], "--fps: a frame rate is 1..240 frames per second"),
    (["--figures", "circle", "--fps", "15,nan"], "--fps: a frame rate is 1..240 frames per second"),
    (["--figures", "circle", "--fps", "15,inf"], "--fps: a frame rate is 1..240 frames per second"),
    (["--figures", "circle", "--phases", "2"], "--phases applies to --motions"),
    (["--figures", "circle", "--phases", "0"], "--phases"),
    (["--figures", "circle", "--motion-frame", "world"], "--motion-frame applies to --motions"),
    (["--figures", "circle", "--motion-frame", "torso"], "invalid choice: 'torso'"),
    (["--figures", "circle", "--workers", "1", "--scheduler", "tcp://127.0.0.1:1"],
     "not allowed with"),
])
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, args, message):
    from robotlib.cli import main

    try:
        code = main(["evaluate", *args, "--out", str(tmp_path / "o")])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()  # nothing written


def test_an_unreachable_scheduler_is_one_line_exit_2(tmp_path):
    import socket

    with socket.socket() as s:  # a free port with nobody listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = _cli(tmp_path, "--figures", "circle", *FAST, "--scheduler",
                f"tcp://127.0.0.1:{port}", "--connect-timeout", "1")
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot reach the Dask scheduler" in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout


def test_the_recognition_table_leaves_out_actions_no_cell_judged():
    """A program's cells are judged as programs (`summary.program_table`), not figure by
    figure: their action has no line of dashes in the figures' table, and a grid of programs
    alone has no such table."""
    def r(action, expected, correct):
        return {"level": "figure", "perception": "perspective", "robot": "nao",
                "inverse": "nets", "backend": "pybullet", "status": "ok", "tries": 1,
                "action": action, "demo": f"/d/{action}.trc", "expected_figure": expected,
                "expected_class": None, "recognised_demo": expected if correct else None,
                "correct_demo": correct, "recognised_robot": None, "correct_robot": None}
    program = r("circle*2", None, None)
    both = summ.recognition_table(summ.summarise([r("a1", "line left", True), program]))
    assert "a1" in both and "circle*2" not in both
    assert summ.recognition_table(summ.summarise([program])) == ""


def test_the_programs_table_names_each_group_by_what_sets_it_apart():
    """Two boards' cells of the same program: a line each, named by its board (the dimension
    that differs), with the read and the robot's counts of that board's cells only."""
    def r(board, read_right, robot_equal):
        return {"level": "figure", "perception": "perspective", "robot": "nao",
                "inverse": "nets", "backend": "pybullet", "board": board, "status": "ok",
                "tries": 1, "action": "circle*2", "demo": "circle*2",
                "expected_program": "circle ccw*2", "composition": "program",
                "correct_program": read_right, "robot_program_equal": robot_equal}
    text = summ.program_table(summ.summarise([r("table", True, True), r("half", True, False),
                                              r("half", False, False)]))
    lines = text.splitlines()
    assert len(lines) == 2
    (table,) = [li for li in lines if li.startswith("table ")]
    (half,) = [li for li in lines if li.startswith("half ")]
    assert "read right 1/1" in table and "robot's program equal 1/1" in table
    assert "read right 1/2" in half and "robot's program equal 0/1" in half

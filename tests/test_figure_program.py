"""Demonstrations of several figures: the program grammar, recordings composed one after
another, the program reader on scripted programs' true hand paths, repetition, the robot's
ink read as a program, and a composition's labels in an evaluation."""

import subprocess
import sys

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.evaluate.grid import Grid, compositions, programs
from robotlib.evaluate.labels import Labels, of_cell, program_correct, program_names
from robotlib.gesture import FigureName, hand_path, read_gesture, recognise_path
from robotlib.gesture.program import (
    Program,
    group_strokes,
    read_ink_program,
    read_program,
    rest_cuts,
)
from robotlib.motion import DEMONSTRATOR_SEGMENTS_M, FigureSpec, load_motion, make_figure
from robotlib.motion.figures import FIGURES, figure_path, rest_frames
from robotlib.motion.program import (
    MAX_FIGURES,
    compose_motions,
    make_program,
    parse_program,
    row_layout,
)

FPS = 15.0


def true_path(text, **options):
    """A scripted program from rest and its demonstrator's true hand path."""
    program = parse_program(text, from_rest=True, **options)
    motion = make_program(program, FPS)
    return program, motion, hand_path(motion.upper, motion.lower, DEMONSTRATOR_SEGMENTS_M)


def expected_names(program):
    return tuple(FigureName(k, d) for k, d, _ in program.truth())


# -- the grammar -------------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "kinds"), [
    ("circle", ["circle"]),
    ("circle*3", ["circle"] * 3),
    ("circle,line-left", ["circle", "line-left"]),
    ("triangle,cross,wave", ["triangle", "cross", "wave"]),
    (" line-up*2 , square ", ["line-up", "line-up", "square"]),
    ("circle:clockwise=yes,start=0,line-left", ["circle", "line-left"]),
])
def test_a_program_is_its_figures_in_order(text, kinds):
    assert list(parse_program(text).kinds) == kinds


def test_a_single_figure_is_the_figure_as_today():
    assert parse_program("circle", seed=4, from_rest=True).specs == (
        FigureSpec("circle", seed=4, from_rest=True),)
    a, b = make_program(parse_program("cross", from_rest=True), FPS), make_figure(
        FigureSpec("cross", from_rest=True), FPS)
    assert np.array_equal(a.upper, b.upper) and np.array_equal(a.lower, b.lower)


def test_options_follow_their_figure():
    specs = parse_program("circle:clockwise=yes,start=0,line-left").specs
    assert specs[0].clockwise and specs[0].start_deg == 0.0 and not specs[1].clockwise


def test_the_figures_stand_side_by_side_in_reading_order():
    specs = parse_program("circle*3").specs
    u = [s.centre_m[0] for s in specs]
    assert u == sorted(u)
    gaps = np.diff(u) - specs[0].size_m
    assert np.all(gaps > 0.2 * specs[0].size_m)  # apart, not touching
    for n in range(2, 5):
        laid = row_layout(n)
        left = laid[0][0][0] - laid[0][1] / 2
        right = laid[-1][0][0] + laid[-1][1] / 2
        assert right - left == pytest.approx(0.34, abs=1e-9)


@pytest.mark.parametrize(("text", "message"), [
    ("", "joined by commas"),
    ("circle,,line-left", "empty item"),
    ("circles", "unknown figure 'circles'"),
    ("circle*0", "repeats a figure"),
    ("circle*x", "repeats a figure"),
    (f"circle*{MAX_FIGURES + 1}", "repeats a figure"),
    ("circle*7,line-left*6", "at most"),
    ("circle:size=0.1,line-left", "laid out in a row"),
    ("circle:colour=red", "KEY=VALUE"),
])
def test_a_bad_program_is_bad_input(text, message):
    with pytest.raises(BadInput, match=message):
        parse_program(text)


def test_a_missing_or_unreadable_second_recording_is_named(tmp_path, shared_data):
    first = shared_data / "mocap" / "utd_mhad" / "a1_s1_t1.trc"
    bad = tmp_path / "damaged.trc"
    bad.write_text("not a trc file\n")
    for second, message in ((tmp_path / "gone.trc", "gone.trc"), (bad, "damaged.trc")):
        proc = subprocess.run([sys.executable, "-m", "robotlib.cli", "imitate", "--motion",
                               str(first), "--motion", str(second), "--out",
                               str(tmp_path / "o")], capture_output=True, text=True,
                              timeout=300)
        assert proc.returncode == 2, proc.stderr
        lines = [line for line in proc.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and message in lines[0], proc.stderr


# -- composition of recordings -----------------------------------------------------------------

def test_a_composition_is_recorded_in_the_configuration(tmp_path):
    """A log's configuration names every recording in order, and reads back the same."""
    from robotlib.pipeline.config import ImitationConfig

    paths = (tmp_path / "a.trc", tmp_path / "b.trc", tmp_path / "a.trc")
    config = ImitationConfig(figure=None, motion_path=paths[0], more_motions=paths[1:],
                             level="figure")
    assert config.motion_paths == paths and config.name == "a.trc + b.trc + a.trc"
    assert ImitationConfig.from_json(config.to_json(), "log") == config
    program = ImitationConfig(figure="circle*3", rest_between=False)
    assert ImitationConfig.from_json(program.to_json(), "log") == program
    with pytest.raises(BadInput, match="follow a first --motion"):
        ImitationConfig(figure="circle", more_motions=paths[:1])


def test_recordings_are_done_one_after_another(shared_data):
    clips = [shared_data / "mocap" / "utd_mhad" / f"{a}_s1_t1.trc" for a in ("a1", "a9")]
    parts = [load_motion(c, fps=FPS, frame="world", segments_m=DEMONSTRATOR_SEGMENTS_M)
             for c in clips]
    both = compose_motions(parts, FPS)
    hold, _ = rest_frames(FPS)
    assert both.n_frames == parts[0].n_frames + 2 * hold + parts[1].n_frames
    assert np.array_equal(both.upper[:parts[0].n_frames], parts[0].upper)
    assert np.array_equal(both.upper[-parts[1].n_frames:], parts[1].upper)
    # the arm turns between the two rest poses without a jump
    step = np.degrees(np.arccos(np.clip(np.sum(both.upper[1:] * both.upper[:-1], 1), -1, 1)))
    joint = slice(parts[0].n_frames - 1, parts[0].n_frames + 2 * hold + 1)
    assert step[joint].max() < 10.0
    path = hand_path(both.upper, both.lower, DEMONSTRATOR_SEGMENTS_M)
    names = read_program(path, in_air=True).program.names
    assert names == (FigureName("line", "left"), FigureName("circle", "cw"))


def test_no_single_utd_clip_is_cut_at_a_rest(shared_data):
    """What keeps a single recording's reading as it was: no cut, so read_program is
    read_gesture (the 111 clips' true hand paths)."""
    clips = sorted((shared_data / "mocap" / "utd_mhad").glob("a*_s*_t*.trc"))
    clips = [c for c in clips if c.stem.split("_")[0] in ("a1", "a2", "a3", "a8", "a9", "a10",
                                                          "a11")]
    assert len(clips) == 111
    for c in clips:
        m = load_motion(c, fps=FPS, frame="world", segments_m=DEMONSTRATOR_SEGMENTS_M)
        assert rest_cuts(hand_path(m.upper, m.lower, DEMONSTRATOR_SEGMENTS_M)) == [], c.name


def test_a_single_figure_reads_as_read_gesture():
    _, _, path = true_path("triangle")
    one, program = read_gesture(path), read_program(path)
    assert len(program.readings) == 1 and program.program.text == "triangle ccw"
    assert program.readings[0].part.first == one.part.first
    assert program.readings[0].part.last == one.part.last
    assert np.array_equal(program.readings[0].path_uv_m, one.path_uv_m)


# -- the reader on scripted programs ----------------------------------------------------------

def test_a_program_is_cut_at_its_rests():
    program, motion, path = true_path("line-left,circle-cw")
    cuts = rest_cuts(path)
    drawn = np.flatnonzero(np.all(np.isfinite(motion.wrist_board_m), axis=1))
    gap = np.flatnonzero(np.diff(drawn) > 1)
    assert len(cuts) == 1 and drawn[gap[0]] < cuts[0] < drawn[gap[0] + 1]
    reading = read_program(path)
    assert reading.program.names == expected_names(program)
    # the layout: the circle beside the line, to its right, about as large
    fig = reading.layout.as_dict()["figures"]
    assert fig[1]["centre"][0] == pytest.approx(1.3, abs=0.15)
    assert abs(fig[1]["centre"][1]) < 0.1


def test_a_program_without_rests_between_is_one_piece():
    """Without a rest the path is not cut: the reader takes it as one drawing (a known
    limit of cutting at rests)."""
    _, _, path = true_path("line-left,circle-cw", rest_between=False)
    assert rest_cuts(path) == []


@pytest.mark.slow
@pytest.mark.parametrize("text", ["circle*3", "cross*3", "line-left,circle-cw",
                                  "triangle,cross,wave", *[f"{f}*2" for f in FIGURES]])
def test_scripted_programs_are_read_back(text):
    program, _, path = true_path(text)
    reading = read_program(path)
    assert reading.program.names == expected_names(program)
    assert len(reading.program.items) == len(set(program.kinds)) or "," in text


# -- repetition --------------------------------------------------------------------------------

def test_repetitions_are_compressed():
    circle = recognise_path(figure_path(FigureSpec("circle")))
    line = recognise_path(figure_path(FigureSpec("line-left")))
    program = Program.of([circle, circle, circle, line, circle])
    assert [(i.figure.kind, i.repeat) for i in program.items] == [
        ("circle", 3), ("line", 1), ("circle", 1)]
    assert program.text == "circle ccw*3, line left, circle ccw"
    assert program_names(program.as_json()) == program.names
    assert program.as_json()[0] == {"repeat": 3, "figure": circle.as_dict()}


# -- the robot's ink as a program --------------------------------------------------------------

def test_ink_strokes_group_into_figures_by_where_they_lie():
    cross = figure_path(FigureSpec("cross", size_m=0.1))
    on = np.all(np.isfinite(cross), axis=1)
    lift = np.flatnonzero(~on)
    cross_strokes = [cross[:lift[0]], cross[lift[-1] + 1:]]
    circle = figure_path(FigureSpec("circle", size_m=0.1, centre_m=(0.13, 0.0)))
    line = figure_path(FigureSpec("line-left", size_m=0.1, centre_m=(0.26, 0.0)))
    strokes = [*cross_strokes, circle, line]
    assert [len(g) for g in group_strokes(strokes)] == [2, 1, 1]
    ink = read_ink_program(strokes)
    assert ink.program.names == (FigureName("cross"), FigureName("circle", "ccw"),
                                 FigureName("line", "left"))
    # in units of the first figure's size: the cross's box, the side of the square inscribed
    # in its 0.1 m circle
    unit = 0.1 / np.sqrt(2)
    assert ink.layout.as_dict()["figures"][2]["centre"][0] == pytest.approx(0.26 / unit,
                                                                            abs=0.05)
    with pytest.raises(BadInput):
        read_ink_program([np.zeros((1, 2))])


@pytest.mark.slow
def test_the_robot_redraws_a_program(tmp_path):
    from robotlib.cli import main

    out = tmp_path / "run"
    assert main(["imitate", "--figure", "line-left,circle-cw", "--from-rest", "--level",
                 "figure", "--perception", "oracle", "--no-log", "--out", str(out)]) == 0
    import json

    d = json.loads((out / "metrics.json").read_text())["drawing"]
    expected = ["line left", "circle cw"]
    assert [FigureName.of(f).label for f in d["true_program"]] == expected
    assert [n.label for n in program_names(d["program"])] == expected
    assert [n.label for n in program_names(d["robot_program"])] == expected
    # laid out as demonstrated: the circle to the right of the line on both sides
    assert d["robot_layout"]["figures"][1]["centre"][0] > 1.0
    assert d["layout"]["figures"][1]["centre"][0] > 1.0
    # each figure measured on its own: the line and the circle each near their script's
    errors = d["figure_shape_errors"]
    assert len(errors) == 2 and all(e < 0.3 for e in errors), errors
    assert d["figure_shape_error_max"] == max(errors)


# -- evaluation --------------------------------------------------------------------------------

def test_compositions_pair_different_actions_of_one_subject_and_trial(shared_data):
    folder = shared_data / "mocap" / "utd_mhad"
    files = [str(folder / f"{a}_s1_t1.trc") for a in ("a1", "a9")] + [
        str(folder / "a2_s2_t1.trc")]
    pairs = compositions(files, "pairs")
    assert [p.replace(str(folder) + "/", "") for p in pairs] == ["a1_s1_t1.trc+a9_s1_t1.trc"]
    assert len(compositions(files, "triples")) == 3
    label = of_cell("motion", pairs[0], Labels())
    assert label.composition == "pair" and label.subject == "s1"
    assert label.program == (FigureName("line", "left"), FigureName("circle", "cw"))
    triple = of_cell("motion", compositions(files[:1], "triples")[0], Labels())
    assert triple.composition == "triple" and len(triple.program) == 3
    with pytest.raises(BadInput, match="--compose"):
        compositions(files, "quads")
    with pytest.raises(BadInput, match="no composition"):
        compositions(files[:1], "pairs")


def test_motions_joined_by_plus_are_one_cell(shared_data):
    folder = shared_data / "mocap" / "utd_mhad"
    grid = Grid.build(motions=[f"{folder}/a1_s1_t1.trc+{folder}/a9_s1_t1.trc"])
    (cell,) = grid.cells()
    assert cell.id.startswith("a1_s1_t1+a9_s1_t1.")
    config = cell.config()
    assert [p.name for p in config.motion_paths] == ["a1_s1_t1.trc", "a9_s1_t1.trc"]
    with pytest.raises(BadInput, match="nothing.*matches no file"):
        Grid.build(motions=[f"{folder}/a1_s1_t1.trc+{folder}/nothing*.trc"])
    with pytest.raises(BadInput, match="matches 2 files"):
        Grid.build(motions=[f"{folder}/a1_s1_t1.trc+{folder}/a9_s1_t[12].trc"])


def test_scripted_programs_in_an_evaluation():
    texts = programs(["all*2", "line-left,circle-cw"])
    assert len(texts) == len(FIGURES) + 1 and texts[0] == "hline*2"
    label = of_cell("figure", "line-left,circle-cw", Labels())
    assert label.program == (FigureName("line", "left"), FigureName("circle", "cw"))
    assert program_correct(label.program, label.program) is True
    assert program_correct(label.program, label.program[:1]) is False
    assert program_correct(label.program, (FigureName("line", "left"),
                                           FigureName("circle", "ccw"))) is False
    with pytest.raises(BadInput):
        programs(["circle*0"])


def _headline_metrics(program: list[dict[str, object]]) -> dict[str, object]:
    stat = {"mean": 1.0}
    sticks = {"stick_error_deg": {"upper": stat, "lower": stat, "overall": stat}}
    return {"perception": sticks, "reproduction": sticks,
            "drawing": {"demo_class": "circle", "robot_class": "other", "shape_error": 0.1,
                        "closure": 0.4, "program": program, "program_text": "circle ccw*2",
                        "robot_program_text": "circle ccw, line left"},
            "inverse": {"joint_error_deg": {"rms": 0.1}},
            "frames": {"with_figure": 9, "demonstration": 10}}


def test_the_terminal_summary_names_the_programs_of_several_figures():
    from robotlib.commands.shared.console import summary_table

    circle = {"kind": "circle", "direction": "ccw"}
    text = summary_table(_headline_metrics([{"repeat": 2, "figure": circle}]))
    assert "program: demonstrator circle ccw*2; robot circle ccw, line left" in text
    assert "program:" not in summary_table(_headline_metrics([{"repeat": 1, "figure": circle}]))

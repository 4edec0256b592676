"""`robotlib imitate --figure F` without `--from-rest`: the arm stretched out for the
registration, turned to the figure's start, then the figure. Its drawing part starts straight
after the turn, and every scripted figure is read and redrawn as scripted."""

import json
from pathlib import Path

import pytest

from robotlib.cli import main
from robotlib.evaluate.labels import known_label
from robotlib.motion.figures import FIGURES, FigureSpec, figure_truth

BOUNDARY_FRAMES = 3  # the drawing part's ends within this many frames of the script's


def imitate(tmp_path: Path, figure: str, *args: str) -> dict:
    out = tmp_path / f"{figure}{''.join(args)}"
    assert main(["imitate", "--figure", figure, *args, "--out", str(out)]) == 0
    return json.loads((out / "metrics.json").read_text())


def figure_of(drawing_figure: dict | None) -> tuple[str | None, str | None, int | None]:
    assert drawing_figure is not None
    return drawing_figure["kind"], drawing_figure["direction"], drawing_figure["corners"]


def assert_read_as_scripted(m: dict, figure: str) -> None:
    d = m["drawing"]
    truth = figure_truth(FigureSpec(figure))
    assert figure_of(d["demo_figure"]) == truth
    first, last = d["true_figure"]["segment"]
    got_first, got_last = d["demo_figure"]["segment"]
    assert abs(got_first - first) <= BOUNDARY_FRAMES and abs(got_last - last) <= BOUNDARY_FRAMES


@pytest.mark.parametrize("figure", ["triangle", "cross"])
@pytest.mark.parametrize("level", ["figure", "path"])
def test_a_triangle_and_a_cross_are_drawn_from_registration(tmp_path, figure, level):
    """The first things a user tries: the default perception and robot, with ink."""
    m = imitate(tmp_path, figure, "--level", level)
    assert_read_as_scripted(m, figure)
    d = m["drawing"]
    assert d["source"] == "ink"
    kind, _, corners = figure_of(d["robot_figure"])
    assert (kind, corners) == figure_truth(FigureSpec(figure))[::2]
    assert d["shape_error"] <= 0.3


PERCEPTIONS = ("thesis", "perspective", "oracle")


@pytest.mark.slow
@pytest.mark.parametrize("perception", PERCEPTIONS)
@pytest.mark.parametrize("level", ["joints", "path", "figure"])
@pytest.mark.parametrize("figure", FIGURES)
def test_every_scripted_figure_from_registration(tmp_path, figure, level, perception):
    """Every figure, level and perception: the demonstration read as scripted; at the path and
    figure levels the ink read as the figure; at the joints level (a copy of the posture, as
    the thesis did) the ink in the demonstration's class (`drawing.demo_class`, the thesis's
    hline, vline, circle or other, read off the recognised figures) and, where the figure has
    a class of its own, that one. The posture copy rounds the square's corners: its ink is read
    as a circle."""
    m = imitate(tmp_path, figure, "--level", level, "--perception", perception)
    assert_read_as_scripted(m, figure)
    d = m["drawing"]
    if level == "joints":
        assert d["robot_class"] == ("circle" if figure == "square" else d["demo_class"])
        expected = known_label(figure).drawing_class
        if expected is not None:
            assert d["demo_class"] == expected
        return
    truth = figure_truth(FigureSpec(figure))
    kind, direction, corners = figure_of(d["robot_figure"])
    assert kind == truth[0] and corners == truth[2]
    if truth[1] is not None:
        assert direction == truth[1]
    assert d["shape_error"] <= 0.3

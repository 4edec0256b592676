"""Board paths: shape error, closure, and the hline/vline/circle class read off the recogniser's
figure."""

import numpy as np
import pytest

from robotlib.arc_length import resample_by_arc_length
from robotlib.common.errors import BadInput
from robotlib.gesture import FigureName, recognise_path
from robotlib.pipeline.drawing import board_uv, closure, shape_error

T = np.linspace(0, 2 * np.pi, 80)
CIRCLE = np.c_[0.1 * np.cos(T), 0.1 * np.sin(T)]
HLINE = np.c_[np.linspace(-0.1, 0.1, 40), np.zeros(40)]
VLINE = np.c_[np.zeros(40), np.linspace(-0.1, 0.1, 40)]


def test_shape_error_ignores_position_scale_and_direction_not_rotation():
    moved = CIRCLE * 2.5 + [0.3, -0.2]
    assert shape_error(CIRCLE, moved) < 1e-3
    assert shape_error(HLINE, HLINE[::-1] * 0.5) < 1e-9
    assert shape_error(HLINE, VLINE) > 1.0  # a horizontal line must stay horizontal
    assert shape_error(CIRCLE, HLINE) > 0.5


def test_shape_error_grows_with_distortion():
    ellipse = CIRCLE * [1.0, 0.8]
    flatter = CIRCLE * [1.0, 0.5]
    assert 0 < shape_error(CIRCLE, ellipse) < shape_error(CIRCLE, flatter)


@pytest.mark.parametrize("path, expected", [
    (HLINE, "hline"), (VLINE, "vline"), (CIRCLE, "circle"),
    (np.c_[np.linspace(0, 0.2, 40), np.linspace(0, 0.2, 40)], "other"),  # diagonal
    (np.r_[HLINE, np.c_[np.full(40, 0.1), np.linspace(0, 0.2, 40)]], "other"),  # an L
    (CIRCLE[:40], "other"),  # half a circle
])
def test_the_class_is_the_recognised_figures(path, expected):
    assert recognise_path(path).name.drawing_class == expected


def test_the_class_tolerates_tremor():
    rng = np.random.default_rng(0)
    for path, expected in ((HLINE, "hline"), (VLINE, "vline"), (CIRCLE, "circle")):
        noisy = path + rng.normal(0, 0.004, path.shape)
        assert recognise_path(noisy).name.drawing_class == expected


@pytest.mark.parametrize("name, expected", [
    ("line left", "hline"), ("line right", "hline"), ("line up", "vline"),
    ("line down", "vline"), ("line up-left", "other"), ("line", "other"),
    ("circle cw", "circle"), ("circle", "circle"), ("triangle cw", "other"),
    ("square ccw", "other"),
    ("cross", "other"), ("wave", "other"), ("other", "other"),
])
def test_each_figure_has_one_class(name, expected):
    assert FigureName.parse(name).drawing_class == expected


def test_a_drawing_says_the_class_of_its_figures():
    from robotlib.pipeline.drawing import compare

    d = compare(HLINE, VLINE)  # the robot's ink read by the recogniser: a line up
    assert d.robot_figure is not None and d.robot_figure["kind"] == "line"
    assert d.robot_class == "vline" and d.demo_class is None  # no demonstration read yet
    assert compare(HLINE, VLINE[:1]).robot_class is None  # one point: nothing drawn


def test_closure():
    assert closure(CIRCLE) < 1e-9
    assert closure(HLINE) == pytest.approx(1.0)


def test_board_uv_is_the_drawers_view():
    # a point to the drawer's right (-y) and up (+z) is at positive u and v
    np.testing.assert_allclose(board_uv([[0.4, -0.2, 0.1]]), [[0.2, 0.1]])


def test_bad_paths():
    with pytest.raises(BadInput, match="at least two"):
        shape_error([[0.0, 0.0]], CIRCLE)
    with pytest.raises(BadInput, match=r"\(N, 2\)"):
        shape_error(np.zeros((5, 3)), CIRCLE)
    with pytest.raises(BadInput, match=r"\(N, 2\)"):
        closure(np.zeros(5))
    # NaN rows dropped
    assert shape_error(np.r_[CIRCLE, [[np.nan, np.nan]]], CIRCLE) < 1e-9


def test_loop_shape_error_frees_a_closed_figures_start_only():
    from robotlib.pipeline.drawing import loop_shape_error

    later = np.roll(CIRCLE[:-1], 13, axis=0)  # the same circle begun 60 degrees on
    assert shape_error(CIRCLE, later) > 0.5  # DESIGN's metric counts the start
    assert loop_shape_error(CIRCLE, later) < 0.05
    assert loop_shape_error(CIRCLE, later[::-1]) < 0.05  # either way round
    assert loop_shape_error(CIRCLE, CIRCLE * [1.0, 0.5]) > 0.2  # a squashed circle stays wrong
    assert loop_shape_error(HLINE, HLINE) is None  # an open reference has no loop


def test_the_pen_up_move_between_strokes_is_not_drawn():
    from robotlib.pipeline.drawing import joined

    s = np.linspace(-0.1, 0.1, 30)
    first, second = np.c_[s, s], np.c_[s, -s][::-1]  # an X: "/" then "\" from its top
    cross = joined((first, second))
    assert np.isnan(cross[30]).all() and len(cross) == 61
    # the same two strokes, joined by the hand's move through the air (up the side, round)
    air = np.c_[np.full(20, 0.1) + 0.05 * np.sin(np.linspace(0, np.pi, 20)),
                np.linspace(0.1, -0.1, 20)]
    through_air = np.r_[first, air, second]
    assert shape_error(cross, np.r_[first, second]) > 0.1  # a chord drawn between the strokes
    assert shape_error(cross, joined((first * 2.0, second * 2.0))) < 1e-9
    assert shape_error(cross, through_air) > 0.1
    # strokes that meet end to start are one path: splitting it loses no length
    assert shape_error(joined((first, air, second)), through_air) < 1e-9
    with pytest.raises(BadInput, match="at least two"):  # one point is no drawing
        shape_error(joined((first[:1],)), cross)


def test_a_scripted_cross_is_compared_by_its_two_strokes():
    from robotlib.pipeline.config import ImitationConfig
    from robotlib.pipeline.demonstration import demonstration
    from robotlib.pipeline.drawing import reference_drawing

    demo = demonstration(ImitationConfig(figure="cross"))
    uv = reference_drawing(demo).uv
    gaps = np.isnan(uv[:, 0])
    assert gaps.sum() == len(uv) - demo.drawing.sum() > 0  # the pen-up frames, and no others
    assert not gaps[0] and not gaps[-1]
    # the gap has no length: resampled, no point lies between the strokes' ends
    ends = uv[np.flatnonzero(gaps)[[0, -1]] + [-1, 1]]
    between = resample_by_arc_length(uv, 100)
    mid = 0.5 * (ends[0] + ends[1])
    assert np.min(np.linalg.norm(between - mid, axis=1)) > 0.2 * np.linalg.norm(ends[1] - ends[0])


def test_strokes_are_matched_stroke_by_stroke():
    """Two crosses whose strokes differ in length by a few percent: no resampled point falls
    at one's first stroke's end and at the other's second stroke's start."""
    from robotlib.pipeline.drawing import joined

    s = np.linspace(-0.1, 0.1, 30)
    first, second = np.c_[s, s], np.c_[s, -s][::-1]
    longer = np.r_[first, [[0.106, 0.106]]]  # the first stroke drawn on by 6 mm
    reference, ink = joined((first, second)), joined((longer, second))
    assert shape_error(reference, ink) < 0.05
    a, b = resample_by_arc_length(reference, 100), resample_by_arc_length(ink, 100)
    assert np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))) > 0.01  # one sample jumps strokes


def _ink_of(plan: np.ndarray, step_m: float = 1e-4) -> np.ndarray:
    """A pen's ink along ``plan`` sampled every ``step_m`` (a physics step's travel)."""
    return resample_by_arc_length(plan, step=step_m)


def test_the_ink_is_measured_at_the_pens_resolution_not_its_slip():
    """A pen that lands and lifts slipping 1 mm back and forth over ink it already left draws
    the same figure on the board: the shape error of its ink against its plan stays that of the
    plain ink, where the raw samples (their arc length grown by the slip) drift along it."""
    from robotlib.pipeline.drawing import INK_RESOLUTION_M, compare, drawn_path, resolved

    plan = 0.03 * np.c_[np.cos(T), np.sin(T)]  # a circle 6 cm across, as the robot draws
    ink = _ink_of(plan)
    back = ink[0] + 1e-3 * (ink[1] - ink[0]) / np.linalg.norm(ink[1] - ink[0])
    slip = np.linspace(ink[0], back, 10)
    slipped = np.concatenate([slip, slip[::-1], slip, slip[::-1], ink, ink[-10:][::-1],
                              ink[-10:]])
    raw = shape_error(plan, slipped)
    assert raw > 0.02  # what the raw samples measure: the slip moved the resampled points
    assert shape_error(plan, drawn_path((slipped,), slipped)) < 0.01
    assert compare(plan, slipped, (slipped,)).shape_error < 0.01
    assert shape_error(plan, drawn_path((ink,), ink)) < 0.01
    # a stroke's real shape, coarser than the resolution, is kept: a zigzag 5 mm across
    # stays far nearer its plan than the straight line through it
    zig = np.c_[np.linspace(0, 0.06, 13), 0.005 * (np.arange(13) % 2)]
    np.testing.assert_allclose(resolved(_ink_of(zig))[[0, -1]], zig[[0, -1]], atol=1e-12)
    flat = shape_error(zig, zig * [1, 0] + [0, 0.0025])
    assert shape_error(zig, drawn_path((_ink_of(zig),), zig)) < 0.3 * flat
    kept = resolved(_ink_of(plan))
    assert np.all(np.linalg.norm(np.diff(kept[:-1], axis=0), axis=1) >= INK_RESOLUTION_M)


def test_each_figure_is_measured_by_its_own_shape_wherever_the_layout_put_it():
    from robotlib.pipeline.drawing import Drawing, figure_shape_errors, joined

    t = np.linspace(0, 2 * np.pi, 60)
    circle = np.c_[np.cos(t), np.sin(t)] * 0.1
    line = np.c_[np.linspace(0.0, 0.3, 20), np.zeros(20)]
    figures = (joined((circle,)), joined((line,)))
    # the robot's: the same two figures, re-laid (the line above the circle, half the size)
    drawn = (0.5 * circle + [2.0, 0.0], 0.5 * line + [2.0, 0.3])
    errors = figure_shape_errors(figures, drawn, (0, 1))
    assert errors is not None and all(e is not None and e < 1e-3 for e in errors)
    whole = shape_error(joined(figures), joined(drawn))
    assert whole > 0.2  # the layout moved: the whole drawing is another shape
    # a line drawn for the circle is measured as one
    swapped = figure_shape_errors(figures, drawn[::-1], (0, 1))
    assert swapped is not None and all(e is not None and e > 0.3 for e in swapped)
    # a figure the robot drew nothing of has no error, and the worst is then unknown
    missing = figure_shape_errors(figures, drawn[:1], (0,))
    assert missing is not None and missing[1] is None
    d = Drawing(None, np.zeros((0, 2)), (), np.zeros((0, 2)), "ink", None, None, None, None,
                None, figure_shape_errors=missing)
    assert d.figure_shape_error_max is None
    assert figure_shape_errors(figures, drawn, None) is None  # strokes of unknown figures
    assert figure_shape_errors(figures, drawn, (0,)) is None  # not one figure a stroke


def test_a_scripted_programs_reference_splits_into_its_figures_by_the_scripts_strokes():
    from robotlib.pipeline.config import ImitationConfig
    from robotlib.pipeline.demonstration import demonstration
    from robotlib.pipeline.drawing import reference_drawing, script_strokes_per_figure

    config = ImitationConfig(figure="circle,cross", from_rest=True)
    counts = script_strokes_per_figure(config)
    assert counts == (1, 2)
    ref = reference_drawing(demonstration(config), counts)
    assert ref.figures is not None and len(ref.figures) == 2
    assert [int(np.isnan(f[:, 0]).any()) for f in ref.figures] == [0, 1]  # the cross's gap
    finite = [f[np.isfinite(f[:, 0])] for f in ref.figures]
    assert sum(len(f) for f in finite) == int(np.isfinite(ref.uv[:, 0]).sum())
    assert reference_drawing(demonstration(config), (1, 1)).figures is None  # counts disagree

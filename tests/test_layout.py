"""The layout planner: a program's figures on the robot's board, kept, scaled as one or re-laid
in reading order, never inking a keep-out region; a program that cannot be drawn says so."""

from __future__ import annotations

import numpy as np
import pytest

from robotlib.common.errors import BadInput, RuntimeFailure
from robotlib.gesture import Region, place_in_region
from robotlib.gesture.layout import (
    KEEP_OUT_CLEARANCE_M,
    KEPT,
    LEGIBLE_SIZE_M,
    MIN_FIGURE_M,
    RELAID,
    SCALED,
    plan_layout,
    reading_order,
)

REGION = Region(-0.07, -0.04, 0.07, 0.04)  # the default board's comfortable region, 14 x 8 cm
MARGIN_M = 0.01
T = np.linspace(0.0, 2.0 * np.pi, 80)


def circle(centre=(0.0, 0.0), radius=0.15):
    return [np.stack([np.cos(T), np.sin(T)], 1) * radius + np.asarray(centre)]


def cross(centre=(0.0, 0.0), half=0.12):
    c = np.asarray(centre)
    return [np.array([[-half, half], [half, -half]]) + c,
            np.array([[half, half], [-half, -half]]) + c]


def dense(strokes, step=2e-4):
    out = []
    for s in strokes:
        for a, b in zip(s[:-1], s[1:], strict=True):
            n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
            out.append(a + np.linspace(0, 1, n + 1)[:, None] * (b - a))
    return np.concatenate(out)


def inside(points, rect, grow=0.0):
    u0, v0, u1, v1 = rect
    return ((points[:, 0] > u0 - grow) & (points[:, 0] < u1 + grow)
            & (points[:, 1] > v0 - grow) & (points[:, 1] < v1 + grow))


def test_a_single_figure_on_a_free_board_is_place_in_regions_placement():
    fig = circle((0.3, -0.1))
    layout = plan_layout([fig], REGION, (), MARGIN_M)
    alone = place_in_region(fig, REGION, MARGIN_M)
    assert layout.mode == KEPT and layout.scale == alone.scale
    np.testing.assert_allclose(layout.strokes[0], alone.strokes[0], atol=1e-12)


def test_a_layout_that_fits_at_the_figures_size_is_kept():
    # the figure drawn twice in the same place: the pair is as large as one
    layout = plan_layout([circle(), circle((0.01, 0.0))], REGION, (), MARGIN_M)
    one = place_in_region(circle(), REGION, MARGIN_M)
    assert layout.mode == KEPT
    assert layout.scale == pytest.approx(min(one.scale, place_in_region(
        circle((0.01, 0.0)), REGION, MARGIN_M).scale), rel=1e-12)
    shift = layout.figures[1].strokes[0] - layout.figures[0].strokes[0]
    np.testing.assert_allclose(shift, np.tile([0.01 * layout.scale, 0.0], (len(T), 1)),
                               atol=1e-12)


def test_a_layout_too_wide_is_scaled_as_one_keeping_the_relative_positions():
    program = [circle(), cross((0.4, 0.05))]
    layout = plan_layout(program, REGION, (), MARGIN_M)
    top = min(place_in_region(f, REGION, MARGIN_M).scale for f in program)
    assert layout.mode == SCALED and layout.scale < top
    # the second figure stands where it stood relative to the first, times the scale
    a0, b0 = program[0][0][0], program[1][0][0]
    a1, b1 = layout.figures[0].strokes[0][0], layout.figures[1].strokes[0][0]
    np.testing.assert_allclose(b1 - a1, layout.scale * (b0 - a0), atol=1e-12)
    pts = np.concatenate(layout.strokes)
    assert pts[:, 0].min() >= REGION.u0_m + MARGIN_M - 1e-12
    assert pts[:, 0].max() <= REGION.u1_m - MARGIN_M + 1e-12


def test_a_layout_that_would_be_too_small_is_relaid_in_reading_order():
    # five circles in a row: scaled as one each would be smaller than a circle is legible
    program = [circle((0.4 * k, 0.0)) for k in range(5)]
    layout = plan_layout(program, REGION, (), MARGIN_M, ["circle"] * 5)
    assert layout.mode == RELAID
    sizes = [np.ptp(np.concatenate(p.strokes), axis=0).max() for p in layout.figures]
    assert min(sizes) >= LEGIBLE_SIZE_M["circle"] - 1e-9
    centres = [np.concatenate(p.strokes).mean(axis=0) for p in layout.figures]
    # reading order: along a row left to right, and a later row lower
    for a, b in zip(centres[:-1], centres[1:], strict=True):
        assert b[0] > a[0] + 1e-6 or b[1] < a[1] - 1e-6


def test_each_figure_is_drawn_no_smaller_than_its_kind_is_legible():
    # five crosses in a row: as one they are 2.1 cm, legible as crosses (2 cm), not as figures
    # of an unknown kind (the largest legible size, 2.75 cm)
    program = [cross((0.28 * k, 0.0)) for k in range(5)]
    crosses = plan_layout(program, REGION, (), MARGIN_M, ["cross"] * 5)
    unknown = plan_layout(program, REGION, (), MARGIN_M)
    assert (crosses.mode, unknown.mode) == (SCALED, RELAID)
    largest = max(LEGIBLE_SIZE_M.values())
    for layout, least in ((crosses, LEGIBLE_SIZE_M["cross"]), (unknown, largest)):
        sizes = [np.ptp(np.concatenate(p.strokes), axis=0).max() for p in layout.figures]
        assert min(sizes) >= least - 1e-9
    assert min(LEGIBLE_SIZE_M.values()) >= MIN_FIGURE_M
    with pytest.raises(BadInput, match="2 kinds for 5 figures"):
        plan_layout(program, REGION, (), MARGIN_M, ["cross"] * 2)


def test_reading_order_is_left_to_right_then_top_to_bottom():
    # demonstrated: bottom right, top left, top right, bottom left
    program = [circle((0.5, -0.5)), circle((0.0, 0.0)), circle((0.5, 0.02)), circle((0, -0.5))]
    assert reading_order(program) == [1, 2, 3, 0]


def test_a_keep_out_in_the_middle_shifts_or_relays_and_is_never_inked():
    keep = (-0.02, -0.02, 0.02, 0.02)
    one = plan_layout([circle()], REGION, [keep], MARGIN_M)
    assert one.mode == SCALED  # the whole region's circle would cross it
    pair = plan_layout([circle(), cross((0.4, 0.0))], REGION, [keep], MARGIN_M)
    assert pair.mode in (SCALED, RELAID)
    for layout in (one, pair):
        pts = dense(layout.strokes)
        assert not inside(pts, keep, KEEP_OUT_CLEARANCE_M - 1e-9).any()


def test_no_pen_down_point_of_any_program_lies_in_a_keep_out():
    rng = np.random.default_rng(7)
    planned = failed = 0
    for _ in range(40):
        program = []
        for _ in range(int(rng.integers(1, 4))):
            centre = rng.uniform(-0.5, 0.5, 2)
            program.append([centre + np.cumsum(rng.normal(0, 0.05, (int(rng.integers(2, 12)), 2)),
                                               axis=0)
                            for _ in range(int(rng.integers(1, 3)))])
        keeps = []
        for _ in range(int(rng.integers(0, 3))):
            lo = rng.uniform([REGION.u0_m, REGION.v0_m], [REGION.u1_m - 0.01, REGION.v1_m - 0.01])
            keeps.append((*lo, *(lo + rng.uniform(0.005, 0.04, 2))))
        try:
            layout = plan_layout(program, REGION, keeps, MARGIN_M)
        except RuntimeFailure as exc:
            assert "cannot be drawn" in str(exc)
            failed += 1
            continue
        planned += 1
        pts = dense(layout.strokes)
        for k in keeps:
            assert not inside(pts, k, KEEP_OUT_CLEARANCE_M - 1e-9).any(), (layout.mode, k)
        assert pts[:, 0].min() >= REGION.u0_m - 1e-9 and pts[:, 0].max() <= REGION.u1_m + 1e-9
        assert pts[:, 1].min() >= REGION.v0_m - 1e-9 and pts[:, 1].max() <= REGION.v1_m + 1e-9
        assert len(layout.figures) == len(program)
    # random walks of sizes up to ten times apart: half cannot be drawn with every figure
    # legible (20 of the 40 are planned)
    assert planned >= 15 and planned + failed == 40


def test_a_program_that_cannot_be_drawn_says_what_could():
    covered = (REGION.u0_m, REGION.v0_m, REGION.u1_m, REGION.v1_m)
    with pytest.raises(RuntimeFailure, match=r"cannot be drawn .* 0 of them"):
        plan_layout([circle(), circle((0.4, 0))], REGION, [covered], MARGIN_M)
    # the left 5 cm free: one figure fits there, not three
    left = (REGION.u0_m + 0.06, REGION.v0_m, REGION.u1_m, REGION.v1_m)
    program = [circle((0.4 * k, 0)) for k in range(3)]
    with pytest.raises(RuntimeFailure, match=r"3 figure\(s\) cannot be drawn"):
        plan_layout(program, Region(-0.07, -0.04, 0.07, 0.04), [left], MARGIN_M)


@pytest.mark.parametrize("figures, keep, says", [
    ([], [], "at least one figure"),
    ([[np.zeros((2, 3))]], [], "finite (K, 2)"),
    ([[np.array([[0.0, np.nan], [1.0, 1.0]])]], [], "finite (K, 2)"),
    ([circle()], [(0.02, 0.0, 0.01, 0.01)], "u0 < u1"),
])
def test_bad_programs_and_keep_outs_are_bad_input(figures, keep, says):
    with pytest.raises(BadInput, match=says.replace("(", r"\(").replace(")", r"\)")):
        plan_layout(figures, REGION, keep, MARGIN_M)

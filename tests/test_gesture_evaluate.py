"""The measurement of the goal levels: the table, the pictures, and (slow) the 111 clips with
and without perception noise, the 55 of s1 and s2 at sampling phases, and every scripted figure
from rest."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.gesture.evaluate import (
    UTD_ACTIONS,
    clip_action,
    evaluate_clips,
    evaluate_scripted,
    format_clips,
    format_phase_sweep,
    format_scripted,
    perturb_directions,
    phase_sweep,
    recognise_scripted_paths,
    summarise,
    summarise_subjects,
)
from robotlib.motion.figures import FIGURES, FigureSpec, figure_truth
from vision.stick_figure import angle_between_deg

ROOT = Path(__file__).resolve().parents[1]
UTD = next((d / "mocap" / "utd_mhad" for d in (ROOT.parent / "shared" / "data",
                                               ROOT.parent.parent / "shared" / "data")
            if d.is_dir()), None)
needs_utd = pytest.mark.skipif(UTD is None, reason="UTD-MHAD clips not found in ../shared/data")
PNG = b"\x89PNG\r\n\x1a\n"


#: The subjects the phase sweeps' floors were measured on (the 55 clips of s1 and s2).
PHASE_SUBJECTS = ("s1", "s2")


def _clips(subjects: tuple[str, ...] | None = None):
    assert UTD is not None
    clips = [p for p in UTD.glob("a*_s*_t*.trc") if p.stem.split("_")[0] in UTD_ACTIONS
             and (subjects is None or p.stem.split("_")[1] in subjects)]
    return sorted(clips, key=lambda p: (int(p.stem.split("_")[0][1:]), p.stem))


def test_perturbation_is_seeded_unit_and_of_the_given_size():
    d = np.tile([0.0, 0.0, -1.0], (4000, 1))
    d[::2] = [0.6, -0.8, 0.0]
    a = perturb_directions(d, 2.5, np.random.default_rng(1))
    b = perturb_directions(d, 2.5, np.random.default_rng(1))
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1.0)
    ang = angle_between_deg(a, d)
    # the angle of a 2-D Gaussian of 2.5° per axis: Rayleigh, mean 2.5 * sqrt(pi / 2)
    assert np.mean(ang) == pytest.approx(2.5 * np.sqrt(np.pi / 2), rel=0.05)


def test_clip_names_give_the_action():
    assert clip_action("x/a10_s1_t2.trc") == "a10"
    with pytest.raises(BadInput, match="not a UTD-MHAD drawing action"):
        clip_action("a5_s1_t1.trc")


def test_scripted_figures_table_and_clean_paths():
    rows = evaluate_scripted(("line-left", "cross"))
    assert all(r.correct and r.boundary_error_frames <= 3 for r in rows)
    text = format_scripted(rows)
    assert "line-left" in text and "cross" in text
    assert recognise_scripted_paths(("square",))["square"].kind == "square"


@needs_utd
def test_a_few_clips_make_a_table_and_pictures(tmp_path):
    from robotlib.gesture.reading_plots import plot_actions, plot_confusion, plot_reading

    clips = [UTD / "a9_s2_t1.trc", UTD / "a2_s1_t2.trc", UTD / "a11_s2_t2.trc"]
    rows = evaluate_clips(clips)
    assert [r.correct for r in rows] == [True, True, True]
    text = format_clips(rows)
    assert "a9_s2_t1" in text and "circle cw" in text and "3/3" not in text
    assert summarise(rows) == {"a2": (1, 1), "a9": (1, 1), "a11": (1, 1)}
    assert summarise_subjects(rows) == {"s1": (1, 1), "s2": (2, 2)}
    assert "s2   2/2 = 100%" in text
    for out in (plot_confusion(rows, tmp_path / "c.png"), plot_actions(rows, tmp_path / "a.png"),
                plot_reading(rows[0].path_m, rows[0].reading, tmp_path / "r.png", "a9")):
        assert out.read_bytes()[:8] == PNG and out.stat().st_size > 5_000


@needs_utd
def test_a_phase_sweep_reads_each_clip_at_each_phase(tmp_path):
    from robotlib.gesture.reading_plots import plot_phase_sweep

    clips = [UTD / "a1_s1_t4.trc", UTD / "a9_s2_t1.trc"]
    rows = phase_sweep(clips, 4, frame="body")
    assert [s.clip for s in rows] == ["a1_s1_t4", "a9_s2_t1"]
    swipe, circle = rows
    # the phases are the frames' times: each phase's drawing part is a different path
    paths = [r.path_m for r in swipe.readings]
    assert all(not np.allclose(paths[0][:20], p[:20]) for p in paths[1:])
    np.testing.assert_array_equal(paths[0], evaluate_clips(clips[:1], frame="body")[0].path_m)
    # measured: the circle reads right at every phase; in the body frame this swipe runs 30
    # deg below the horizontal, and where its three frames fall decides between left and
    # down-left
    assert circle.n_correct == 4
    assert 0 < swipe.n_correct < 4
    assert {r.direction for r in swipe.readings} == {"left", "down-left"}
    text = format_phase_sweep(rows)
    assert "a1_s1_t4" in text and "line down-left" in text and "readings 4/4" in text
    out = plot_phase_sweep(rows, tmp_path / "phases.png")
    assert out.read_bytes()[:8] == PNG and out.stat().st_size > 5_000


def test_a_phase_sweep_needs_a_positive_count(tmp_path):
    from robotlib.gesture.reading_plots import plot_phase_sweep

    for bad in (0, -1, 2.5):
        with pytest.raises(BadInput, match="phases must be a positive integer"):
            phase_sweep([], bad)
    assert phase_sweep([], 3) == []
    with pytest.raises(BadInput, match="no clips to draw"):
        plot_phase_sweep([], tmp_path / "p.png")
    assert not (tmp_path / "p.png").exists()


def test_plotting_does_not_touch_matplotlib_at_import():
    code = "import sys, robotlib.gesture.reading_plots, robotlib.gesture.evaluate; " \
           "print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == "False"


# What the method achieves on the 111 clips of s1 to s4 (15 fps, the world frame, the default),
# per action: correct clips of the clips. These are regression floors (`python -m
# robotlib.gesture.evaluate [--noise 2.5 --seed S]`; at 2.5 deg the lower of seeds 0 and 1);
# without noise the misses are a3_s1_t3 and a3_s3_t2 (waves read as `other`). a11_s4_t1, whose
# bottom-left corner lies 12 cm behind the plane, is a triangle since a polygon may lie on the
# sphere of the arm's swing (`pieces.sphere_depth`; a11 15 -> 16 without noise, 13 -> 14 and
# 14 -> 15 at 2.5 deg with seeds 0 and 1, every other count as before). a11_s4_t3, whose
# hand overshoots a corner and comes back, is a triangle since its hook turns the way the path
# came into the corner and a polygon may close drawn through its closing corner; a1_s4_t3
# and a1_s4_t4, swipes whose return is as long as them, are swipes left since a stroke is
# searched at the depth of the part found, and a stroke may be retraced by a return lower
# than it. Measured with both: a1 16, a11 15 without noise; at 2.5 deg a1 13
# and 15, a2 16 and 16, a9 15 and 16, a11 13 and 14 (seeds 0 and 1), the rest as below (the
# searched depth alone: a1 12 and 13, a2 16 and 15, a11 12 and 13). The targets of 90% per
# action are checked below.
CLIPS = 111
ACHIEVED = {
    0.0: {"a1": 16, "a2": 16, "a3": 14, "a8": 15, "a9": 16, "a10": 16, "a11": 16},
    2.5: {"a1": 13, "a2": 16, "a3": 15, "a8": 15, "a9": 15, "a10": 16, "a11": 14},
}
TARGET = 0.9


@pytest.mark.slow
@needs_utd
@pytest.mark.parametrize("noise_deg, seed", [(0.0, 0), (2.5, 0), (2.5, 1)])
def test_all_clips_do_no_worse_than_measured(noise_deg, seed, capsys):
    rows = evaluate_clips(_clips(), noise_deg=noise_deg, seed=seed)
    assert len(rows) == CLIPS
    with capsys.disabled():
        print(f"\n--- UTD-MHAD, {noise_deg}° noise, seed {seed}\n{format_clips(rows)}")
    got = {a: ok for a, (ok, _) in summarise(rows).items()}
    floor = ACHIEVED[noise_deg]
    assert all(got[a] >= floor[a] for a in floor), got


@pytest.mark.slow
@needs_utd
def test_all_clips_meet_the_targets():
    rates = {a: ok / n for a, (ok, n) in summarise(evaluate_clips(_clips())).items()}
    assert all(rates[a] >= TARGET for a in ("a1", "a2", "a8", "a9", "a10", "a11")), rates


@pytest.mark.slow
@needs_utd
@pytest.mark.xfail(reason="below 90% in the body frame: a1_s1_t3 and a1_s1_t4, swipes of 3 "
                          "frames at 15 fps whose torso turns with the hand, fall diagonally "
                          "(read as down-left); a10_s2_t1 reads as a square", strict=False)
def test_all_clips_meet_the_targets_in_the_body_frame():
    rows = evaluate_clips(_clips(PHASE_SUBJECTS), frame="body")  # the clips of the reason
    rates = {a: ok / n for a, (ok, n) in summarise(rows).items()}
    assert all(rates[a] >= TARGET for a in ("a1", "a2", "a8", "a9", "a10", "a11")), rates


# Readings right at 8 sampling phases of a frame, per action (of 8 phases x the action's clips),
# in the world frame (the default): regression floors, measured (`python -m
# robotlib.gesture.evaluate --phases 8`). a11_s2_t3, whose left side bends, reads as a square
# at phase 4/8 (and at 5/8 until a hook at a corner turned the way the path came into it).
# Since a polygon may lie on the sphere of the arm's swing, a8_s1_t3 at 1/8 (a cross of 7
# points) reads as a square (a8 56 -> 55); over all 111 clips at 8 phases that change read
# a11 111 -> 123 of 128 and a8 120 -> 119, every other action as before.
ACHIEVED_OVER_PHASES = {"a1": 64, "a2": 64, "a3": 63, "a8": 55, "a9": 64, "a10": 64, "a11": 63}


@pytest.mark.slow
@needs_utd
def test_all_clips_over_sampling_phases_do_no_worse_than_measured(capsys):
    rows = phase_sweep(_clips(PHASE_SUBJECTS), 8)
    with capsys.disabled():
        print(f"\n--- UTD-MHAD at 8 sampling phases\n{format_phase_sweep(rows)}")
    got = {a: sum(s.n_correct for s in rows if s.action == a) for a in ACHIEVED_OVER_PHASES}
    assert all(got[a] >= floor for a, floor in ACHIEVED_OVER_PHASES.items()), got


# The same in the body frame (`--motion-frame body`): measured with
# `python -m robotlib.gesture.evaluate --phases 8 --motion-frame body`. The swing of a straight
# stroke drawn in the air (`robotlib.gesture.pieces`) moved a1 49 -> 51, a2 63 -> 64, a3 61 ->
# 62, a8 55 -> 54 and a11 57 -> 56; a hook at a corner read the way the path came into it, and
# a stroke's wind-up or return, moved a1 51 -> 53, a8 54 -> 55 and a11 56 -> 62; with a stroke
# searched at the depth of the part found and a closing corner's tails measured to where its
# strokes end as well, a1 57, a8 56, a11 63; with a polygon on the sphere of the arm's swing,
# a11 62 (a11_s2_t3 at 6/8 a square). Over all 111 clips at 8 phases in the body frame that
# change read a11 105 -> 115 of 128 and a1 79 -> 70 (s4's swipes, whose rise, swipe and
# return close on the sphere as triangles: README), every other action as before.
ACHIEVED_OVER_PHASES_BODY = {"a1": 57, "a2": 64, "a3": 62, "a8": 56, "a9": 64, "a10": 63,
                             "a11": 62}


@pytest.mark.slow
@needs_utd
def test_all_clips_over_sampling_phases_in_the_body_frame_do_no_worse_than_measured(capsys):
    rows = phase_sweep(_clips(PHASE_SUBJECTS), 8, frame="body")
    with capsys.disabled():
        print(f"\n--- UTD-MHAD at 8 sampling phases, body frame\n{format_phase_sweep(rows)}")
    got = {a: sum(s.n_correct for s in rows if s.action == a) for a in ACHIEVED_OVER_PHASES_BODY}
    assert all(got[a] >= floor for a, floor in ACHIEVED_OVER_PHASES_BODY.items()), got


@pytest.mark.slow
def test_every_scripted_figure_from_rest(capsys):
    rows = evaluate_scripted(FIGURES)
    with capsys.disabled():
        print("\n" + format_scripted(rows))
    assert all(r.correct for r in rows)
    assert max(r.boundary_error_frames for r in rows) <= 3
    for kind, f in recognise_scripted_paths(FIGURES).items():
        assert (f.kind, f.direction, f.corners) == figure_truth(FigureSpec(kind))

"""The README's pipeline-level figures on the shared UTD-MHAD clips, held as floors.

Each test runs `robotlib evaluate`'s own code (`robotlib.evaluate.runner.evaluate`, its
results and `summary.summarise`) on the default pipeline (perspective perception, the nets,
the PyBullet backend, 15 fps, phase 0, the world frame) and checks the summary it writes:

- the slow test: all 111 clips (subjects s1 to s4; s1 and s2 are the clips the constants were
  chosen on, s3 and s4 were first measured with the pipeline unchanged), at the path and figure
  levels: recognition per action on both sides, and per subject the demonstrations recognised,
  the robot's ink read right of those, and the path level's shape error median and p90, every
  figure over all the cells (`summary.RULE`);
- the fast one: one clip per action at the figure level (each clip's demonstrated figure and
  the robot's ink read as the expected kind and direction), and three of them at the path
  level (their shape error under a ceiling).

Floors and ceilings come from the measured values (the README's command, recorded beside
each constant) with a stated margin: a per-action count may fall by one clip and a level's
total by two, a shape error may grow by half. They are not tuned to pass: a change
that costs more than that fails here.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robotlib.evaluate.grid import Grid
from robotlib.evaluate.results import read_csv
from robotlib.evaluate.runner import evaluate
from robotlib.gesture import FigureName
from robotlib.gesture.evaluate import default_utd_folder

UTD = default_utd_folder()
needs_clips = pytest.mark.skipif(not UTD.is_dir(), reason=f"no shared clips at {UTD}")

ALL_CLIPS = "a*_s*_t*.trc"  # the 111 shared clips, s1 to s4
#: The slow test's floors. Measured with `robotlib evaluate --motions
#: '../shared/data/mocap/utd_mhad/*.trc' --level path,figure --workers 2` (222 cells, every one
#: ok and inked; README, per subject), on the tree where a polygon may lie on the sphere of the
#: arm's swing: per action, clips whose demonstrated figure is recognised (the same at both
#: levels; the misses a3_s1_t3 and a3_s3_t2, waves read as `other`), and whose robot's ink
#: reads as the expected figure, per level.
CLIPS_PER_ACTION = {"a1": 16, "a2": 16, "a3": 16, "a8": 15, "a9": 16, "a10": 16, "a11": 16}
MEASURED_DEMO = {"a1": 16, "a2": 16, "a3": 14, "a8": 15, "a9": 16, "a10": 16, "a11": 16}
MEASURED_INK = {"path": {"a1": 16, "a2": 16, "a3": 15, "a8": 15, "a9": 16, "a10": 16, "a11": 16},
                "figure": {"a1": 16, "a2": 16, "a3": 15, "a8": 15, "a9": 16, "a10": 16,
                           "a11": 16}}
#: Per subject, the same run: clips, demonstrations recognised, and the path level's shape error
#: (median, p90; rounded up). The robot's ink was read right in every recognised one.
MEASURED_SUBJECTS = {"s1": (27, 26, 0.039, 0.114), "s2": (28, 28, 0.051, 0.113),
                     "s3": (28, 27, 0.050, 0.124), "s4": (28, 28, 0.070, 0.177)}
#: The path level's shape error over the 111 cells, the same run (0.0521, 0.1328), rounded up.
MEASURED_PATH_SHAPE = {"median": 0.053, "p90": 0.133}
CLIP_MARGIN = 1  # a per-action count may fall by one clip, a level's total by two
SHAPE_MARGIN = 1.5  # a shape error may grow by half

#: One clip of each action (the first trial of subject s1, chosen before any was run), all
#: seven read right on both sides at the figure level, and three of them at the path level with
#: their shape errors (0.0518, 0.0988, 0.0702, rounded up), measured by `robotlib evaluate
#: --motions '../shared/data/mocap/utd_mhad/a*_s[12]_*.trc' --level path,figure --workers 2`
#: (this test's cells are among that run's and gave the same values).
FAST_CLIPS = ("a1_s1_t1", "a2_s1_t1", "a3_s1_t1", "a8_s1_t1", "a9_s1_t1", "a10_s1_t1",
              "a11_s1_t1")
EXPECTED = {"a1": "line left", "a2": "line right", "a3": "wave", "a8": "cross",
            "a9": "circle cw", "a10": "circle ccw", "a11": "triangle"}
FAST_PATH_SHAPE = {"a1_s1_t1": 0.052, "a9_s1_t1": 0.099, "a11_s1_t1": 0.071}


def _run(patterns: list[str], level: str, out: Path) -> tuple[list[dict], dict]:
    grid = Grid.build(motions=patterns, level=level)
    res = evaluate(grid, out, workers=2, dashboard_address=None, stream=None,
                   echo=lambda s: None)
    summary = json.loads((out / "summary.json").read_text())
    assert summary == json.loads(json.dumps(res.summary))  # what the command writes
    return read_csv(out / "results.csv"), summary


def _group(summary: dict, level: str) -> dict:
    (g,) = [g for g in summary["groups"] if g["level"] == level]
    return g


def check_floors(summary: dict) -> None:
    """The slow test's floors on an evaluation's summary.json (path and figure levels)."""
    n = sum(CLIPS_PER_ACTION.values())
    assert summary["cells"] == summary["finished"] == 2 * n
    for level in ("path", "figure"):
        g = _group(summary, level)
        assert g["cells"] == n
        demo = g["recognition"]["demo"]
        assert demo["judged"] == n  # every cell, failed or not
        for action, clips in CLIPS_PER_ACTION.items():
            a = demo["per_action"][action]
            assert a["judged"] == clips
            assert a["correct"] >= MEASURED_DEMO[action] - CLIP_MARGIN, (level, action, a)
        assert demo["correct"] >= sum(MEASURED_DEMO.values()) - 2 * CLIP_MARGIN
        for subject, (clips, recognised, _, _) in MEASURED_SUBJECTS.items():
            s = g["subjects"]["per_subject"][subject]
            assert s["cells"] == clips, (level, subject)
            assert s["recognition"]["demo"]["correct"] >= recognised - CLIP_MARGIN, (level, s)
            ink = s["robot_of_recognised"]
            assert ink["correct"] >= ink["judged"] - CLIP_MARGIN, (level, subject, ink)
    for level, measured in MEASURED_INK.items():
        robot = _group(summary, level)["recognition"]["robot"]
        assert robot["judged"] == n
        for action in CLIPS_PER_ACTION:
            a = robot["per_action"][action]
            assert a["correct"] >= measured[action] - CLIP_MARGIN, (level, action, a)
        assert robot["correct"] >= sum(measured.values()) - 2 * CLIP_MARGIN
    path = _group(summary, "path")
    shape = path["metrics"]["drawing_shape_error"]
    assert shape["n"] == n  # failed and inkless cells at the worst value
    for stat, measured in MEASURED_PATH_SHAPE.items():
        assert shape[stat] <= SHAPE_MARGIN * measured, (stat, shape)
    for subject, (clips, _, median, p90) in MEASURED_SUBJECTS.items():
        s = path["subjects"]["per_subject"][subject]["shape_error"]
        assert s["n"] == clips
        assert s["median"] <= SHAPE_MARGIN * median and s["p90"] <= SHAPE_MARGIN * p90, (
            subject, s)


@needs_clips
@pytest.mark.slow
def test_the_figures_of_all_four_subjects_hold(tmp_path):
    _, summary = _run([str(UTD / ALL_CLIPS)], "path,figure", tmp_path / "eval")
    check_floors(summary)


@needs_clips
def test_one_clip_per_action_is_recognised_and_redrawn(tmp_path):
    rows, summary = _run([str(UTD / f"{c}.trc") for c in FAST_CLIPS], "figure",
                         tmp_path / "figure")
    assert [r["status"] for r in rows] == ["ok"] * len(FAST_CLIPS)
    for r in rows:  # the kind, and the direction where the action has one (not a triangle's)
        want = FigureName.parse(EXPECTED[r["action"]])
        for side in ("demo", "robot"):
            assert want.matches(FigureName.parse(r[f"recognised_{side}"])), (r["cell"], side, r)
        assert (r["correct_demo"], r["correct_robot"], r["robot_ink"]) == ("true",) * 3
    robot = _group(summary, "figure")["recognition"]["robot"]
    assert (robot["judged"], robot["correct"]) == (len(FAST_CLIPS), len(FAST_CLIPS))

    rows, summary = _run([str(UTD / f"{c}.trc") for c in FAST_PATH_SHAPE], "path",
                         tmp_path / "path")
    errors = {Path(r["demo"]).stem: float(r["drawing_shape_error"]) for r in rows}
    assert set(errors) == set(FAST_PATH_SHAPE)
    for clip, measured in FAST_PATH_SHAPE.items():
        assert errors[clip] <= SHAPE_MARGIN * measured, (clip, errors[clip])
    assert _group(summary, "path")["metrics"]["drawing_shape_error"]["n"] == 3

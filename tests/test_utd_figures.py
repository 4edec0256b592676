"""The README's pipeline-level figures on the shared UTD-MHAD clips, held as floors.

Each test runs `robotlib evaluate`'s own code (`robotlib.evaluate.runner.evaluate`, its
results and `summary.summarise`) on the default pipeline (perspective perception, the nets,
the PyBullet backend, 15 fps, phase 0, the world frame) and checks the summary it writes:

- the slow test: every clip of subjects s1 and s2 (``a*_s[12]_*.trc``, the 55 clips the
  README's figures are on; the folder also holds s3 and s4, which are not part of them), at
  the path and figure levels: recognition per action on both sides, and the path level's
  shape error median and p90, every figure over all the cells (`summary.RULE`);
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

SUBJECTS_README = "a*_s[12]_*.trc"  # the README's figures are over subjects s1 and s2 only
#: The slow test's floors. Measured with `robotlib evaluate --motions
#: '../shared/data/mocap/utd_mhad/a*_s[12]_*.trc' --level path,figure --workers 2` (110 cells,
#: every one ok): per action, clips whose demonstrated figure is recognised (the same at both
#: levels), and whose robot's ink reads as the expected figure, per level.
MEASURED_DEMO = {"a1": 8, "a2": 8, "a3": 7, "a8": 7, "a9": 8, "a10": 8, "a11": 8}
MEASURED_INK = {"path": {"a1": 8, "a2": 8, "a3": 7, "a8": 7, "a9": 8, "a10": 8, "a11": 8},
                "figure": {"a1": 8, "a2": 8, "a3": 7, "a8": 7, "a9": 8, "a10": 8, "a11": 8}}
CLIPS_PER_ACTION = {"a1": 8, "a2": 8, "a3": 8, "a8": 7, "a9": 8, "a10": 8, "a11": 8}
#: The path level's shape error over the 55 cells, the same run (0.0788, 0.1340), rounded;
#: measured with the arm's links colliding and the pen's tip 20 mm beyond the fingertips
#: (0.067, 0.114 before that change).
MEASURED_PATH_SHAPE = {"median": 0.079, "p90": 0.134}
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
    assert summary["cells"] == summary["finished"] == 110
    for level in ("path", "figure"):
        g = _group(summary, level)
        assert g["cells"] == 55
        demo = g["recognition"]["demo"]
        assert demo["judged"] == 55  # every cell, failed or not
        for action, n in CLIPS_PER_ACTION.items():
            a = demo["per_action"][action]
            assert a["judged"] == n
            assert a["correct"] >= MEASURED_DEMO[action] - CLIP_MARGIN, (level, action, a)
        assert demo["correct"] >= sum(MEASURED_DEMO.values()) - 2 * CLIP_MARGIN
    for level, measured in MEASURED_INK.items():
        robot = _group(summary, level)["recognition"]["robot"]
        assert robot["judged"] == 55
        for action in CLIPS_PER_ACTION:
            a = robot["per_action"][action]
            assert a["correct"] >= measured[action] - CLIP_MARGIN, (level, action, a)
        assert robot["correct"] >= sum(measured.values()) - 2 * CLIP_MARGIN
    shape = _group(summary, "path")["metrics"]["drawing_shape_error"]
    assert shape["n"] == 55  # failed and inkless cells at the worst value
    for stat, measured in MEASURED_PATH_SHAPE.items():
        assert shape[stat] <= SHAPE_MARGIN * measured, (stat, shape)


@needs_clips
@pytest.mark.slow
def test_the_readme_figures_on_subjects_s1_and_s2_hold(tmp_path):
    _, summary = _run([str(UTD / SUBJECTS_README)], "path,figure", tmp_path / "eval")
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

"""`robotlib imitate` end to end, against the simulator's ground truth."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from robotlib.cli import main


def run_cli(tmp_path, *args):
    out = tmp_path / "run"
    code = main(["imitate", *args, "--out", str(out)])
    return code, out


def load_metrics(out):
    return json.loads((out / "metrics.json").read_text())


def test_oracle_kinematic_circle(tmp_path):
    code, out = run_cli(tmp_path, "--figure", "circle", "--perception", "oracle",
                        "--inverse", "closed-form", "--backend", "kinematic")
    assert code == 0
    m = load_metrics(out)
    assert m["perception"]["stick_error_deg"]["overall"]["mean"] == 0.0
    assert m["drawing"]["demo_class"] == m["drawing"]["robot_class"] == "circle"
    assert m["drawing"]["shape_error"] <= 0.15
    assert m["drawing"]["closure"] <= 0.1
    # with exact perception and the exact inverse, only the smoothing and control remain
    assert m["reproduction"]["stick_error_deg"]["overall"]["mean"] < 1.0
    for name in ("drawing.png", "joints.png"):
        assert (out / name).stat().st_size > 10_000


def test_vision_pybullet_circle_with_closed_form(tmp_path):
    """The full perception chain on rendered frames (the nets are tested separately)."""
    code, out = run_cli(tmp_path, "--figure", "circle", "--inverse", "closed-form")
    assert code == 0
    m = load_metrics(out)
    p = m["perception"]["stick_error_deg"]
    assert p["upper"]["mean"] <= 3.0 and p["lower"]["mean"] <= 4.0
    r = m["reproduction"]["stick_error_deg"]
    assert r["upper"]["mean"] <= 6.0 and r["lower"]["mean"] <= 6.0
    assert m["drawing"]["robot_class"] == "circle" and m["drawing"]["shape_error"] <= 0.15
    assert (out / "perception.mcap").is_file()
    assert m["frames"]["with_figure"] >= 0.9 * m["frames"]["demonstration"]


@pytest.mark.parametrize("args, message", [
    (["--motion", "no/such/file.trc"], "no such file"),
    (["--motion", "clip.xyz"], "unknown motion file type"),
    (["--figure", "circle", "--markers", "right_wrist=RWRI"], "--markers"),
    (["--figure", "circle", "--seed", "-3"], "seed"),
    (["--figure", "circle", "--noise", "nan"], "--noise"),
    (["--figure", "circle", "--fps", "0"], "--fps: a frame rate is 1..240 frames per second"),
    (["--figure", "circle", "--fps", "-15"], "--fps: a frame rate is 1..240 frames per second"),
    (["--figure", "circle", "--fps", "nan"], "--fps: a frame rate is 1..240 frames per second"),
    (["--figure", "circle", "--phase", "0.5"], "--phase applies to a --motion recording"),
    (["--motion", "no/such/file.trc", "--phase", "1"], "--phase is a fraction of a frame"),
    (["--motion", "no/such/file.trc", "--phase", "nan"], "--phase is a fraction of a frame"),
    (["--figure", "circle", "--motion-frame", "world"],
     "--motion-frame applies to a --motion recording"),
    (["--figure", "circle", "--fps", "inf"], "--fps: a frame rate is 1..240 frames per second"),
    (["--figure", "circle", "--fps", "fast"], "--fps: a frame rate is a number"),
    # figure programs and composed recordings (tests/test_figure_program.py)
    (["--figure", "circle*0"], "repeats a figure"),
    (["--figure", "circle,,hline"], "empty item"),
    (["--figure", "circle,squiggle"], "unknown figure 'squiggle'"),
    (["--motion", "no/such/first.trc", "--motion", "no/such/second.trc"], "first.trc"),
    (["--figure", "circle", "--motion", "x.trc"], "not allowed with"),
    (["--motion", "x.trc", "--no-rest-between"], "--no-rest-between applies to a --figure"),
])
def test_bad_input_is_one_line_exit_2(tmp_path, args, message):
    proc = subprocess.run([sys.executable, "-m", "robotlib.cli", "imitate", *args,
                           "--out", str(tmp_path / "o")], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in proc.stderr


def test_the_camera_rate_is_chosen_with_fps(tmp_path):
    """--fps sets the rate the robot's camera watches at: the same scripted figure in twice
    the frames at 30 fps, the rate recorded; without it, the scene's rate (15 for a script)."""
    fast = ("--figure", "hline", "--perception", "oracle", "--inverse", "closed-form",
            "--backend", "kinematic", "--no-log")
    frames = {}
    for fps in (None, "30"):
        code, out = run_cli(tmp_path / str(fps), *fast, *(("--fps", fps) if fps else ()))
        assert code == 0
        m = load_metrics(out)
        frames[fps] = m["frames"]["demonstration"]
        assert m["config"]["fps"] == (15.0 if fps is None else 30.0)
        assert m["drawing"]["demo_class"] == m["drawing"]["robot_class"] == "hline"
    assert abs(frames["30"] - 2 * frames[None]) <= 1


def test_the_config_takes_the_scene_rate_unless_given():
    from robotlib.backends.scene import default_scene
    from robotlib.common.errors import BadInput
    from robotlib.pipeline.config import ImitationConfig

    assert ImitationConfig(figure="circle").camera_fps == default_scene().camera_fps == 15.0
    rec = ImitationConfig(figure=None, motion_path=Path("clip.trc"))
    assert rec.camera_fps == default_scene(recording=True).camera_fps
    assert ImitationConfig(figure="circle", fps=30.0).camera_fps == 30.0
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(BadInput, match="--fps"):
            ImitationConfig(figure="circle", fps=bad)
    # a replay reads the rate its log was recorded at
    assert ImitationConfig.from_json(ImitationConfig(figure="circle", fps=30.0).to_json(),
                                     "log").camera_fps == 30.0


def test_the_config_takes_a_recordings_sampling_phase():
    from robotlib.common.errors import BadInput
    from robotlib.pipeline.config import ImitationConfig

    rec = ImitationConfig(figure=None, motion_path=Path("clip.trc"), phase=0.25)
    assert ImitationConfig.from_json(rec.to_json(), "log").phase == 0.25  # a replay keeps it
    assert ImitationConfig(figure=None, motion_path=Path("clip.trc")).phase == 0.0
    for bad in (-0.1, 1.0, float("nan"), float("inf"), True, "0.5"):
        with pytest.raises(BadInput, match="--phase is a fraction of a frame"):
            ImitationConfig(figure=None, motion_path=Path("clip.trc"), phase=bad)
    with pytest.raises(BadInput, match="--phase applies to a --motion recording"):
        ImitationConfig(figure="circle", phase=0.5)


def test_out_must_be_a_folder(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["imitate", "--figure", "hline", "--perception", "oracle", "--inverse",
                 "closed-form", "--backend", "kinematic", "--out", str(f)]) == 2
    assert f.read_text() == "x"  # nothing lost


@pytest.mark.slow
@pytest.mark.parametrize("figure", ["hline", "vline", "circle"])
def test_default_figures_acceptance(tmp_path, figure):
    """Issue 4's bar, on the default robot with the nets, perspective perception, PyBullet."""
    code, out = run_cli(tmp_path, "--figure", figure)
    assert code == 0
    m = load_metrics(out)
    d = m["drawing"]
    assert d["robot_class"] == d["demo_class"] == figure
    assert d["shape_error"] <= 0.15
    if figure == "circle":
        assert d["closure"] <= 0.1
    r = m["reproduction"]["stick_error_deg"]
    assert r["upper"]["mean"] <= 6.0 and r["lower"]["mean"] <= 6.0
    assert m["inverse"]["joint_error_deg"]["rms"] <= 1.0

"""`robotlib imitate --motion` on recorded human motion: TRC (real clips), C3D and BVH."""

import json
from pathlib import Path

import numpy as np
import pytest
from c3d_files import write_with_library
from golden import assert_matches

from robotlib.cli import main
from robotlib.evaluate.labels import known_label, utd_action
from robotlib.gesture import FigureName
from robotlib.motion import read_trc
from robotlib.pipeline.drawing import FORWARD_MODEL

UTD = Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap" / "utd_mhad"
CLIPS = sorted(UTD.glob("*.trc")) if UTD.is_dir() else []


def imitate(tmp_path, name, *args):
    out = tmp_path / name
    assert main(["imitate", *args, "--out", str(out)]) == 0
    return json.loads((out / "metrics.json").read_text())


def test_a_recording_is_sampled_at_its_phase(tmp_path):
    """Half a frame later, each frame of the demonstration lies half way between two of the
    frames at phase 0 (the recorded posture: the body frame)."""
    from robotlib.pipeline.config import ImitationConfig
    from robotlib.pipeline.demonstration import demonstration
    from vision.stick_figure import angle_between_deg, stick_directions

    bvh = tmp_path / "loop.bvh"
    write_arm_bvh(bvh)
    a, b = (stick_directions(d.true_stick[d.performed])[:, 0] for d in (
        demonstration(ImitationConfig(figure=None, motion_path=bvh, phase=p, motion_frame="body"))
        for p in (0, 0.5)))
    n = len(b) - 1
    assert len(a) - 1 <= n + 1  # at most the last frame is lost
    step = angle_between_deg(a[:n], a[1:n + 1])
    assert np.all(step > 1.0)  # the loop moves: the phase shows
    np.testing.assert_allclose(angle_between_deg(b[:n], a[:n]), step / 2, atol=0.02 * step.max())
    np.testing.assert_allclose(angle_between_deg(b[:n], a[1:n + 1]), step / 2,
                               atol=0.02 * step.max())


def comparable(m):
    return {k: v for k, v in m.items() if k not in ("timing", "log", "config")}


def write_arm_bvh(path: Path, n_frames: int = 90, fps: float = 30.0, rest_frames: int = 0
                  ) -> None:
    """A small skeleton (cm, Y up, facing +Z) whose right arm loops in front of the body (the
    hand draws a loop as seen from behind); with ``rest_frames``, the arm first hangs and
    rises to the loop in that many frames, and falls back to hanging after it."""
    t = np.arange(n_frames) / n_frames * 2 * np.pi
    loop = [(25.0 * np.sin(a), 35.0 + 30.0 * np.cos(a)) for a in t]  # (down/up, forward)
    hang = (85.0, 35.0)
    ease = [3 * s**2 - 2 * s**3 for s in np.linspace(0.0, 1.0, rest_frames)]
    rise = [(hang[0] + e * (loop[0][0] - hang[0]), hang[1] + e * (loop[0][1] - hang[1]))
            for e in ease]
    poses = [hang] * rest_frames + rise + loop + rise[::-1] + [hang] * rest_frames
    n_frames = len(poses)
    rows = []
    for arm_z, arm_y in poses:
        rows.append([0, 100, 0, 0, 0, 0,  # hips: position, rotation
                     0, 0, 0,  # spine
                     arm_z, 0, arm_y,  # right arm (Z X Y)
                     0, 0, 35.0,  # right forearm bends forward
                     0, 0, 0,  # right hand
                     0, 0, 0])  # left arm
    joint = "CHANNELS 3 Zrotation Xrotation Yrotation"
    text = f"""HIERARCHY
ROOT Hips
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {{
    OFFSET 0 50 0
    {joint}
    JOINT RightArm
    {{
      OFFSET -18 0 0
      {joint}
      JOINT RightForeArm
      {{
        OFFSET -30 0 0
        {joint}
        JOINT RightHand
        {{
          OFFSET -27 0 0
          {joint}
          End Site
          {{
            OFFSET -6 0 0
          }}
        }}
      }}
    }}
    JOINT LeftArm
    {{
      OFFSET 18 0 0
      {joint}
      End Site
      {{
        OFFSET 30 0 0
      }}
    }}
  }}
}}
MOTION
Frames: {n_frames}
Frame Time: {1 / fps:.6f}
""" + "\n".join(" ".join(f"{v:.4f}" for v in r) for r in rows) + "\n"
    path.write_text(text)


def test_bvh_clip_end_to_end(tmp_path):
    bvh = tmp_path / "loop.bvh"
    write_arm_bvh(bvh)
    m = imitate(tmp_path, "bvh", "--motion", str(bvh), "--perception", "oracle", "--inverse",
                "closed-form", "--backend", "kinematic", "--level", "joints")
    assert m["frames"]["demonstration"] == 45  # 3 s at 15 fps
    # the loop is within the Nao's reach: at the joints level the posture is copied closely
    assert m["drawing"]["level"] == "joints" and m["drawing"]["drawn_from"] == "joints"
    assert m["reproduction"]["stick_error_deg"]["overall"]["mean"] < 2.0
    assert m["drawing"]["reference"].startswith("the drawing part read from the true hand path")


@pytest.mark.xfail(strict=True, reason="known weakness: a loop drawn with the arm out, on the "
                   "sphere about the shoulder, is explained by the reach model as approach and "
                   "retreat; only a 3-frame line is left as the drawing part")
def test_a_recording_is_imitated_at_the_figure_level_by_default(tmp_path):
    """The loop, from rest and back, at the default level of a recording: read as a closed
    figure and drawn on the scene's board from its clean figure (the forward model: the
    kinematic backend)."""
    bvh = tmp_path / "loop.bvh"
    write_arm_bvh(bvh, rest_frames=20)
    m = imitate(tmp_path, "bvh", "--motion", str(bvh), "--perception", "oracle", "--inverse",
                "closed-form", "--backend", "kinematic")
    d = m["drawing"]
    assert d["level"] == "figure"
    assert d["demo_figure"]["kind"] == "circle"  # the hand's loop is an ellipse (write_arm_bvh)
    assert d["drawn_from"] == "figure"
    assert d["robot_figure"]["kind"] == d["demo_figure"]["kind"]
    assert d["robot_figure"]["direction"] == d["demo_figure"]["direction"]
    assert d["source"] == FORWARD_MODEL
    assert d["shape_error"] < 0.3


@pytest.mark.skipif(not CLIPS, reason=f"UTD-MHAD clips not found at {UTD}")
def test_c3d_of_a_real_clip_gives_the_trc_metrics(tmp_path):
    trc = UTD / "a9_s1_t1.trc"
    pts = read_trc(trc)
    c3d = tmp_path / "a9.c3d"
    write_with_library(c3d, pts.names, pts.points_m, pts.rate_hz, fmt="float")
    args = ("--perception", "oracle", "--inverse", "closed-form", "--backend", "kinematic")
    a = imitate(tmp_path, "trc", "--motion", str(trc), *args)
    b = imitate(tmp_path, "c3d", "--motion", str(c3d), *args)
    # C3D stores float32: the same clip, to float precision
    assert a["frames"] == b["frames"]
    assert a["drawing"]["demo_class"] == b["drawing"]["demo_class"]
    assert b["drawing"]["shape_error"] == pytest.approx(a["drawing"]["shape_error"], abs=1e-4)


@pytest.mark.skipif(not CLIPS, reason=f"UTD-MHAD clips not found at {UTD}")
def test_a_swipe_in_the_world_frame_is_the_line_its_hand_drew(tmp_path):
    """a1_s1_t3 (swipe left): in the world frame the puppet's hand follows the recorded one,
    and the line is read as left (in the body frame the torso's turn tilts it; read at the
    depth of the part found it reads as a line too). The frame is recorded in the
    configuration, so a replay renders the same puppet."""
    clip = str(UTD / "a1_s1_t3.trc")
    args = ("--perception", "oracle", "--inverse", "closed-form", "--backend", "kinematic")
    body = imitate(tmp_path, "body", "--motion", clip, *args, "--motion-frame", "body")
    world = imitate(tmp_path, "world", "--motion", clip, *args)  # the figure level's default
    assert body["config"]["motion_frame"] == "body"
    assert world["config"]["motion_frame"] == "world"
    assert body["drawing"]["demo_figure"]["kind"] == "line"
    assert world["drawing"]["demo_figure"]["kind"] == "line"
    assert world["drawing"]["demo_figure"]["direction"] == "left"
    assert world["drawing"]["robot_figure"]["direction"] == "left"
    log = tmp_path / "world.mcap"
    assert main(["record", "--motion", clip, "--out", str(log)]) == 0
    assert main(["replay", str(log), *args, "--out", str(tmp_path / "again")]) == 0
    again = json.loads((tmp_path / "again" / "metrics.json").read_text())
    assert again["config"]["motion_frame"] == "world"
    assert_matches(again["drawing"]["demo_figure"], world["drawing"]["demo_figure"])


@pytest.mark.skipif(not CLIPS, reason=f"UTD-MHAD clips not found at {UTD}")
def test_the_camera_says_which_marker_it_lost(tmp_path):
    """a1_s1_t3 in the world frame, through the camera: the hand swipes across the chest, the
    upper arm points away from the camera behind the demonstrator, and the elbow marker is
    hidden by the torso's edge beside the shoulder marker. metrics.json names the joint; the
    oracle, which sees no markers, loses none."""
    clip = str(UTD / "a1_s1_t3.trc")
    args = ("--motion", clip, "--motion-frame", "world", "--inverse", "closed-form",
            "--backend", "kinematic")
    m = imitate(tmp_path, "camera", *args)
    status, unseen = m["frames"]["status"], m["frames"]["markers_unseen"]
    assert unseen["elbow"] >= 1 and unseen["shoulder"] == 0
    assert sum(unseen.values()) >= status.get("missing", 0) + status.get("ambiguous", 0)
    oracle = imitate(tmp_path, "oracle", *args, "--perception", "oracle")
    assert oracle["frames"]["markers_unseen"] == {"shoulder": 0, "elbow": 0, "wrist": 0}


#: Clips the pipeline gets wrong at their defaults, as measured on all 111 clips of s1 to s4
#: (`robotlib evaluate --motions '../shared/data/mocap/utd_mhad/*.trc' --level path,figure
#: --workers 2`, the figure level's cells; README, per subject): two waves read as `other`, and
#: two clips whose perceived arm is off by more than this test's 5 deg bound, though their
#: figures are read right.
MISREAD = {
    "a3_s1_t3": "a wave read as other",
    "a3_s3_t2": "a wave read as other",
    "a1_s4_t4": "perception error 6.2 deg mean, over the 5 deg bound",
    "a8_s4_t4": "perception error 7.0 deg mean (the wrist hidden four frames), over the bound",
}


@pytest.mark.slow
@pytest.mark.skipif(not CLIPS, reason=f"UTD-MHAD clips not found at {UTD}")
@pytest.mark.parametrize("clip", [pytest.param(c, marks=pytest.mark.xfail(
    strict=True, reason=MISREAD[c.stem])) if c.stem in MISREAD else c for c in CLIPS],
    ids=[c.stem for c in CLIPS])
def test_every_utd_clip_runs_end_to_end(tmp_path, clip):
    """Every clip at its defaults (the figure level): its demonstration is read as its
    action's figure, and the robot's ink as that figure too."""
    m = imitate(tmp_path, clip.stem, "--motion", str(clip))
    assert m["config"]["inverse_workspace"] == "wide"
    assert m["frames"]["with_figure"] >= 0.5 * m["frames"]["demonstration"]
    status, unseen = m["frames"]["status"], m["frames"]["markers_unseen"]
    # every frame without a figure for want of a marker names the joint it lost
    assert sum(unseen.values()) >= status.get("missing", 0) + status.get("ambiguous", 0)
    assert m["perception"]["stick_error_deg"]["overall"]["mean"] < 5.0
    expected = known_label(utd_action(clip) or "").figure
    assert expected is not None
    for side in ("demo", "robot"):
        got = m["drawing"][f"{side}_figure"]
        assert got is not None, side
        assert expected.matches(FigureName(got["kind"], got.get("direction"))), (side, got)

"""The world frame of a recorded arm: the hand kept where it went, on the puppet's fixed arm."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.gesture import read_gesture
from robotlib.motion import PointTrajectories, arm_motion_from_points, load_motion
from robotlib.motion.world_frame import reach_elbow, stance_axes, turn_from
from robotlib.pipeline.config import ImitationConfig

L1, L2 = 0.30, 0.27
NAMES = ("RightShoulder", "RightElbow", "RightWrist", "LeftShoulder", "HipCenter")
UTD = Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap" / "utd_mhad"
needs_data = pytest.mark.skipif(not UTD.is_dir(), reason=f"reference clips not found in {UTD}")


def _yaw(deg: float) -> np.ndarray:
    a = np.radians(deg)
    return np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0, 0, 1.0]])


def swipe(n: int = 41, yaw_deg: float = 25.0, rise_m: float = 0.05, walk_m: float = 0.0,
          wander_m: float = 0.0, seed: int = 0) -> PointTrajectories:
    """A performer (world: x forward, y left, z up) whose hand swipes level from right to left
    while the torso yaws with it by +-``yaw_deg`` and the right shoulder rises by ``rise_m``;
    the sensor's elbow wanders by ``wander_m`` (uniform per axis); the body travels ``walk_m``
    forward."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, n)
    pts = np.zeros((n, len(NAMES), 3))
    for i, t in enumerate(s):
        r = _yaw(yaw_deg * (2 * t - 1))
        base = np.array([walk_m * t, 0.0, 0.0])
        rs = base + r @ [0.0, -0.18, 0.0] + [0, 0, rise_m * t]
        ls = base + r @ [0.0, 0.18, 0.0]
        pelvis = base + np.array([0.0, 0.0, -0.5])
        wrist = base + np.array([0.40, -0.35 + 0.60 * t, 0.05])  # level, right to left
        mid = 0.5 * (rs + wrist) + [0.0, -0.05, -0.12]  # an elbow below and outside the line
        elbow = mid + rng.uniform(-wander_m, wander_m, 3)
        pts[i] = [rs, elbow, wrist, ls, pelvis]
    return PointTrajectories(s * 2.0, NAMES, pts, 20.0, "swipe")


def _hand(m) -> np.ndarray:
    return L1 * m.upper + L2 * m.lower


def test_reach_elbow_puts_the_segments_at_their_lengths_on_the_hint_side():
    rng = np.random.default_rng(1)
    wrist = rng.normal(size=(50, 3))
    wrist *= rng.uniform(0.05, 0.55, (50, 1)) / np.linalg.norm(wrist, axis=1, keepdims=True)
    hint = rng.normal(size=(50, 3))
    elbow, reached = reach_elbow(wrist, hint, (L1, L2))
    np.testing.assert_allclose(reached, wrist, atol=1e-12)  # all within reach
    np.testing.assert_allclose(np.linalg.norm(elbow, axis=1), L1, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(wrist - elbow, axis=1), L2, atol=1e-9)
    axis = wrist / np.linalg.norm(wrist, axis=1, keepdims=True)
    off = lambda v: v - np.sum(v * axis, axis=1, keepdims=True) * axis  # noqa: E731
    assert np.all(np.sum(off(elbow) * off(hint), axis=1) > 0), "elbow on the hint's side"


def test_reach_elbow_moves_an_unreachable_wrist_to_full_reach_and_survives_a_straight_hint():
    wrist = np.array([[0.0, -1.0, 0.0], [0.0, -0.01, 0.0], [0.0, -0.4, 0.0]])
    elbow, reached = reach_elbow(wrist, wrist.copy(), (L1, L2))  # the hint on the line
    np.testing.assert_allclose(reached[0], [0.0, -(L1 + L2), 0.0], atol=1e-12)
    np.testing.assert_allclose(elbow[0], [0.0, -L1, 0.0], atol=1e-9)  # straight arm
    assert np.linalg.norm(reached[1]) == pytest.approx(L1 - L2)  # nearer than |L1 - L2|
    np.testing.assert_allclose(elbow[1], [0.0, -L1, 0.0], atol=1e-9)  # folded back
    assert elbow[2, 2] < -0.1, "with the hint on the line, the elbow falls below it"


def test_the_world_frame_keeps_a_level_swipe_level_where_the_body_frame_tilts_it():
    traj = swipe()
    world = arm_motion_from_points(traj, fps=10.0, frame="world", segments_m=(L1, L2))
    body = arm_motion_from_points(traj, fps=10.0, frame="body")
    hw, hb = _hand(world), _hand(body)
    assert np.ptp(hw[:, 2]) < 1e-3, "the hand's height does not change in the world"
    assert np.ptp(hb[:, 2]) > 0.01, "relative to the rising shoulder, in the torso, it does"
    np.testing.assert_allclose(np.linalg.norm(world.upper, axis=1), 1.0, atol=1e-12)
    # the hand goes to the performer's left in the world, along a straight line
    assert hw[-1, 1] - hw[0, 1] > 0.4
    assert np.ptp(hw[:, 0]) < 1e-3
    # the torso turning with the hand shrinks its sideways travel (in reaches) in the body frame
    travel = lambda h: (h[-1, 1] - h[0, 1]) / np.max(np.linalg.norm(h, axis=1))  # noqa: E731
    assert travel(hb) < 0.8 * travel(hw)
    # the farthest reach of the recorded wrist is the puppet's full reach
    assert np.max(np.linalg.norm(hw, axis=1)) == pytest.approx(L1 + L2, abs=1e-6)


def test_the_world_frame_follows_the_wrist_not_the_wandering_elbow():
    steady = arm_motion_from_points(swipe(), fps=10.0, frame="world", segments_m=(L1, L2))
    wander = arm_motion_from_points(swipe(wander_m=0.05), fps=10.0, frame="world",
                                    segments_m=(L1, L2))
    np.testing.assert_allclose(_hand(wander), _hand(steady), atol=1e-9)
    assert np.max(np.abs(wander.upper - steady.upper)) > 0.01, "the elbow did move"
    body_steady = arm_motion_from_points(swipe(), fps=10.0)
    body_wander = arm_motion_from_points(swipe(wander_m=0.05), fps=10.0)
    assert np.max(np.abs(_hand(body_wander) - _hand(body_steady))) > 0.01


def test_the_world_frame_keeps_missing_samples_missing():
    traj = swipe()
    pts = traj.points_m.copy()
    pts[7, 2] = np.nan  # one wrist sample lost: resampling fills the short gap
    m = arm_motion_from_points(PointTrajectories(traj.times_s, NAMES, pts, 20.0, "gap"),
                               fps=20.0, frame="world", segments_m=(L1, L2))
    assert m.gap_filled[7] and np.all(np.isfinite(m.upper))


def test_stance_is_the_mean_orientation_and_turns_are_measured_from_it():
    axes = np.stack([_yaw(a).T for a in (-20.0, 0.0, 20.0)])
    np.testing.assert_allclose(stance_axes(axes), np.eye(3), atol=1e-12)
    np.testing.assert_allclose(turn_from(axes, np.eye(3)), [20.0, 0.0, 20.0], atol=1e-9)
    with pytest.raises(BadInput, match="no sample"):
        stance_axes(np.full((3, 3, 3), np.nan))


@pytest.mark.parametrize("kwargs, match", [
    ({"yaw_deg": 80.0}, "turns by 80 deg"),
    ({"walk_m": 2.0}, "walks"),
])
def test_a_performer_who_turns_or_walks_has_no_world_frame(kwargs, match):
    traj = swipe(**kwargs)
    with pytest.raises(BadInput, match=match):
        arm_motion_from_points(traj, frame="world", segments_m=(L1, L2))
    arm_motion_from_points(traj, frame="body")  # the body frame still reads it


@pytest.mark.parametrize("kwargs, match", [
    ({"frame": "camera"}, "unknown motion frame 'camera'"),
    ({"frame": "world", "segments_m": (0.3, 0.0)}, "segment lengths"),
    ({"frame": "world", "segments_m": (np.nan, 0.27)}, "segment lengths"),
])
def test_bad_frame_options_are_refused(kwargs, match):
    with pytest.raises(BadInput, match=match):
        arm_motion_from_points(swipe(), **kwargs)


def test_the_world_frame_needs_the_wrist_to_move_away_from_the_shoulder():
    traj = swipe()
    pts = traj.points_m.copy()
    pts[:, 2] = pts[:, 0].mean(axis=0)  # the wrist at the mean shoulder throughout
    with pytest.raises(BadInput, match="never leaves the shoulder"):
        arm_motion_from_points(PointTrajectories(traj.times_s, NAMES, pts, 20.0, "still"),
                               frame="world", segments_m=(L1, L2))


def test_the_configuration_takes_the_frame_of_a_recording(tmp_path):
    clip = tmp_path / "clip.trc"
    clip.write_text("")
    base = {"figure": None, "motion_path": clip}
    # a drawing is read where the hand went; the joints level copies the posture
    assert ImitationConfig(**base).motion_frame == "world"
    assert ImitationConfig(**base, level="path").motion_frame == "world"
    assert ImitationConfig(**base, level="joints").motion_frame == "body"
    assert ImitationConfig(**base, motion_frame="body").motion_frame == "body"
    assert ImitationConfig(**base, level="joints", motion_frame="world").motion_frame == "world"
    assert ImitationConfig().motion_frame == "body"  # a scripted figure
    assert ImitationConfig(level="figure").motion_frame == "body"
    with pytest.raises(BadInput, match="applies to a --motion recording"):
        ImitationConfig(motion_frame="world")
    with pytest.raises(BadInput, match="unknown motion frame"):
        ImitationConfig(**base, motion_frame="torso")
    # a log written before the world frame existed was made in the body frame
    recorded = json.loads(ImitationConfig(**base, motion_frame="world").to_json())
    assert ImitationConfig.from_json(json.dumps(recorded), "new.mcap").motion_frame == "world"
    old = {k: v for k, v in recorded.items() if k != "motion_frame"}
    assert ImitationConfig.from_json(json.dumps(old), "old.mcap").motion_frame == "body"


@needs_data
def test_a_swipe_whose_torso_turns_reads_left_in_the_world_and_drops_in_the_body():
    """a1_s1_t3 (swipe left): the torso yaws with the hand and the shoulder rises, so relative
    to the shoulder, in the torso's frame, the level swipe drops by over 20 deg (21 deg since a
    stroke is searched at the depth of the part found, just inside the `left` sector; 25 deg
    and `down-left` before)."""
    clip = UTD / "a1_s1_t3.trc"
    world = read_gesture(_hand(load_motion(clip, frame="world", segments_m=(L1, L2))),
                         in_air=True).figure
    body = read_gesture(_hand(load_motion(clip)), in_air=True).figure
    assert (world.kind, world.direction) == ("line", "left")
    assert body.kind == "line"
    # the stroke's drop below the level, as drawn (to the left): 4 deg and 21 deg measured
    drop = [np.degrees(np.arctan2(-d[1], -d[0])) for d in
            (np.asarray(f.strokes[0])[-1] - np.asarray(f.strokes[0])[0] for f in (world, body))]
    assert abs(drop[0]) < 10 and drop[1] > 20

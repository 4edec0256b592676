"""Fuzzy-imitation scenes: the imitator's own camera sees the actor's marked limb, the other
leg's identically coloured markers stay hidden, and the joint correspondence is as documented."""

from __future__ import annotations

import numpy as np
import pytest
from blob_oracle import blobs

from robotlib.backends.stage import Stage
from robotlib.common.errors import BadInput
from robotlib.fuzzy.experiment import motion_speed_rad_s, smooth_random_motion
from robotlib.fuzzy.perception import MODES, Perceiver, blob_features, truth_frame, truth_table
from robotlib.fuzzy.scenes import make_scene
from vision.colour_table import DEFAULT_CLASSES


@pytest.mark.parametrize("actor,imitator", [("ers210", "ers7"), ("nao", "ers210")])
def test_imitator_camera_sees_the_marked_limb_across_the_motion(actor, imitator):
    scene = make_scene(actor, imitator)
    with Stage(scene) as stage:
        cam = stage.imitator.description.cameras["head"]
        rng = np.random.default_rng(11)
        motion = smooth_random_motion(scene.moving_limits_rad, 400, 1 / cam.fps, rng,
                                      motion_speed_rad_s(stage))[::20]
        markers = stage.actor.description.markers
        seen = np.zeros((len(motion), len(markers)), dtype=int)
        for k, q in enumerate(motion):
            stage.pose_actor(q)
            view = stage.look()
            assert view.rgb.shape == (cam.height_px, cam.width_px, 3)
            seen[k] = [(view.marker_index == i).sum() for i in range(len(markers))]
    marked = [i for i, m in enumerate(markers) if m.arm == scene.actor_arm]
    other = [i for i, m in enumerate(markers) if m.arm != scene.actor_arm]
    # the wrist and elbow markers (which carry the motion) are seen in nearly every frame
    for i in marked:
        if markers[i].role in ("elbow", "wrist"):
            assert np.mean(seen[:, i] >= 3) >= 0.9, (markers[i].role, seen[:, i])
    assert np.mean(seen[:, marked] >= 3) > 0.8
    assert np.all(seen[:, other] == 0)  # the other leg is folded away behind the body


def test_correspondence_and_ranges():
    s = make_scene("nao", "ers7")
    assert s.actor_joints == ("LShoulderPitch", "LShoulderRoll", "LElbowRoll")
    assert s.imitator_joints == ("LFr:rotor", "LFr:elvtr", "LFr:knee")
    assert s.reversed_ == (True, False, True)
    assert s.fixed_rad == {"LElbowYaw": 0.0} and s.free_rad == {}
    np.testing.assert_allclose(np.degrees(s.actor_limits_rad), [[-120, 120], [0, 95], [-90, 0]])
    np.testing.assert_allclose(np.degrees(s.imitator_limits_rad),
                               [[-115, 130], [-10, 88], [-25, 122]])
    free = make_scene("nao", "ers7", nao_elbow_yaw="free")
    assert free.moving_joints == (*s.actor_joints, "LElbowYaw") and not free.fixed_rad
    a = make_scene("ers7", "ers210")
    assert a.reversed_ == (False, False, False) and a.labels == ("J1", "J2", "J3")


@pytest.mark.parametrize("args", [("dog", "ers7"), ("ers7", "nao"), ("ers7", "ers7", "loose"),
                                  ("ers210", "ers7", "free")])
def test_bad_scene_requests_are_refused(args):
    with pytest.raises(BadInput):
        make_scene(*args)


def test_random_motion_stays_in_range_under_the_speed_limit_and_is_seeded():
    lim = np.radians([[-117.0, 117.0], [-11.0, 89.0], [-27.0, 147.0]])
    speed = np.array([4.0, 4.0, 2.0])
    dt = 0.04
    q = smooth_random_motion(lim, 400, dt, np.random.default_rng(5), speed)
    assert q.shape == (400, 3)
    assert np.all(q >= lim[:, 0]) and np.all(q <= lim[:, 1])
    assert np.all(np.abs(np.diff(q, axis=0)) / dt <= speed * 1.001)
    span = (q.max(axis=0) - q.min(axis=0)) / np.diff(lim, axis=1)[:, 0]
    assert np.all(span > 0.7)  # it visits most of each range
    np.testing.assert_array_equal(q, smooth_random_motion(lim, 400, dt,
                                                          np.random.default_rng(5), speed))
    assert not np.allclose(q, smooth_random_motion(lim, 400, dt, np.random.default_rng(6), speed))
    with pytest.raises(BadInput):
        smooth_random_motion(lim, 400, dt, np.random.default_rng(5), np.zeros(3))


def test_a_free_elbow_yaw_turns_only_the_nao_forearm():
    from robotlib.fuzzy.experiment import free_joint_effect_deg

    rng = np.random.default_rng(2)
    for yaw, lower_moves in (("fixed", False), ("free", True)):
        scene = make_scene("nao", "ers210", nao_elbow_yaw=yaw)
        lim = scene.moving_limits_rad
        q = rng.uniform(lim[:, 0], lim[:, 1], (50, len(lim)))
        with Stage(scene) as stage:
            effect = free_joint_effect_deg(stage, q)
        assert effect["upper"] == pytest.approx(0.0, abs=1e-6)
        assert (effect["lower"] > 10.0) == lower_moves, effect


@pytest.mark.parametrize("mode", MODES)
def test_perception_runs_the_vision_chain_with_the_opencv_oracles_answer(mode):
    """The fuzzy perception's features come from the product's vision chain (MarkerFinder);
    on the same frames, OpenCV's components of the class image (tests/blob_oracle.py) give the
    same blobs, so the same features."""
    scene = make_scene("ers210", "ers7")
    with Stage(scene) as stage:
        cam = stage.imitator.description.cameras[scene.camera]
        motion = smooth_random_motion(scene.moving_limits_rad, 120, 1 / cam.fps,
                                      np.random.default_rng(5), motion_speed_rad_s(stage))
        views = []
        for q in motion[::15]:
            stage.pose_actor(q)
            views.append(stage.look())
    colours = [m.colour for m in stage.actor.description.markers
               if m.arm == scene.actor_arm]
    p = Perceiver(colours, mode, np.random.default_rng(2)).fit(views, seed=1)
    table = p.table if p.table is not None else truth_table(DEFAULT_CLASSES)
    present = 0.0
    for view in views:
        frame = p.frame(view)
        assert p.finder is not None
        ours = blob_features(p.finder.find(frame, full=True).blobs, p.colour_index,
                             frame.width_px, frame.height_px)
        oracle = blob_features(blobs(table.classify(frame), p.colour_index), p.colour_index,
                               frame.width_px, frame.height_px)
        np.testing.assert_allclose(ours, oracle, rtol=0, atol=1e-9, equal_nan=True)
        present += ours[0::6].sum()
    assert present >= 2 * len(views)  # most markers are seen: the comparison is not empty


def test_the_truth_frame_reads_back_to_its_classes():
    rng = np.random.default_rng(0)
    classes = rng.integers(0, len(DEFAULT_CLASSES), (24, 32)).astype(np.uint8)
    table = truth_table(DEFAULT_CLASSES)
    np.testing.assert_array_equal(table.classify(truth_frame(classes)), classes)
    with pytest.raises(BadInput):
        truth_frame(np.full((4, 4), len(DEFAULT_CLASSES), dtype=np.uint8))
    with pytest.raises(BadInput):
        Perceiver(["green", "blue", "yellow"], "oracle", rng)  # blue marks no joint
    with pytest.raises(BadInput):
        Perceiver(["green", "red", "yellow"], "perspective", rng)  # not a fuzzy variant

"""Role resolution, the --markers spec, the body frame and direction resampling."""

from __future__ import annotations

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.motion import (
    ArmMotion,
    body_axes,
    parse_role_spec,
    resample_directions,
    resolve_roles,
)
from vision.stick_figure import angle_between_deg

KINECT = ("Head", "ShoulderCenter", "HipCenter", "LeftShoulder", "RightShoulder", "RightElbow",
          "RightWrist", "RightHand")
BVH = ("Hips", "Spine", "RightShoulder", "RightArm", "RightForeArm", "RightHand", "LeftShoulder",
       "LeftArm", "LeftUpLeg", "RightUpLeg")


def test_default_roles_for_kinect_and_bvh_skeletons():
    k = resolve_roles(KINECT)
    assert (k.right_shoulder, k.right_wrist, k.pelvis) == (
        ("RightShoulder",), ("RightWrist",), ("HipCenter",))
    b = resolve_roles(BVH)  # BVH RightShoulder is the clavicle: RightArm is the shoulder
    assert (b.right_shoulder, b.right_elbow, b.right_wrist, b.left_shoulder) == (
        ("RightArm",), ("RightForeArm",), ("RightHand",), ("LeftArm",))
    assert b.pelvis == ("Hips",)


def test_explicit_names_case_prefix_and_means():
    names = ("sub:RSHO", "sub:RELB", "sub:RWRA", "sub:RWRB", "sub:LSHO", "sub:LASI", "sub:RASI")
    r = resolve_roles(names, "right_wrist=rwra+rwrb , pelvis=LASI+RASI")
    assert r.right_wrist == ("sub:RWRA", "sub:RWRB")
    assert r.right_shoulder == ("sub:RSHO",)
    assert r.pelvis == ("sub:LASI", "sub:RASI")
    assert resolve_roles(names).right_wrist == ("sub:RWRA", "sub:RWRB")  # a default too


@pytest.mark.parametrize(
    "spec, message",
    [
        ("right_wrist", "is not ROLE=NAME"),
        ("=RWRI", "is not ROLE=NAME"),
        ("wrist=RWRI", "unknown role 'wrist'"),
        ("right_wrist=A,right_wrist=B", "given twice"),
        (" , ", "empty marker spec"),
    ],
)
def test_bad_role_specs(spec, message):
    with pytest.raises(BadInput, match=message):
        parse_role_spec(spec)


def test_missing_roles_name_the_role_and_the_available_names():
    with pytest.raises(BadInput, match=r"cannot find the pelvis .* available: A, B"):
        resolve_roles(("A", "B"), {"right_shoulder": "A", "right_elbow": "A",
                                   "right_wrist": "B", "left_shoulder": "B"})
    with pytest.raises(BadInput, match=r"no point named 'Nose' for role right_elbow"):
        resolve_roles(KINECT, {"right_elbow": "Nose"})


def test_body_axes_are_right_handed_and_follow_the_performer():
    # facing -z (towards a Kinect at the origin), y up: the sensor-left is +x, the performer's
    # left is -x, so forward must come out as -z.
    rs, ls, pv = np.array([[0.2, 1.4, 3.0]]), np.array([[-0.2, 1.4, 3.0]]), np.array([[0, 0.9, 3]])
    axes = body_axes(rs, ls, pv)[0]
    np.testing.assert_allclose(axes, [[0, 0, -1], [-1, 0, 0], [0, 1, 0]], atol=1e-12)
    assert np.linalg.det(axes) == pytest.approx(1.0)
    assert np.all(np.isnan(body_axes(rs, rs, pv)))  # coincident shoulders: undefined


def test_resampling_a_steady_rotation_follows_it():
    """A direction turning at a constant 90 deg/s, sampled at 30 Hz, resampled at 12 and 15."""
    t = np.arange(61) / 30.0
    ang = np.radians(90.0) * t
    d = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(t)], axis=1)
    for fps in (12.0, 15.0):
        times, up, lo, filled = resample_directions(t, d, d[::-1], fps)
        assert not filled.any()
        np.testing.assert_allclose(np.diff(times), 1 / fps)
        assert times[-1] == pytest.approx(2.0)
        truth = np.stack([np.cos(np.radians(90) * times), np.sin(np.radians(90) * times),
                          np.zeros_like(times)], axis=1)
        # nlerp across a 3 deg step errs by well under 0.01 deg
        assert np.max(angle_between_deg(up, truth)) < 0.01
        np.testing.assert_allclose(np.linalg.norm(lo, axis=1), 1.0)


def test_resampling_at_a_phase_starts_that_much_later():
    """The steady rotation again, the first frame a third of a frame after the first sample."""
    t = np.arange(61) / 30.0
    ang = np.radians(90.0) * t
    d = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(t)], axis=1)
    phase_s = 1.0 / 45.0
    times, up, _, filled = resample_directions(t, d, d, 15.0, phase_s=phase_s)
    assert not filled.any()
    assert times[0] == 0.0 and len(times) == 30  # 2 s of samples, the last frame lost
    truth_ang = np.radians(90.0) * (times + phase_s)
    truth = np.stack([np.cos(truth_ang), np.sin(truth_ang), np.zeros_like(times)], axis=1)
    assert np.max(angle_between_deg(up, truth)) < 0.01
    # not the unshifted frames: those are 90 deg/s x 1/45 s = 2 deg away
    _, up0, _, _ = resample_directions(t, d, d, 15.0)
    assert np.min(angle_between_deg(up, up0[:30])) == pytest.approx(2.0, abs=0.01)


@pytest.mark.parametrize("phase_s", [-0.01, 1.0 / 15.0, float("nan"), float("inf")])
def test_resampling_refuses_a_phase_outside_one_frame(phase_s):
    t = np.arange(10) / 30.0
    d = np.tile([0.0, 0.0, -1.0], (10, 1))
    with pytest.raises(BadInput, match=r"sampling phase must be in \[0, 0.06667\) s"):
        resample_directions(t, d, d, 15.0, phase_s=phase_s)


def test_resampling_refuses_a_phase_past_the_last_sample():
    t = np.array([0.0, 1.0 / 30.0])  # 33 ms of samples: a frame 50 ms in falls after them
    d = np.tile([0.0, 0.0, -1.0], (2, 1))
    with pytest.raises(BadInput, match=r"0.03333 s of valid samples end before the first frame"):
        resample_directions(t, d, d, 15.0, phase_s=0.05, source="clip")
    times, _, _, _ = resample_directions(t, d, d, 15.0, phase_s=0.03)
    assert len(times) == 1


def test_resample_rejects_bad_shapes():
    with pytest.raises(BadInput, match="directions"):
        resample_directions(np.arange(3.0), np.zeros((3, 2)), np.zeros((3, 3)))


def test_arm_motion_record_validates():
    t = np.arange(3) / 15.0
    ok = np.tile([0.0, 0.0, -1.0], (3, 1))
    m = ArmMotion(t, ok, ok, "test", 15.0)
    assert m.stick().shape == (3, 4)
    np.testing.assert_allclose(np.degrees(m.stick()[0]), [-90.0, 0.0, -90.0, 0.0])
    with pytest.raises(ValueError):
        m.upper[0, 0] = 1.0  # read-only arrays
    with pytest.raises(BadInput, match="unit vectors"):
        ArmMotion(t, ok * 2, ok, "test", 15.0)
    with pytest.raises(BadInput, match=r"\(N, 3\)"):
        ArmMotion(t, ok[:2], ok, "test", 15.0)

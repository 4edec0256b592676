"""Robot descriptions and the forward model against the official URDFs, our URDFs, PyBullet and
the thesis's DH table."""

import numpy as np
import pytest
import yourdfpy

from robotlib.common.errors import BadInput
from robotlib.robots import ROBOTS, load_robot
from robotlib.robots.thesis_dh import naoqi_to_torso
from sim_models.generate import expected_files, urdf_path

OFFICIAL = {"nao": "naoV32.urdf", "nao-v5": "naoV50.urdf"}
ARM_LINKS = {"right": ("RBicep", "RForeArm", "r_wrist", "r_gripper"),
             "left": ("LBicep", "LForeArm", "l_wrist", "l_gripper")}


def random_configs(arm, n, seed=0):
    lim = arm.limits
    return np.random.default_rng(seed).uniform(lim[:, 0], lim[:, 1], size=(n, len(lim)))


def test_contract():
    nao = load_robot("nao")
    assert nao.name == "nao-v32"
    arm = nao.arm("right")
    assert arm.joint_names == ("RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll")
    assert arm.limits.shape == (4, 2)
    pts = arm.points(np.zeros(4))
    assert set(pts) >= {"shoulder", "elbow", "wrist", "hand"}
    assert pts["shoulder"].shape == (3,)
    batch = arm.points(np.zeros((7, 4)))
    assert batch["hand"].shape == (7, 3)
    # the shoulder joint of DESIGN.md §5, the arm stretched forward at zero
    np.testing.assert_allclose(pts["shoulder"], [0.0, -0.098, 0.100])
    np.testing.assert_allclose(pts["elbow"], [0.090, -0.098, 0.100])
    assert load_robot("aibo-ers7").arm("front-left").joint_names[2] == "LFr:knee"


@pytest.mark.parametrize("q", [np.zeros(3), np.zeros(5), np.zeros((2, 2, 4))])
def test_wrong_length_is_rejected(q):
    with pytest.raises(ValueError, match="takes 4 joint angles"):
        load_robot("nao").arm("right").points(q)


def test_nan_names_the_joint():
    q = np.array([0.0, -0.3, np.nan, 0.4])
    with pytest.raises(ValueError, match="RElbowYaw"):
        load_robot("nao").arm("right").points(q)


def test_unknown_names_are_bad_input():
    with pytest.raises(BadInput, match="known robots"):
        load_robot("asimo")
    with pytest.raises(BadInput, match="arms are"):
        load_robot("nao").arm("middle")


def test_thesis_limits_recorded_beside_official():
    arm = load_robot("nao").arm("right")
    np.testing.assert_allclose(np.degrees(arm.thesis_limits[[0, 1, 3]]),
                               [[-120, 120], [-95, 0], [0, 90]])
    np.testing.assert_allclose(np.degrees(arm.limits[1]), [-94.5, -0.5], atol=1e-3)
    ers210 = load_robot("aibo-ers210").arm("front-left")
    np.testing.assert_allclose(np.degrees(ers210.limits), [[-117, 117], [-11, 89], [-27, 147]])
    ers7 = load_robot("aibo-ers7").arm("front-right")
    np.testing.assert_allclose(np.degrees(ers7.limits), [[-115, 130], [-10, 88], [-25, 122]])


@pytest.mark.parametrize("name", ["nao", "nao-v5"])
def test_nao_matches_official_urdf(name, shared_data):
    official = yourdfpy.URDF.load(str(shared_data / "nao" / OFFICIAL[name]), load_meshes=False,
                                  load_collision_meshes=False)
    robot = load_robot(name)
    worst = 0.0
    for side, links in ARM_LINKS.items():
        arm = robot.arm(side)
        for q in random_configs(arm, 200, seed=1):
            official.update_cfg(dict(zip(arm.joint_names, q, strict=True)))
            pts = arm.points(q)
            for role, link in zip(("shoulder", "elbow", "wrist", "hand"), links, strict=True):
                worst = max(worst, np.abs(official.get_transform(link, "torso")[:3, 3]
                                          - pts[role]).max())
    assert worst < 1e-6
    # the top camera: where the official file puts it, with the head at 0
    cam = robot.link_poses({}, ["CameraTop_frame"])["CameraTop_frame"]
    official.update_cfg({})
    np.testing.assert_allclose(cam, official.get_transform("CameraTop_frame", "torso"),
                               atol=1e-9)


@pytest.mark.parametrize("name", ROBOTS)
def test_fk_equals_our_urdf(name):
    robot = load_robot(name)
    urdf = yourdfpy.URDF.load(str(urdf_path(robot.name)), load_meshes=False)
    worst = 0.0
    for arm_name in robot.arm_names:
        arm = robot.arm(arm_name)
        for q in random_configs(arm, 1000, seed=2):
            urdf.update_cfg(dict(zip(arm.joint_names, q, strict=True)))
            pts = arm.points(q)
            for role, link in arm.spec.points.items():
                worst = max(worst, np.abs(urdf.get_transform(link, robot.description.base_link)
                                          [:3, 3] - pts[role]).max())
    assert worst < 1e-6


def test_committed_urdfs_are_generated():
    for fname, text in expected_files().items():
        assert (urdf_path(fname[:-5])).read_text() == text, (
            f"sim_models/urdf/{fname} is stale: run python -m sim_models.generate")


def test_thesis_dh_table_matches_v32_not_v5():
    """Table A.1 is the V3.2 arm: exact with its unstated conventions, 15 mm off on V5."""
    for name, expect_max in (("nao", 1e-12), ("nao-v5", None)):
        arm = load_robot(name).arm("right")
        upper, lower = arm.segment_lengths()
        q = random_configs(arm, 1000, seed=3)
        p = arm.points(q)
        dh = naoqi_to_torso(q, upper, lower)
        err = max(np.abs(dh["elbow"] - (p["elbow"] - p["shoulder"])).max(),
                  np.abs(dh["wrist"] - (p["wrist"] - p["shoulder"])).max())
        if expect_max is not None:
            assert err < expect_max
        else:  # V5's elbow offset: the DH model misplaces elbow and wrist by up to 15 mm
            assert 0.010 < err < 0.0155


def test_left_arm_mirrors_right():
    for name in ("nao", "nao-v5"):
        robot = load_robot(name)
        right, left = robot.arm("right"), robot.arm("left")
        q = random_configs(right, 50, seed=4)
        mirror = q * np.array([1, -1, -1, -1])  # NAOqi: roll and yaw signs flip on the left
        pr, pl = right.points(q), left.points(mirror)
        for role in ("shoulder", "elbow", "wrist"):
            np.testing.assert_allclose(pl[role] * [1, -1, 1], pr[role], atol=1e-12)


def test_demonstrator_joints_are_the_stick_angles():
    arm = load_robot("demonstrator").arm("right")
    q = random_configs(arm, 200, seed=5)
    np.testing.assert_allclose(arm.stick(q)[:, :2], q[:, :2], atol=1e-9)
    upper, lower = arm.segment_lengths()
    assert (upper, lower) == pytest.approx((0.30, 0.27))

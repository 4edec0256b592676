"""BVH: forward kinematics against hand-computed positions, a humanoid clip, bad files."""

from __future__ import annotations

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.motion import load_motion, parse_bvh

CHAIN = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Arm
    {
      OFFSET 5 0 0
      CHANNELS 3 Xrotation Yrotation Zrotation
      End Site
      {
        OFFSET 0 0 4
      }
    }
  }
}
MOTION
Frames: 5
Frame Time: 0.1
0 0 0 0 0 0  0 0 0  0 0 0
1 2 3 90 0 0  0 0 0  0 0 0
0 0 0 0 0 0  0 90 0  0 0 0
0 0 0 0 0 0  0 0 0  90 0 90
0 0 0 0 0 0  90 90 0  0 0 0
"""

# Worked by hand with right-handed rotations (Rz90: x->y, Rx90: y->z) applied in channel order.
EXPECTED = {
    # frame: Hips, Chest, Arm, Arm_End
    0: [(0, 0, 0), (0, 10, 0), (5, 10, 0), (5, 10, 4)],
    1: [(1, 2, 3), (-9, 2, 3), (-9, 7, 3), (-9, 7, 7)],  # root moved, then turned 90 about z
    2: [(0, 0, 0), (0, 10, 0), (5, 10, 0), (5, 6, 0)],  # chest turned 90 about x
    3: [(0, 0, 0), (0, 10, 0), (5, 10, 0), (5, 6, 0)],  # arm: Rx90 @ Rz90, z first on (0,0,4)
    4: [(0, 0, 0), (0, 10, 0), (0, 15, 0), (4, 15, 0)],  # chest: Rz90 @ Rx90
}


def test_forward_kinematics_matches_hand_computed_positions():
    traj = parse_bvh(CHAIN, units="m")
    assert traj.names == ("Hips", "Chest", "Arm", "Arm_End")
    np.testing.assert_allclose(traj.times_s, [0.0, 0.1, 0.2, 0.3, 0.4])
    assert traj.rate_hz == pytest.approx(10.0)
    for frame, points in EXPECTED.items():
        np.testing.assert_allclose(traj.points_m[frame], points, atol=1e-12, err_msg=f"{frame}")


def test_bvh_units_scale_positions():
    cm = parse_bvh(CHAIN)  # default: centimetres
    m = parse_bvh(CHAIN, units="m")
    np.testing.assert_allclose(cm.points_m * 100.0, m.points_m, atol=1e-12)
    with pytest.raises(BadInput, match="unknown length unit"):
        parse_bvh(CHAIN, units="cubits")


def _humanoid(frames: list[str]) -> str:
    """A Y-up skeleton facing +z (so its left is +x), arms hanging, with clavicles."""
    return f"""HIERARCHY
ROOT Hips
{{
  OFFSET 0 100 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT Spine
  {{
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT RightShoulder
    {{
      OFFSET -5 40 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT RightArm
      {{
        OFFSET -10 0 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        JOINT RightForeArm
        {{
          OFFSET 0 -30 0
          CHANNELS 3 Zrotation Xrotation Yrotation
          JOINT RightHand
          {{
            OFFSET 0 -27 0
            CHANNELS 3 Zrotation Xrotation Yrotation
            End Site
            {{
              OFFSET 0 -5 0
            }}
          }}
        }}
      }}
    }}
    JOINT LeftShoulder
    {{
      OFFSET 5 40 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      JOINT LeftArm
      {{
        OFFSET 10 0 0
        CHANNELS 3 Zrotation Xrotation Yrotation
        End Site
        {{
          OFFSET 0 -30 0
        }}
      }}
    }}
  }}
}}
MOTION
Frames: {len(frames)}
Frame Time: 0.04
""" + "\n".join(frames) + "\n"


def _frame(root_yaw=0.0, arm_z=0.0, forearm_x=0.0, x=0.0) -> str:
    vals = [x, 0, 0, root_yaw, 0, 0] + [0] * 3 + [0] * 3 + [arm_z, 0, 0] + [0, forearm_x, 0]
    vals += [0] * 3 + [0] * 3 + [0] * 3
    return " ".join(f"{v:g}" for v in vals)


def test_humanoid_bvh_gives_body_frame_directions(tmp_path):
    frames = [
        _frame(),  # arms hanging
        _frame(arm_z=-90.0),  # upper arm out to the right
        _frame(arm_z=-90.0, forearm_x=-90.0),  # and the forearm forward
        _frame(root_yaw=90.0, arm_z=-90.0, forearm_x=-90.0, x=50.0),  # the same, turned
    ]
    path = tmp_path / "humanoid.bvh"
    path.write_text(_humanoid(frames * 4))  # 16 frames at 25 Hz
    m = load_motion(path, fps=25.0)
    assert "right_shoulder=RightArm" in m.source  # the shoulder joint, not the clavicle
    expected_upper = [(0, 0, -1), (0, -1, 0), (0, -1, 0), (0, -1, 0)]
    expected_lower = [(0, 0, -1), (0, -1, 0), (1, 0, 0), (1, 0, 0)]
    np.testing.assert_allclose(m.upper[:4], expected_upper, atol=1e-6)
    np.testing.assert_allclose(m.lower[:4], expected_lower, atol=1e-6)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda t: t.rstrip()[:-6], r"need 60 values, found 5\d"),  # cut in the last frame
        (lambda t: t.replace("HIERARCHY", "HIERACHY"), "not a BVH file"),
        (lambda t: t.replace("Yrotation\n  JOINT Chest", "Wrotation\n  JOINT Chest"), "unknown"),
        (lambda t: t.replace("Frames: 5", "Frames: five"), "frame count is not a number"),
        (lambda t: t.replace("Frame Time: 0.1", "Frame Time: 0"), "frame time must be positive"),
        (lambda t: t.replace("90 0 90", "90 x 90"), "not a number"),
        (lambda t: t.replace("OFFSET 5 0 0", "OFFSET 5 0"), "not a number"),
        (lambda t: t[: t.index("MOTION")], "ends early"),
        (lambda t: t.replace("CHANNELS 3 X", "CHANNELS 9 X"), "declares 9 channels"),
        (lambda t: t.replace("JOINT Arm", "JOINT Chest"), "not unique"),
    ],
)
def test_malformed_bvh_is_bad_input(mutate, message):
    with pytest.raises(BadInput, match=message):
        parse_bvh(mutate(CHAIN))


def test_bvh_without_arm_joints_names_the_missing_role(tmp_path):
    path = tmp_path / "chain.bvh"
    path.write_text(CHAIN)
    with pytest.raises(BadInput, match=r"right_shoulder.*available: Hips, Chest, Arm, Arm_End"):
        load_motion(path)

"""NAOqi's names, constants and units as the NAOqi backend and the simulated Nao both use them
(DESIGN.md §17). Plain data: this module imports neither `qi` nor a simulator.

The NAOqi methods both sides call are listed below the docstring; the chain
"RArm" is RShoulderPitch, RShoulderRoll, RElbowYaw, RElbowRoll, RWristYaw, RHand (on a V3.2
without wrist, its first four).
"""

# The methods, as NAOqi 2.x documents them (NAO6 developer guide, developer.softbankrobotics.com,
# "ALMotion: joint control API", "stiffness control API", "ALVideoDevice API"; the image
# container's layout also in naoqi_driver's `NaoqiImage`, docs.ros.org):
#
# - ``ALMotion.setStiffnesses(names, stiffnesses)``, ``getStiffnesses(names) -> [float]``;
# - ``ALMotion.setAngles(names, angles, fractionMaxSpeed)`` (non-blocking) and
#   ``angleInterpolation(names, angleLists, timeLists, isAbsolute)`` (blocking; radians and
#   seconds); ``getAngles(names, useSensors) -> [float]``;
# - ``ALMotion.getLimits(name) -> [[minAngle, maxAngle, maxVelocity, maxTorque], ...]`` (rad,
#   rad/s, N.m), per joint of a name or chain;
# - ``ALMotion.getTransform(name, space, useSensorValues) -> 16 floats``, a 4x4 row-major pose
#   (space 0: FRAME_TORSO);
# - ``ALMotion.killAll()``, ``stopMove()``;
# - ``ALRobotPosture.goToPosture(postureName, maxSpeedFraction) -> bool``;
# - ``ALVideoDevice.subscribeCamera(name, cameraIndex, resolution, colorSpace, fps) -> handle``,
#   ``getImageRemote(handle) -> container``, ``releaseImage(handle)``, ``unsubscribe(handle)``;
# - ``ALMemory.getData(key)``, ``insertData(key, value)``.

from __future__ import annotations

from typing import Final

DEFAULT_PORT: Final = 9559  # NAOqi's port on a robot

MOTION, VIDEO, POSTURE, MEMORY = "ALMotion", "ALVideoDevice", "ALRobotPosture", "ALMemory"

TOP_CAMERA: Final = 0  # ALVideoDevice camera index of the top camera
K_QVGA: Final = 1  # resolution index: 320x240
K_YUV422_COLOR_SPACE: Final = 9  # YUYV, 2 bytes per pixel
QVGA_PX: Final = (320, 240)
FRAME_TORSO: Final = 0  # ALMotion's space of the torso frame (DESIGN.md §4: our V)
CAMERA_TOP: Final = "CameraTop"  # the top camera's frame, for getTransform
CAMERA_RATES_FPS: Final = (15, 30)  # the rates the job subscribes at

# the image container of getImageRemote, field by field
(IMG_WIDTH, IMG_HEIGHT, IMG_LAYERS, IMG_COLOR_SPACE, IMG_TS_S, IMG_TS_US, IMG_DATA,
 IMG_CAMERA, IMG_LEFT_RAD, IMG_TOP_RAD, IMG_RIGHT_RAD, IMG_BOTTOM_RAD) = range(12)
IMAGE_FIELDS: Final = 12

RIGHT_ARM_CHAIN: Final = "RArm"
RIGHT_ARM_CHAIN_JOINTS: Final = ("RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll",
                                 "RWristYaw", "RHand")
STAND_INIT: Final = "StandInit"

# What the simulated Nao (`robotlib naoqi-sim`) adds in ALMemory under keys of its own; a real
# robot has none of them (getData raises), which is how the job tells the two apart.
SIM_PREFIX: Final = "RobotlibSim/"
SIM_TIME_SCALE: Final = SIM_PREFIX + "TimeScale"  # robot seconds per wall-clock second
SIM_PEN_TRACE: Final = SIM_PREFIX + "PenTrace"  # [[t_s, u_m, v_m, force_n, pen_m, comp_m,
# down], ...]: the pen's contacts with the robot's board (the ink)
SIM_TRUTH: Final = SIM_PREFIX + "Truth"  # [[frame, phase, wall_s, q1..q4, r1, q1, r2, q2],
# ...]: at every frame the camera served, when it was taken (wall clock, s) and the
# demonstrator's true joints and stick figure
SIM_BOARD: Final = SIM_PREFIX + "Board"  # written by the job: [cx, cy, cz, yaw, w, h] (m, rad),
# where the simulated robot's board is to stand
SIM_TIME: Final = SIM_PREFIX + "Time"  # the simulated robot's clock (s), as the pen trace's
SIM_FRAMES_TAKEN: Final = SIM_PREFIX + "FramesTaken"  # frames the camera took so far

# the phases of the simulated demonstration, as numbers in SIM_TRUTH
SIM_PHASES: Final = ("registration", "transition", "demonstration", "performing", "rest")

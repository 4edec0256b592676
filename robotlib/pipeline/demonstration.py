"""The demonstration: the demonstrator's motion and its ground truth, frame by frame.

A scripted figure or program of them (`robotlib.motion.program`) or recorded human motions
(BVH, C3D, TRC; several are done one after another), with
the registration phase first (the arm stretched out in the image plane for 10 frames, thesis
Fig. 4.13) and the turn to the first pose after it; the puppet's joints that make each frame's
arm directions; the true stick figure; the wrist path; which frames are the demonstration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.motion import ArmMotion, load_motion, with_registration
from robotlib.motion.program import compose_motions, make_program, parse_program
from robotlib.motion.puppet import puppet_joints
from robotlib.pipeline.config import ImitationConfig
from robotlib.robots import load_robot
from vision.stick_figure import direction_to_rq

REGISTRATION, TRANSITION, DEMONSTRATION = "registration", "transition", "demonstration"
PERFORMING = "performing"  # the motion's frames outside its drawing: rest, rise, fall, pen up


@dataclass(frozen=True, eq=False)
class Demonstration:
    """The demonstrator's motion and its ground truth, frame by frame."""

    motion: ArmMotion
    demo_q: NDArray[np.float64]  # (N, 4) puppet joints; NaN without ground truth
    true_stick: NDArray[np.float64]  # (N, 4); NaN without ground truth
    wrist_body_m: NDArray[np.float64]  # (N, 3) wrist relative to the right shoulder
    drawing: NDArray[np.bool_]  # (N,) the frames that make the figure (for a recording, all
    # of it: only a script knows where its figure starts and ends)
    performed: NDArray[np.bool_]  # (N,) the motion's own frames: not the registration nor the
    # turn to the motion's first pose
    has_truth: bool = True  # False for a replayed log that carries no ground truth
    scripted: bool = False  # a scripted figure: ``drawing`` is the true drawing part

    @property
    def n_frames(self) -> int:
        return len(self.demo_q)

    @property
    def registration_frames(self) -> int:
        return self.motion.registration_frames

    @property
    def in_air(self) -> bool:
        """The hand drew in the air (a recording), not on the scripted demonstrator's board:
        how `robotlib.gesture.read_gesture` reads its strokes."""
        return not self.scripted

    def phase(self, i: int) -> str:
        """``registration``, ``transition`` (turning to the motion's first pose),
        ``demonstration`` (drawing) or ``performing`` (the motion, not drawing)."""
        if i < self.motion.registration_frames:
            return REGISTRATION
        if self.drawing[i]:
            return DEMONSTRATION
        return PERFORMING if self.performed[i] else TRANSITION


def demonstration(config: ImitationConfig) -> Demonstration:
    """The configured demonstration, with the registration phase first."""
    arm = load_robot("demonstrator").arm("right")
    if config.motion_path is not None:
        motion = compose_motions([
            load_motion(path, markers=config.markers, fps=config.camera_fps,
                        phase_s=config.phase / config.camera_fps, frame=config.motion_frame,
                        segments_m=arm.segment_lengths()) for path in config.motion_paths],
            config.camera_fps)
    elif config.figure is not None:
        motion = make_program(parse_program(config.figure, seed=config.seed,
                                            from_rest=config.from_rest,
                                            rest_between=config.rest_between),
                              fps=config.camera_fps)
    else:
        raise BadInput("give a figure or a motion file")
    n_motion = len(motion.times_s)
    motion = with_registration(motion)
    q = puppet_joints(arm, motion.upper, motion.lower)
    pts = arm.points(q)
    performed = np.arange(len(q)) >= len(q) - n_motion
    if motion.wrist_board_m is not None:
        drawing = np.all(np.isfinite(motion.wrist_board_m), axis=1)
    else:  # a recording: all of it is the demonstration (not the registration and the turn
        # to the clip's first pose), including the arm rising from rest and returning to it
        drawing = performed
    stick = np.concatenate([direction_to_rq(motion.upper), direction_to_rq(motion.lower)], 1)
    return Demonstration(motion=motion, demo_q=q, true_stick=stick,
                         wrist_body_m=pts["wrist"] - pts["shoulder"], drawing=drawing,
                         performed=performed, scripted=motion.wrist_board_m is not None)

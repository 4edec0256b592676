"""Robot-to-robot scenes for the fuzzy imitation (thesis §4.5, Figs. 4.9-4.10), as data.

`make_scene(actor, imitator)` gives a `FuzzyScene`: who acts ("ers210", "ers7", "nao"), who
imitates ("ers210", "ers7"), where the imitator stands and looks, and which joints correspond.
The placements and fixed poses are data (robotlib/scenes/fuzzy.toml); why they are where they
are is measured in the README ("The fuzzy imitation: measured figures").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotlib import scenes
from robotlib.common.errors import BadInput
from robotlib.robots import Robot, load_robot

ACTORS = {"ers210": "aibo-ers210", "ers7": "aibo-ers7", "nao": "nao"}
IMITATORS = {"ers210": "aibo-ers210", "ers7": "aibo-ers7"}
_DATA = scenes.load("fuzzy")  # the placements and fixed poses: robotlib/scenes/fuzzy.toml
AIBO_ARM: str = _DATA["aibo"]["arm"]
NAO_ARM: str = _DATA["actor"]["nao"]["arm"]
AIBO_CAMERA: str = _DATA["aibo"]["camera"]
#: the Aibo's other front leg, folded back behind the body (radians)
AIBO_TUCKED: dict[str, float] = {k: float(v) for k, v in _DATA["aibo"]["tucked_rad"].items()}


@dataclass(frozen=True)
class FuzzyScene:
    """Who acts, who imitates, where they stand, and which joints correspond.

    The actor stands at the world origin facing +x. The imitator stands in front of it, on the
    actor's left, facing it: its camera is at ``distance_m`` from the actor's marked shoulder,
    at ``azimuth_deg`` from the actor's forward axis towards its left, and its neck tilt is
    chosen so that the camera's optical axis passes through ``aim_point_m`` (a point in the
    actor's body frame near the marked shoulder). The imitator sees the actor through its own
    camera (ERS-210 176x144, ERS-7 208x160, from the robot descriptions).

    An Aibo imitator stands at 80° (nearly the side: seen from straight ahead the rotator J1
    and the knee J3 swing the leg towards the camera and show little in the image), 0.12 m
    higher, looking down (neck tilt about -0.4 rad), so that the abduction J2 moves the blobs
    in the image. For the Nao the Aibo stands at 45° on the Nao's front left, 0.55 m from its
    left shoulder and 0.15 m higher, looking slightly down: the elbow roll bends the forearm in
    the horizontal plane when the shoulder pitch is near 0, which a camera level with the arm
    sees edge-on. The Nao's shoulder marker sits inside its upper-arm cylinder and is often
    hidden.

    Both Aibo front legs carry the same three marker colours. The actor's other front leg is
    folded back behind its body (rotator -1.6 rad), where the body hides its markers from the
    imitator, so that each colour's largest blob is the marked leg's.

    Joint correspondence (one to one, DESIGN.md §12). Aibo -> Aibo: J1 -> J1, J2 -> J2,
    J3 -> J3, low end to low end. Nao -> Aibo, with LElbowYaw fixed at 0 (thesis §4.5):

    - LShoulderPitch (Table 4.3: -120..120°; negative raises the arm) -> J1 (rotator; positive
      swings the leg forward and up), reversed: the arm raised is the leg raised;
    - LShoulderRoll (0..95°, the left arm mirrored from Table 4.3's right-arm numbers; positive
      moves the arm out to the side) -> J2 (abductor; positive moves the leg out), same
      direction;
    - LElbowRoll (-90..0°; negative bends the elbow) -> J3 (knee; positive bends it), reversed.

    "Reversed" (``reversed_``) flips the five fuzzy sets (the actor's "low" is the imitator's
    "high").
    """

    actor: str  # robot name, e.g. "aibo-ers210", "nao"
    actor_arm: str
    imitator: str
    imitator_arm: str
    actor_joints: tuple[str, ...]  # the mapped joints, in correspondence order
    imitator_joints: tuple[str, ...]
    labels: tuple[str, ...]  # the imitator's names for the joints (J1, J2, J3)
    actor_ranges_rad: tuple[tuple[float, float], ...]  # membership ranges, per mapped joint
    imitator_ranges_rad: tuple[tuple[float, float], ...]
    reversed_: tuple[bool, ...]  # flip the fuzzy sets of joint j
    azimuth_deg: float
    distance_m: float
    imitator_height_m: float  # the imitator's base above the actor's (both float in air)
    aim_point_m: tuple[float, float, float]  # in the actor's frame
    fixed_rad: dict[str, float] = field(default_factory=dict)  # actor joints held still
    free_rad: dict[str, tuple[float, float]] = field(default_factory=dict)  # moving, unmapped
    camera: str = AIBO_CAMERA

    @property
    def actor_limits_rad(self) -> NDArray[np.float64]:
        return np.array(self.actor_ranges_rad)

    @property
    def imitator_limits_rad(self) -> NDArray[np.float64]:
        return np.array(self.imitator_ranges_rad)

    @property
    def moving_joints(self) -> tuple[str, ...]:
        """All of the actor's moving joints: the mapped ones, then the free ones."""
        return (*self.actor_joints, *self.free_rad)

    @property
    def moving_limits_rad(self) -> NDArray[np.float64]:
        return np.array([*self.actor_ranges_rad, *self.free_rad.values()])


def _ranges(robot: Robot, arm: str, joints: tuple[str, ...], thesis: bool
            ) -> tuple[tuple[float, float], ...]:
    a = robot.arm(arm)
    lim = a.thesis_limits if thesis else a.limits
    return tuple((float(lim[a.joint_names.index(j), 0]), float(lim[a.joint_names.index(j), 1]))
                 for j in joints)


def make_scene(actor: str, imitator: str, nao_elbow_yaw: str = "fixed") -> FuzzyScene:
    """The scene for an actor ("ers210", "ers7", "nao") and an imitator ("ers210", "ers7").

    ``nao_elbow_yaw="free"`` lets the Nao's elbow yaw move too (over its whole range), which
    breaks the one-to-one joint mapping (the thesis's conclusion, §4.5.2).
    """
    if actor not in ACTORS:
        raise BadInput(f"unknown actor {actor!r}; choose one of {', '.join(ACTORS)}")
    if imitator not in IMITATORS:
        raise BadInput(f"unknown imitator {imitator!r}; choose one of {', '.join(IMITATORS)}")
    if nao_elbow_yaw not in ("fixed", "free"):
        raise BadInput(f"nao elbow yaw is 'fixed' or 'free', got {nao_elbow_yaw!r}")
    if nao_elbow_yaw == "free" and actor != "nao":
        raise BadInput("--nao-elbow-yaw free needs --actor nao")
    imit = load_robot(IMITATORS[imitator])
    imit_arm = imit.arm(AIBO_ARM)
    imit_joints = imit_arm.joint_names
    common: dict[str, Any] = dict(
        imitator=imit.name, imitator_arm=AIBO_ARM, imitator_joints=imit_joints,
        labels=imit_arm.spec.labels,
        imitator_ranges_rad=_ranges(imit, AIBO_ARM, imit_joints, thesis=False))
    if actor != "nao":
        act = load_robot(ACTORS[actor])
        joints = act.arm(AIBO_ARM).joint_names
        return FuzzyScene(actor=act.name, actor_arm=AIBO_ARM, actor_joints=joints,
                          actor_ranges_rad=_ranges(act, AIBO_ARM, joints, thesis=False),
                          reversed_=(False, False, False), fixed_rad=dict(AIBO_TUCKED),
                          **_placement(_DATA["actor"]["aibo"]), **common)
    nao = load_robot("nao")
    d = _DATA["actor"]["nao"]
    joints = tuple(str(j) for j in d["joints"])
    free: dict[str, tuple[float, float]] = {}
    fixed = {k: float(v) for k, v in d["fixed_rad"].items()}
    if nao_elbow_yaw == "free":
        yaw = nao.description.joint("LElbowYaw")
        free, fixed = {"LElbowYaw": (yaw.lower, yaw.upper)}, {}
    return FuzzyScene(actor=nao.name, actor_arm=NAO_ARM, actor_joints=joints,
                      actor_ranges_rad=_ranges(nao, NAO_ARM, joints, thesis=True),
                      reversed_=tuple(bool(r) for r in d["reversed"]), fixed_rad=fixed,
                      free_rad=free, **_placement(d), **common)


def _placement(d: dict[str, Any]) -> dict[str, Any]:
    x, y, z = (float(v) for v in d["aim_point_m"])
    return {"azimuth_deg": float(d["azimuth_deg"]), "distance_m": float(d["distance_m"]),
            "imitator_height_m": float(d["imitator_height_m"]), "aim_point_m": (x, y, z)}


__all__ = ["ACTORS", "IMITATORS", "FuzzyScene", "make_scene"]

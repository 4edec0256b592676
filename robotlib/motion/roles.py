"""Which recorded points play the arm and body-frame roles (DESIGN.md §5).

Five roles are needed: the right shoulder, elbow and wrist (the arm), and the left shoulder and
the pelvis (which, with the right shoulder, give the body frame). Each role is found by common
names (BVH skeletons, Vicon Plug-in-Gait markers, Kinect skeletons) or named explicitly, e.g.
``"right_wrist=RWRA+RWRB,pelvis=HipCenter"``. A name may be the mean of several points joined by
``+``. Matching ignores case and a ``Subject:`` prefix (Vicon C3D labels).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.motion.records import PointTrajectories

ROLES: tuple[str, ...] = ("right_shoulder", "right_elbow", "right_wrist", "left_shoulder", "pelvis")

# Candidates in order of preference. In BVH skeletons (CMU, Mixamo) "RightShoulder" is the
# clavicle and "RightArm" the shoulder joint, so RightArm comes first. Kinect skeletons have
# both RightWrist and RightHand (a point beyond the wrist), so RightWrist comes first; in BVH
# skeletons, which have no RightWrist, RightHand is the wrist joint.
DEFAULT_NAMES: dict[str, tuple[str, ...]] = {
    "right_shoulder": ("RightArm", "RightShoulder", "RSHO", "R_Shoulder", "ShoulderRight"),
    "right_elbow": ("RightElbow", "RightForeArm", "RELB", "R_Elbow", "ElbowRight"),
    "right_wrist": ("RightWrist", "RightHand", "RWRI", "RWRA+RWRB", "R_Wrist", "WristRight"),
    "left_shoulder": ("LeftArm", "LeftShoulder", "LSHO", "L_Shoulder", "ShoulderLeft"),
    "pelvis": (
        "HipCenter",
        "Hips",
        "Pelvis",
        "Root",
        "SpineBase",
        "LeftUpLeg+RightUpLeg",
        "LeftHip+RightHip",
        "LHIP+RHIP",
        "LASI+RASI+LPSI+RPSI",
        "LASI+RASI",
    ),
}


@dataclass(frozen=True)
class RoleMap:
    """The resolved roles: for each role, the point names whose mean plays it."""

    right_shoulder: tuple[str, ...]
    right_elbow: tuple[str, ...]
    right_wrist: tuple[str, ...]
    left_shoulder: tuple[str, ...]
    pelvis: tuple[str, ...]

    def describe(self) -> str:
        return ",".join(f"{r}={'+'.join(getattr(self, r))}" for r in ROLES)


def parse_role_spec(spec: str) -> dict[str, str]:
    """Parse ``"ROLE=NAME,ROLE=NAME+NAME,..."`` (the ``--markers`` option) into a dict.

    >>> parse_role_spec("right_wrist=RWRA+RWRB, pelvis=HipCenter")
    {'right_wrist': 'RWRA+RWRB', 'pelvis': 'HipCenter'}
    """
    out: dict[str, str] = {}
    for item in spec.split(","):
        item = item.strip()
        if not item:
            continue
        role, sep, name = item.partition("=")
        role, name = role.strip(), name.strip()
        if not sep or not role or not name:
            raise BadInput(f"marker spec {item!r} is not ROLE=NAME (roles: {', '.join(ROLES)})")
        if role not in ROLES:
            raise BadInput(f"unknown role {role!r} in marker spec; roles are {', '.join(ROLES)}")
        if role in out:
            raise BadInput(f"role {role!r} given twice in marker spec")
        out[role] = name
    if not out:
        raise BadInput(f"empty marker spec; expected ROLE=NAME,... with roles {', '.join(ROLES)}")
    return out


def _key(name: str) -> str:
    return name.rsplit(":", 1)[-1].strip().lower()


def _match(name: str, available: tuple[str, ...]) -> str | None:
    if name in available:
        return name
    hits = [a for a in available if _key(a) == _key(name)]
    return hits[0] if len(hits) == 1 else None


def _resolve_one(alternative: str, available: tuple[str, ...]) -> tuple[str, ...] | None:
    parts = [p.strip() for p in alternative.split("+")]
    found = [_match(p, available) for p in parts if p]
    if not found or any(f is None for f in found):
        return None
    return tuple(f for f in found if f is not None)


def resolve_roles(
    available: tuple[str, ...] | list[str],
    explicit: Mapping[str, str] | str | None = None,
    source: str = "recording",
) -> RoleMap:
    """Find each role's points among ``available`` names.

    Parameters
    ----------
    available : the point names in the recording.
    explicit : role -> name (or a ``"ROLE=NAME,..."`` string) overriding the defaults.
    source : named in error messages.

    Raises
    ------
    BadInput
        When an explicit name is absent, or no default name fits a role; the message names the
        role and lists the available names.
    """
    available = tuple(available)
    if isinstance(explicit, str):
        explicit = parse_role_spec(explicit)
    explicit = dict(explicit or {})
    for role in explicit:
        if role not in ROLES:
            raise BadInput(f"unknown role {role!r}; roles are {', '.join(ROLES)}")
    listing = ", ".join(available) if available else "(none)"
    resolved: dict[str, tuple[str, ...]] = {}
    for role in ROLES:
        if role in explicit:
            names = _resolve_one(explicit[role], available)
            if names is None:
                raise BadInput(
                    f"{source}: no point named {explicit[role]!r} for role {role}; "
                    f"available: {listing}"
                )
        else:
            names = next(
                (n for alt in DEFAULT_NAMES[role] if (n := _resolve_one(alt, available))), None
            )
            if names is None:
                raise BadInput(
                    f"{source}: cannot find the {role} (tried {', '.join(DEFAULT_NAMES[role])}); "
                    f"name it with --markers {role}=NAME; available: {listing}"
                )
        resolved[role] = names
    return RoleMap(**resolved)


@dataclass(frozen=True)
class RolePoints:
    """Each role's (N, 3) trajectory in metres (NaN where missing): what the arm directions are
    computed from, in the body frame or the world frame."""

    right_shoulder: NDArray[np.float64]
    right_elbow: NDArray[np.float64]
    right_wrist: NDArray[np.float64]
    left_shoulder: NDArray[np.float64]
    pelvis: NDArray[np.float64]


def role_points(traj: PointTrajectories, roles: RoleMap) -> RolePoints:
    """Each role's trajectory (the mean of its points; NaN where any is)."""
    return RolePoints(**{
        role: np.mean([traj.point(n) for n in getattr(roles, role)], axis=0) for role in ROLES
    })

"""Robot descriptions as data: joints, links, arms, cameras, markers, visual and collision
shapes.

A description is read from a TOML file in `robotlib/robots/data/` (one per robot). Everything
else is derived from it: the forward model (`robotlib.robots.kinematics`), the URDFs in
`sim_models/` and the PyBullet world. A joint's origin is given either as URDF-style `xyz` +
`rpy` (metres, radians, fixed-axis roll-pitch-yaw) or as a Denavit–Hartenberg row `dh` in
Tekkotsu's convention (θ deg, d mm, α deg, r mm; see `dh_origin`).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput

DATA_DIR = Path(__file__).with_name("data")


def rpy_matrix(rpy: tuple[float, float, float]) -> NDArray[np.float64]:
    """URDF fixed-axis roll-pitch-yaw (radians) -> rotation matrix ``Rz(y) @ Ry(p) @ Rx(r)``."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def matrix_rpy(rot: NDArray[np.float64]) -> tuple[float, float, float]:
    """Rotation matrix -> URDF roll-pitch-yaw (radians); the inverse of `rpy_matrix`."""
    sp = -float(np.clip(rot[2, 0], -1.0, 1.0))
    p = math.asin(sp)
    if abs(sp) < 1.0 - 1e-12:
        r = math.atan2(rot[2, 1], rot[2, 2])
        y = math.atan2(rot[1, 0], rot[0, 0])
    else:  # gimbal lock: put all of the remaining rotation in yaw
        r = 0.0
        y = math.atan2(-rot[0, 1], rot[1, 1])
    return (r, p, y)


def dh_origin(theta_deg: float, d_mm: float, alpha_deg: float, r_mm: float) -> NDArray:
    """A Tekkotsu Denavit–Hartenberg row -> the 4x4 joint origin in its parent joint's frame.

    Tekkotsu's `.kin` files place each joint frame from its parent's by
    ``Rz(θ) · Tz(d) · Tx(r) · Rx(α)``; the joint then turns about its own z axis. That is the
    URDF picture exactly (a fixed origin in the parent, then a rotation about the axis), so a
    DH row becomes a URDF origin with axis (0, 0, 1).
    """
    th, al = math.radians(theta_deg), math.radians(alpha_deg)
    ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(al), math.sin(al)
    t = np.eye(4)
    t[:3, :3] = [[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa], [0.0, sa, ca]]
    t[:3, 3] = [r_mm * ct / 1000.0, r_mm * st / 1000.0, d_mm / 1000.0]
    return t


@dataclass(frozen=True)
class Visual:
    """A shape attached to a link (metres): a visual one, rendered by the world, or a collision
    shape (`Description.collisions`; its colour unused); written to URDFs."""

    shape: str  # "box" | "sphere" | "cylinder" (cylinders along their local z)
    size: tuple[float, ...]  # box: (x, y, z); sphere: (radius,); cylinder: (radius, length)
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)


@dataclass(frozen=True)
class Joint:
    """One joint: its origin in the parent link, its axis and its limits (radians)."""

    name: str
    type: str  # "revolute" | "fixed"
    parent: str
    child: str
    origin: NDArray[np.float64]  # 4x4, child joint frame in the parent link frame
    axis: tuple[float, float, float]
    lower: float
    upper: float
    velocity: float  # rad/s
    thesis_lower: float | None = None  # the thesis's tables (4.1-4.3), radians, where given
    thesis_upper: float | None = None
    effort: float = 0.0  # N m, the motor's torque limit (see the description's sources)


@dataclass(frozen=True)
class Inertial:
    """A link's mass properties: mass, centre of mass (link frame), inertia about it."""

    mass_kg: float
    com_m: tuple[float, float, float]
    inertia_kg_m2: tuple[float, float, float, float, float, float]  # ixx iyy izz ixy ixz iyz


#: The pen's links and spring joint in the generated URDFs (sim_models) and the PyBullet world.
PEN_BARREL_LINK, PEN_TIP_LINK, PEN_TIP_JOINT = "pen_barrel", "pen_tip", "pen_tip_slide"


@dataclass(frozen=True)
class PenSpec:
    """A pen held by a link: a barrel fixed to it and a spring-loaded tip sliding in the barrel
    along ``axis`` (DESIGN.md §15). Lengths in metres, forces in newtons."""

    mount_link: str
    xyz: tuple[float, float, float]  # where the barrel starts, in the mount link's frame
    axis: tuple[float, float, float]  # the pen's direction in the mount link's frame (unit)
    barrel_length_m: float
    barrel_radius_m: float
    tip_radius_m: float
    travel_m: float  # how far the tip slides back into the barrel
    spring_n_per_m: float
    preload_n: float  # the spring's force with the tip fully out
    damping_n_s_per_m: float
    tip_mass_kg: float
    barrel_mass_kg: float
    ink_threshold_n: float  # the pen inks above this normal force
    rated_force_n: tuple[float, float]

    @property
    def reach_m(self) -> float:
        """From the barrel's start to the tip's far side, the tip fully out."""
        return self.barrel_length_m + self.travel_m + self.tip_radius_m


@dataclass(frozen=True)
class Marker:
    """A coloured marker sphere on a link; ``role`` names the arm point it shows."""

    role: str  # "shoulder" | "elbow" | "wrist"
    arm: str
    link: str
    colour: str  # a colour-class name: "green", "red", "yellow", ...
    radius_m: float
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def sphere_link(self) -> str:
        """The name of the marker sphere's own link in the generated URDFs (sim_models), so
        that a renderer's segmentation tells which pixels show which marker."""
        return f"marker_{self.arm}_{self.role}"


@dataclass(frozen=True)
class CameraSpec:
    """A camera fixed to a link. The link frame looks along its +x, with y left and z up."""

    name: str
    link: str
    width_px: int
    height_px: int
    hfov_deg: float
    vfov_deg: float
    fps: float


@dataclass(frozen=True)
class ArmSpec:
    """A two-segment limb: its joints and the links whose origins are its points."""

    name: str
    joints: tuple[str, ...]
    points: dict[str, str]  # role ("shoulder", "elbow", "wrist", "hand") -> link name
    labels: tuple[str, ...] = ()  # the thesis's names for the joints (e.g. J1, J2, J3)


@dataclass(frozen=True)
class Description:
    """A whole robot: links (with visuals), joints in tree order, arms, cameras, markers."""

    name: str
    aliases: tuple[str, ...]
    title: str
    source: str
    base_link: str
    joints: tuple[Joint, ...]
    visuals: dict[str, tuple[Visual, ...]]
    arms: dict[str, ArmSpec]
    cameras: dict[str, CameraSpec]
    markers: tuple[Marker, ...]
    extra: dict = field(default_factory=dict)
    inertials: dict[str, Inertial] = field(default_factory=dict)
    pen: PenSpec | None = None
    # the links' collision shapes (the pen's tip has its own): what meets the board and the
    # robot's own body in the world (DESIGN.md §15)
    collisions: dict[str, tuple[Visual, ...]] = field(default_factory=dict)

    @property
    def links(self) -> tuple[str, ...]:
        return (self.base_link, *(j.child for j in self.joints))

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise BadInput(f"{self.name} has no joint {name!r}; its joints are "
                       f"{', '.join(j.name for j in self.joints if j.type != 'fixed')}")


def _vec(values: Iterable[float], n: int, what: str) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if len(out) != n:
        raise BadInput(f"{what}: expected {n} numbers, got {len(out)}")
    return out


def _vec3(values: Iterable[float], what: str) -> tuple[float, float, float]:
    return cast("tuple[float, float, float]", _vec(values, 3, what))  # _vec checked the length


def _vec4(values: Iterable[float], what: str) -> tuple[float, float, float, float]:
    return cast("tuple[float, float, float, float]", _vec(values, 4, what))  # ditto


def _joint(raw: dict, robot: str, default_effort: float) -> Joint:
    name = raw["name"]
    where = f"{robot} joint {name}"
    if "dh" in raw:
        origin = dh_origin(*_vec(raw["dh"], 4, f"{where} dh"))
        axis = (0.0, 0.0, 1.0)
    else:
        origin = np.eye(4)
        origin[:3, :3] = rpy_matrix(_vec3(raw.get("rpy", (0, 0, 0)), f"{where} rpy"))
        origin[:3, 3] = _vec(raw.get("xyz", (0, 0, 0)), 3, f"{where} xyz")
        axis = _vec3(raw.get("axis", (0, 0, 1)), f"{where} axis")
    jtype = raw.get("type", "revolute")
    deg = raw.get("limits_deg")
    lower, upper = (math.radians(v) for v in deg) if deg else raw.get("limits", (0.0, 0.0))
    thesis = raw.get("thesis_limits_deg")
    return Joint(
        name=name, type=jtype, parent=raw["parent"], child=raw["child"], origin=origin,
        axis=axis, lower=float(lower), upper=float(upper),
        velocity=float(raw.get("velocity", 0.0)),
        thesis_lower=math.radians(thesis[0]) if thesis else None,
        thesis_upper=math.radians(thesis[1]) if thesis else None,
        effort=float(raw.get("effort", default_effort)),
    )


def _inertial(raw: dict, where: str) -> Inertial:
    ixx, iyy, izz, ixy, ixz, iyz = _vec(raw["inertia_kg_m2"], 6, f"{where} inertia")
    mass = float(raw["mass_kg"])
    if not mass > 0:
        raise BadInput(f"{where}: a link's mass must be positive, got {mass}")
    return Inertial(mass, _vec3(raw.get("com_m", (0, 0, 0)), f"{where} com"),
                    (ixx, iyy, izz, ixy, ixz, iyz))


def _pen(raw: dict, where: str) -> PenSpec:
    axis = np.array(_vec3(raw["axis"], f"{where} axis"))
    lo, hi = _vec(raw["rated_force_n"], 2, f"{where} rated_force_n")
    pen = PenSpec(
        mount_link=str(raw["mount_link"]), xyz=_vec3(raw.get("xyz", (0, 0, 0)), f"{where} xyz"),
        axis=_vec3(axis / np.linalg.norm(axis), where), **{
            k: float(raw[k]) for k in (
                "barrel_length_m", "barrel_radius_m", "tip_radius_m", "travel_m",
                "spring_n_per_m", "preload_n", "damping_n_s_per_m", "tip_mass_kg",
                "barrel_mass_kg", "ink_threshold_n")},
        rated_force_n=(lo, hi))
    if not (pen.travel_m > 0 and pen.spring_n_per_m > 0 and pen.preload_n >= 0):
        raise BadInput(f"{where}: the pen needs travel > 0, a spring rate > 0, preload >= 0")
    return pen


def _visual(raw: dict) -> Visual:
    return Visual(shape=raw["shape"], size=tuple(float(v) for v in raw["size"]),
                  xyz=_vec3(raw.get("xyz", (0, 0, 0)), "visual xyz"),
                  rpy=_vec3(raw.get("rpy", (0, 0, 0)), "visual rpy"),
                  rgba=_vec4(raw.get("rgba", (0.7, 0.7, 0.7, 1.0)), "visual rgba"))


def parse_description(raw: dict) -> Description:
    """Build a `Description` from the parsed TOML tables; checks that the tree is connected."""
    name = raw["name"]
    default_effort = float(raw.get("defaults", {}).get("effort", 0.0))
    joints = tuple(_joint(j, name, default_effort) for j in raw.get("joint", []))
    known = {raw["base_link"]}
    for j in joints:
        if j.parent not in known:
            raise BadInput(f"{name}: joint {j.name} hangs from unknown link {j.parent!r} "
                           "(joints must be listed parents first)")
        known.add(j.child)
    visuals = {link: tuple(_visual(v) for v in vs) for link, vs in raw.get("visual", {}).items()}
    collisions = {link: tuple(_visual(v) for v in vs)
                  for link, vs in raw.get("collision", {}).items()}
    arms = {
        arm_name: ArmSpec(name=arm_name, joints=tuple(a["joints"]),
                          points=dict(a["points"]), labels=tuple(a.get("labels", ())))
        for arm_name, a in raw.get("arm", {}).items()
    }
    cameras = {
        cam_name: CameraSpec(name=cam_name, link=c["link"], width_px=int(c["width_px"]),
                             height_px=int(c["height_px"]), hfov_deg=float(c["hfov_deg"]),
                             vfov_deg=float(c["vfov_deg"]), fps=float(c["fps"]))
        for cam_name, c in raw.get("camera", {}).items()
    }
    markers = tuple(
        Marker(role=m["role"], arm=m["arm"], link=m["link"], colour=m["colour"],
               radius_m=float(m["radius_m"]), xyz=_vec3(m.get("xyz", (0, 0, 0)), "marker"))
        for m in raw.get("marker", [])
    )
    inertials = {link: _inertial(v, f"{name} inertial {link}")
                 for link, v in raw.get("inertial", {}).items()}
    pen = _pen(raw["pen"], f"{name} pen") if "pen" in raw else None
    for link in [*visuals, *collisions, *(m.link for m in markers),
                 *(c.link for c in cameras.values()),
                 *(p for a in arms.values() for p in a.points.values()), *inertials,
                 *([pen.mount_link] if pen else [])]:
        if link not in known:
            raise BadInput(f"{name}: unknown link {link!r}")
    return Description(
        name=name, aliases=tuple(raw.get("aliases", ())), title=raw.get("title", name),
        source=raw.get("source", ""), base_link=raw["base_link"], joints=joints,
        visuals=visuals, arms=arms, cameras=cameras, markers=markers,
        extra=dict(raw.get("extra", {})), inertials=inertials, pen=pen,
        collisions=collisions,
    )


def available() -> dict[str, Path]:
    """Robot name or alias -> description file."""
    out: dict[str, Path] = {}
    for path in sorted(DATA_DIR.glob("*.toml")):
        with path.open("rb") as f:
            raw = tomllib.load(f)
        for key in (raw["name"], *raw.get("aliases", ())):
            out[key] = path
    return out


def load_description(name: str) -> Description:
    """Load the description of a robot by name or alias (e.g. "nao", "aibo-ers7")."""
    files = available()
    if name not in files:
        raise BadInput(f"unknown robot {name!r}; known robots: {', '.join(sorted(files))}")
    with files[name].open("rb") as f:
        return parse_description(tomllib.load(f))

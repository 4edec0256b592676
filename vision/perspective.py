"""The perspective stick-figure method (beyond the thesis; its §4.6.1.1 names a camera model as
the fix for its failed depth estimate), DESIGN.md §4.

Marker centres are back-projected to rays in V. At registration the arm lies in a plane
x = const of V, put at unit distance ahead of the camera (a scale that cancels out of all
directions). Per frame each joint goes on its ray at its segment's length from its parent: a
quadratic along the ray with a near and a far root, the depth ambiguity of thesis Fig. 4.15,
resolved per segment by `vision.depth_branch`. `PerspectiveEstimator`'s docstring has the
details (registration, a ray that misses).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from vision.camera import Camera
from vision.depth_branch import BranchModel, branch_step
from vision.estimate import (
    FLAG_RAY_MISSED,
    Registration,
    StickFigureEstimator,
    WristRay,
    float2,
    float3,
)
from vision.markers import OK, Marker, Markers
from vision.numba_cache import CACHE

# The per-frame step's packed inputs (one float array each: a compiled call's arguments cost
# time, so the step gets few): the camera, the registration with the filter's parameters, and
# the filter's state, which the step updates in place.
# camera: fx, fy, cx, cy (0-3), the rotation's rows (4-12), the optical centre (13-15);
# registration: l1, l2 (0-1), plane offset (2), by joint the blob area (3-5), the range (6-8)
#   and the ln(area) spread (9-11), then the `BranchModel` (12-14);
# state: per segment whether its branch is known, P(near), P(far) (0-5), the last two frames'
#   directions (6-17, (2, 2, 3)), how many of those are known (18).
REG_AREA, REG_RANGE, REG_SD, REG_MODEL = 3, 6, 9, 12
ST_HISTORY, ST_N_HISTORY = 6, 18

#: `_frame_step` results besides the directions.
STEP_OK, STEP_RAY_MISSED, STEP_BEHIND, STEP_COINCIDE = 0, 1, 2, 3


@njit(cache=CACHE, nogil=True)
def _unit_into(v: NDArray[np.float64], out: NDArray[np.float64]) -> bool:  # pragma: no cover
    """out = v / |v|; False where v has no direction."""
    n = math.sqrt((v[0] * v[0] + v[1] * v[1]) + v[2] * v[2])
    if not math.isfinite(n) or n == 0:
        return False
    for i in range(3):
        out[i] = v[i] / n
    return True


@njit(cache=CACHE, nogil=True)
def _predicted(hist: NDArray[np.float64], n_hist: int) -> NDArray[np.float64]:  # pragma: no cover
    """The directions (2, 3) extrapolated from the last two frames' (constant angular
    velocity): each segment's last direction turned on by the angle between the two."""
    if n_hist < 2:
        return hist[n_hist - 1].copy()
    out = np.empty((2, 3))
    for seg in range(2):
        a, b = hist[0, seg], hist[1, seg]
        axis = np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                         a[0] * b[1] - a[1] * b[0]])
        s = math.sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2])
        if s < 1e-12:
            out[seg] = b
            continue
        k = axis / s
        ang = math.atan2(s, a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
        kb = k[0] * b[0] + k[1] * b[1] + k[2] * b[2]
        kxb = (k[1] * b[2] - k[2] * b[1], k[2] * b[0] - k[0] * b[2], k[0] * b[1] - k[1] * b[0])
        cos, sin = math.cos(ang), math.sin(ang)
        for i in range(3):
            out[seg, i] = b[i] * cos + kxb[i] * sin + k[i] * kb * (1 - cos)
    return out


@njit(cache=CACHE, nogil=True)
def _frame_step(pix: NDArray[np.float64], areas: NDArray[np.float64], cam: NDArray[np.float64],
                reg: NDArray[np.float64], state: NDArray[np.float64],
                dirs: NDArray[np.float64]) -> int:  # pragma: no cover (compiled)
    """One frame of the method (`PerspectiveEstimator`), compiled: centres (3, 2) and blob areas
    (3,) -> unit directions written to ``dirs`` (2, 3); ``state`` updated; a ``STEP_*`` code."""
    fx, fy, cx, cy = cam[0], cam[1], cam[2], cam[3]
    rot = cam[4:13].reshape(3, 3)
    c = cam[13:16]
    rays = np.empty((3, 3))
    for j in range(3):
        dc0 = (pix[j, 0] - cx) / fx
        dc1 = (pix[j, 1] - cy) / fy
        ray = rays[j]
        for i in range(3):
            ray[i] = rot[i, 0] * dc0 + rot[i, 1] * dc1 + rot[i, 2]
        n = math.sqrt((ray[0] * ray[0] + ray[1] * ray[1]) + ray[2] * ray[2])
        for i in range(3):
            ray[i] /= n
    if rays[0, 0] <= 1e-9:
        return STEP_BEHIND
    branch = state[0:6].reshape(2, 3)
    hist = state[ST_HISTORY:ST_N_HISTORY].reshape(2, 2, 3)
    n_hist = int(state[ST_N_HISTORY])
    pred = _predicted(hist, n_hist)
    points = np.empty((3, 3))
    f = reg[2] / rays[0, 0]
    for i in range(3):
        points[0, i] = c[i] + rays[0, i] * f
    missed = False
    cand = np.empty((2, 3))
    for seg in range(2):
        parent = points[seg]
        ray = rays[seg + 1]
        o = c - parent
        b = ray[0] * o[0] + ray[1] * o[1] + ray[2] * o[2]
        cc = (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]) - reg[seg] ** 2
        disc = b * b - cc
        n_roots = 1
        if disc < 0:
            missed = True
            t = -b
        else:
            root = math.sqrt(disc)
            t_near, t_far = -b - root, -b + root
            if t_near > 0:  # both roots in front of the camera
                n_roots = 2
            t = max(t_far, 1e-9)  # the far root, or just ahead of the camera
        if n_roots == 2:
            if not (_unit_into(c + t_near * ray - parent, cand[0])
                    and _unit_into(c + t_far * ray - parent, cand[1])):
                return STEP_COINCIDE
            j = seg + 1
            p_near, p_far = (branch[seg, 1], branch[seg, 2]) if branch[seg, 0] else (0.5, 0.5)
            q_near, q_far = branch_step(p_near, p_far, cand[0], cand[1], t_near, t_far,
                                        areas[j], reg[REG_AREA + j], reg[REG_RANGE + j],
                                        reg[REG_SD + j], pred[seg], reg[REG_MODEL],
                                        reg[REG_MODEL + 1], reg[REG_MODEL + 2])
            branch[seg, 0], branch[seg, 1], branch[seg, 2] = 1.0, q_near, q_far
            t = t_near if q_near >= q_far else t_far
        else:  # one root: no evidence of the branch (after a miss, none at all)
            branch[seg, 0], branch[seg, 1], branch[seg, 2] = (
                (0.0, 0.5, 0.5) if missed else (1.0, 0.5, 0.5))
        for i in range(3):
            points[seg + 1, i] = c[i] + t * ray[i]
    for seg in range(2):
        if not _unit_into(points[seg + 1] - points[seg], dirs[seg]):
            return STEP_COINCIDE
    if n_hist == 2:
        hist[0] = hist[1]
    hist[min(n_hist, 1)] = dirs
    state[ST_N_HISTORY] = min(n_hist + 1, 2)
    return STEP_RAY_MISSED if missed else STEP_OK


def warm_up() -> None:
    """Compile `_frame_step` (or load it from numba's cache, some milliseconds) now, so that
    the first frame after registration does not pay for it: one registration and one frame
    on a small camera, the arm stretched out to the right."""
    arm = Markers(Marker((3.5, 3.5), 4.0), Marker((1.5, 3.5), 4.0), Marker((0.5, 3.5), 4.0),
                  (OK, OK, OK))
    est = PerspectiveEstimator(Camera.looking_forward(8, 8, 60.0, 60.0), n_register=1)
    est.register([arm]).estimate(arm)


class PerspectiveEstimator(StickFigureEstimator):
    """Our method: the stick figure through the camera model, with the depth branch filtered.

    Parameters
    ----------
    camera : Camera
        The camera that took the frames (intrinsics and pose in V).
    n_register, min_log_area_sd : as `StickFigureEstimator`.
    switch_scale_deg, area_weight, motion_scale_deg : the branch filter's
        `vision.depth_branch.BranchModel`.

    At registration the arm lies in a plane x = const of V; we put that plane at unit distance
    ahead of the camera (x_V = c_x + 1), which fixes an arbitrary scale that cancels out of all
    directions, and record the segment lengths l1, l2 and each marker's range and blob area. Per
    frame the shoulder goes on its ray in the registered plane; the elbow on its ray at distance
    l1 from the shoulder; the wrist on its ray at l2 from the elbow. Each is a quadratic ``t^2 +
    2 b t + c = 0`` along the ray with two roots, the near and the far one: the depth ambiguity
    of thesis Fig. 4.15, resolved per segment by the filter of `vision.depth_branch`. When the
    ray misses the sphere (discriminant < 0, from noise) the closest point on the ray is taken,
    the segment is then perpendicular to the line of sight, the frame is flagged ``ray_missed``,
    and the branch belief is reset to 50/50.
    """

    method = "perspective"

    def __init__(self, camera: Camera, n_register: int = 10, switch_scale_deg: float = 10.0,
                 area_weight: float = 1.0, min_log_area_sd: float = 0.03,
                 motion_scale_deg: float = 20.0) -> None:
        if not isinstance(camera, Camera):
            raise BadInput("the perspective method needs a Camera")
        super().__init__(n_register, min_log_area_sd)
        self.camera = camera
        self.branch_model = BranchModel(float(switch_scale_deg), float(area_weight),
                                        float(motion_scale_deg))
        self._cam = np.array([camera.fx_px, camera.fy_px, camera.cx_px, camera.cy_px,
                              *camera.rotation.ravel(), *camera.position_m])
        self._reg = np.zeros(15)  # the registration, packed (`reset`)
        self._state = np.zeros(19)  # the filter's state, packed (`reset`)

    def _plane_points(self, pix: NDArray[np.float64], offset: float) -> NDArray[np.float64]:
        cam = self.camera
        rays = cam.ray(pix)
        if np.any(rays[:, 0] <= 1e-9):
            raise BadInput("registration: a marker ray does not point forward (+x of V)")
        return cam.position_m + rays * (offset / rays[:, 0:1])

    def _register_geometry(self, pix: NDArray[np.float64]) -> tuple[
            tuple[float, float], float, tuple[float, float, float], NDArray[np.float64]]:
        offset = 1.0
        pts = np.array([self._plane_points(p, offset) for p in pix])  # (n, 3, 3)
        seg = np.diff(pts, axis=1)
        length = float2(np.linalg.norm(seg, axis=2).mean(axis=0))
        ranges = float3(np.linalg.norm(pts - self.camera.position_m, axis=2).mean(axis=0))
        return length, offset, ranges, seg.mean(axis=0)

    def reset(self) -> None:
        reg = self.registration_
        if reg is not None:
            m = self.branch_model
            self._reg = np.array([*reg.length, reg.plane_offset, *reg.area_reg_px,
                                  *reg.range_reg, *reg.log_area_sd, m.switch_scale_deg,
                                  m.area_weight, m.motion_scale_deg])
            self._state = np.zeros(19)  # no branch known; the registration's directions
            self._state[ST_HISTORY:ST_HISTORY + 6] = np.ravel(reg.directions)
            self._state[ST_N_HISTORY] = 1

    def wrist_ray(self, markers: Markers) -> WristRay | None:
        """The shoulder on its ray in the registered plane and the wrist marker's ray (the
        `PerspectiveEstimator`), for a frame whose elbow is hidden."""
        seen = self._shoulder_and_ray(markers, "wrist")
        if seen is None:
            return None
        shoulder, ray, length = seen
        return WristRay(shoulder, self.camera.position_m, ray, length)

    def _shoulder_and_ray(self, markers: Markers, joint: str) -> tuple[
            NDArray[np.float64], NDArray[np.float64], tuple[float, float]] | None:
        """The shoulder on its ray in the registered plane, ``joint``'s marker ray and the
        registered lengths; None before registration, without either marker, or with a
        shoulder ray that does not point forward."""
        reg, s, m = self.registration_, markers.shoulder, markers.marker(joint)
        if reg is None or s is None or m is None:
            return None
        pix = np.array([s.centre_px, m.centre_px], dtype=float)
        if not np.all(np.isfinite(pix)):
            return None
        rays = self.camera.ray(pix)
        if rays[0, 0] <= 1e-9:
            return None
        shoulder = self.camera.position_m + rays[0] * (reg.plane_offset / rays[0, 0])
        return shoulder, rays[1], reg.length

    def upper_directions(self, markers: Markers) -> NDArray[np.float64]:
        """Both roots of the elbow on its ray at l1 from the shoulder (`PerspectiveEstimator`), as
        the upper arm's directions (2, 3); the closest point when the ray misses (1, 3)."""
        seen = self._shoulder_and_ray(markers, "elbow")
        if seen is None:
            return np.zeros((0, 3))
        shoulder, ray, length = seen
        c = self.camera.position_m
        o = c - shoulder
        b = float(ray @ o)
        disc = b * b - (float(o @ o) - length[0] ** 2)
        roots = [-b] if disc < 0 else [t for t in (-b - math.sqrt(disc), -b + math.sqrt(disc))
                                        if t > 0]
        seg = np.array([c + t * ray - shoulder for t in roots]).reshape(-1, 3)
        norm = np.linalg.norm(seg, axis=1)
        return seg[norm > 0] / norm[norm > 0, None]

    def _directions(self, pix: NDArray[np.float64], areas: NDArray[np.float64],
                    reg: Registration) -> tuple[NDArray[np.float64], str | None]:
        dirs = np.empty((2, 3))
        code = _frame_step(pix, areas, self._cam, self._reg, self._state, dirs)
        if code == STEP_BEHIND:
            raise BadInput("the shoulder's ray does not point forward (+x of V)")
        if code == STEP_COINCIDE:
            raise BadInput("two markers coincide: a segment has no direction")
        return dirs, FLAG_RAY_MISSED if code == STEP_RAY_MISSED else None

"""Pinhole camera: intrinsics from the field of view, projection to pixels, back-projection to rays.

Frames (DESIGN.md §4): the camera's **optical frame** C has z forward along the optical axis, x
to the right and y down in the image. Its pose is given in the **view frame V** (x forward, y
left, z up): ``rotation`` holds the C axes as columns expressed in V (so ``p_V = R @ p_C +
position``). Projections take points in V; rays come back in V.

Pixels: u to the right, v down, in pixel-index coordinates: the centre of pixel (column i,
row j) is (u, v) = (i, j). The principal point is the image centre, ((W - 1) / 2, (H - 1) / 2),
and the focal lengths follow from the full fields of view: ``fx = (W / 2) / tan(hfov / 2)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.common.errors import BadInput


def _as_points(p: ArrayLike, n: int, what: str) -> NDArray[np.float64]:
    a = np.asarray(p, dtype=float)
    if a.shape[-1:] != (n,):
        raise BadInput(f"{what} must have shape (..., {n}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise BadInput(f"{what} must be finite (got NaN or inf)")
    return a


@dataclass(frozen=True, eq=False)
class Camera:
    """A pinhole camera with its pose in V.

    Attributes
    ----------
    width_px, height_px : int
        Resolution.
    hfov_deg, vfov_deg : float
        Full horizontal and vertical fields of view.
    rotation : ndarray (3, 3)
        Columns: the optical frame's x (image right), y (image down), z (forward) axes in V.
    position_m : ndarray (3,)
        Optical centre in V, metres.
    """

    width_px: int
    height_px: int
    hfov_deg: float
    vfov_deg: float
    rotation: NDArray[np.float64] = field(default_factory=lambda: looking_along_x(0.0))
    position_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        res = f"{self.width_px}x{self.height_px}"
        if int(self.width_px) != self.width_px or int(self.height_px) != self.height_px:
            raise BadInput(f"camera resolution must be integers, got {res}")
        if self.width_px < 1 or self.height_px < 1:
            raise BadInput(f"camera resolution must be positive, got {res}")
        for name in ("hfov_deg", "vfov_deg"):
            fov = float(getattr(self, name))
            if not np.isfinite(fov) or not 0.0 < fov < 180.0:
                raise BadInput(f"{name} must lie strictly between 0 and 180 degrees, got {fov}")
        r = np.asarray(self.rotation, dtype=float)
        if r.shape != (3, 3) or not np.all(np.isfinite(r)):
            raise BadInput(f"camera rotation must be a finite 3x3 matrix, got shape {r.shape}")
        if not np.allclose(r.T @ r, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise BadInput("camera rotation must be a proper rotation matrix (orthonormal, det +1)")
        pos = _as_points(self.position_m, 3, "camera position_m").reshape(3)
        object.__setattr__(self, "rotation", r)
        object.__setattr__(self, "position_m", pos)

    @classmethod
    def looking_forward(
        cls,
        width_px: int,
        height_px: int,
        hfov_deg: float,
        vfov_deg: float,
        position_m: ArrayLike = (0.0, 0.0, 0.0),
        pitch_down_deg: float = 0.0,
    ) -> Camera:
        """A camera at ``position_m`` (in V) looking along +x of V, pitched down (positive)."""
        return cls(width_px, height_px, hfov_deg, vfov_deg, looking_along_x(pitch_down_deg),
                   np.asarray(position_m, dtype=float))

    # --- intrinsics (computed once: the perspective method asks for them every frame) ---------
    @cached_property
    def fx_px(self) -> float:
        return (self.width_px / 2.0) / np.tan(np.radians(self.hfov_deg) / 2.0)

    @cached_property
    def fy_px(self) -> float:
        return (self.height_px / 2.0) / np.tan(np.radians(self.vfov_deg) / 2.0)

    @property
    def cx_px(self) -> float:
        return (self.width_px - 1) / 2.0

    @property
    def cy_px(self) -> float:
        return (self.height_px - 1) / 2.0

    # --- geometry ---------------------------------------------------------------------------
    def to_camera(self, points_v: ArrayLike) -> NDArray[np.float64]:
        """Points in V (..., 3) -> the same points in the optical frame (..., 3)."""
        p = _as_points(points_v, 3, "points")
        return (p - self.position_m) @ self.rotation

    def project(self, points_v: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Points in V (..., 3) -> (pixels (..., 2) as (u, v), depth_m (...) along the axis).

        Points at or behind the camera (depth <= 0) give NaN pixels.
        """
        pc = self.to_camera(points_v)
        z = pc[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.fx_px * pc[..., 0] / z + self.cx_px
            v = self.fy_px * pc[..., 1] / z + self.cy_px
        uv = np.stack([u, v], axis=-1)
        uv[z <= 0] = np.nan
        return uv, z

    def ray(self, uv: ArrayLike) -> NDArray[np.float64]:
        """Pixels (..., 2) -> unit ray directions (..., 3) in V, from ``position_m``."""
        p = _as_points(uv, 2, "pixels")
        dc = np.empty((*p.shape[:-1], 3))
        dc[..., 0] = (p[..., 0] - self.cx_px) / self.fx_px
        dc[..., 1] = (p[..., 1] - self.cy_px) / self.fy_px
        dc[..., 2] = 1.0
        dv = dc @ self.rotation.T
        return dv / np.linalg.norm(dv, axis=-1, keepdims=True)


def looking_along_x(pitch_down_deg: float) -> NDArray[np.float64]:
    """Rotation (columns: optical x, y, z in V) of a camera looking along +x of V, pitched down.

    >>> looking_along_x(0.0).round(6).tolist()
    [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]
    """
    t = np.radians(float(pitch_down_deg))
    c, s = np.cos(t), np.sin(t)
    x_c = [0.0, -1.0, 0.0]  # image right = robot's right
    y_c = [-s, 0.0, -c]  # image down
    z_c = [c, 0.0, -s]  # optical axis, tilted down by the pitch
    return np.array([x_c, y_c, z_c]).T + 0.0

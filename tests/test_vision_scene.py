"""Synthetic camera scenes with exactly known ground truth, for the vision tests.

A demonstrator's right arm (shoulder, elbow, wrist points in V from a known stick figure) is
projected through a `vision.Camera`. Each marker is drawn as a filled disc centred on the
projection of the sphere's centre with the perspective radius ``f * R / depth`` (discs nearer the
camera are drawn last), on a textured low-saturation background with blue, white and black
patches, then converted to YUV422 and optionally given sensor noise. The label mask comes from
the same shapes, so the ground truth is exact.

The helpers live in this test module (collected by pytest for its own checks) and are imported
by the other ``test_vision_*`` modules.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vision.camera import Camera
from vision.frame import YUV422Frame, add_sensor_noise, rgb_to_frame
from vision.stick_figure import rq_to_direction

# class indices of vision.colour_table.DEFAULT_CLASSES
NONE, GREEN, RED, YELLOW, BLUE, WHITE, BLACK = range(7)
MARKER_RGB = {GREEN: (40, 170, 50), RED: (200, 35, 35), YELLOW: (225, 205, 40)}
PATCH_RGB = {BLUE: (35, 60, 190), WHITE: (235, 235, 235), BLACK: (18, 18, 22)}

#: Nao V3.2 top camera, 320x240, 47.8 x 36.8 deg (DESIGN.md §5), at the origin of V.
NAO_CAMERA = Camera.looking_forward(320, 240, 47.8, 36.8)
SHOULDER_M = np.array([1.7, -0.10, 0.0])  # demonstrator's right shoulder, ~1.7 m ahead
UPPER_M, LOWER_M = 0.30, 0.27  # segment lengths, DESIGN.md §5
MARKER_RADIUS_M = 0.035


def arm_points(stick_rad: NDArray, shoulder_m: NDArray = SHOULDER_M) -> NDArray[np.float64]:
    """Stick figure (r1, q1, r2, q2) in radians -> shoulder, elbow, wrist points (3, 3) in V."""
    s = np.asarray(stick_rad, dtype=float)
    d1 = rq_to_direction(s[0:2])
    d2 = rq_to_direction(s[2:4])
    elbow = shoulder_m + UPPER_M * d1
    return np.array([shoulder_m, elbow, elbow + LOWER_M * d2])


@dataclass(frozen=True)
class Scene:
    frame: YUV422Frame
    mask: NDArray[np.uint8]  # class index per pixel
    centres_px: NDArray[np.float64]  # (3, 2) projected marker centres: shoulder, elbow, wrist
    radii_px: NDArray[np.float64]  # (3,)
    points_m: NDArray[np.float64]  # (3, 3) in V


def background(rng: np.random.Generator, h: int, w: int, n_patches: int = 3
               ) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """A smooth low-saturation texture with a few blue/white/black rectangles -> (rgb, mask)."""
    import cv2

    base = rng.uniform(70, 170)
    field = cv2.GaussianBlur(rng.standard_normal((h, w)), (0, 0), 6) * 120 + base
    # a slowly varying tint of up to ~+-12 levels per channel: every frame samples many hues
    small = cv2.GaussianBlur(rng.standard_normal((h // 8, w // 8, 3)), (0, 0), 3)
    tint = cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)
    tint = np.clip(tint * (6.0 / max(tint.std(), 1e-9)), -12.0, 12.0)
    rgb = np.clip(field[:, :, None] + tint + rng.standard_normal((h, w, 1)) * 4, 40, 200)
    mask = np.zeros((h, w), np.uint8)
    for _ in range(n_patches):
        c = int(rng.choice([BLUE, WHITE, BLACK]))
        pw, ph = int(rng.integers(20, 70)), int(rng.integers(15, 50))
        x0, y0 = int(rng.integers(0, w - pw)), int(rng.integers(0, h - ph))
        shade = rng.uniform(0.85, 1.05)
        rgb[y0 : y0 + ph, x0 : x0 + pw] = np.clip(np.array(PATCH_RGB[c]) * shade, 0, 255)
        mask[y0 : y0 + ph, x0 : x0 + pw] = c
    return rgb.astype(np.uint8), mask


def render(
    points_m: NDArray | None,
    rng: np.random.Generator,
    camera: Camera = NAO_CAMERA,
    sigma_y: float = 0.0,
    sigma_uv: float = 0.0,
    n_patches: int = 3,
    radius_m: float = MARKER_RADIUS_M,
    draw: tuple[bool, bool, bool] = (True, True, True),
    flat_background: int | None = None,
) -> Scene:
    """Render the three markers (shoulder green, elbow red, wrist yellow) over a background."""
    h, w = camera.height_px, camera.width_px
    if flat_background is None:
        rgb, mask = background(rng, h, w, n_patches)
    else:
        rgb = np.full((h, w, 3), flat_background, np.uint8)
        mask = np.zeros((h, w), np.uint8)
    rgb = rgb.astype(float)
    centres = np.full((3, 2), np.nan)
    radii = np.full(3, np.nan)
    if points_m is not None:
        uv, depth = camera.project(points_m)
        centres, radii = uv, camera.fx_px * radius_m / depth
        for j in np.argsort(-depth):  # far first: nearer markers occlude
            if not draw[j] or not np.all(np.isfinite(uv[j])):
                continue
            cls = (GREEN, RED, YELLOW)[j]
            r = radii[j]
            u0, u1 = max(int(uv[j, 0] - r) - 1, 0), min(int(uv[j, 0] + r) + 2, w)
            v0, v1 = max(int(uv[j, 1] - r) - 1, 0), min(int(uv[j, 1] + r) + 2, h)
            if u0 >= u1 or v0 >= v1:
                continue
            vv, uu = np.mgrid[v0:v1, u0:u1].astype(float)
            du, dv = uu - uv[j, 0], vv - uv[j, 1]
            inside = du**2 + dv**2 <= r**2
            # simple shading: brighter towards the upper left, like a lit sphere
            shade = 1.05 - 0.25 * np.clip((du + dv) / (2 * r) + 0.5, 0, 1)
            win = rgb[v0:v1, u0:u1]
            win[inside] = np.clip(np.array(MARKER_RGB[cls]) * shade[inside, None], 0, 255)
            mask[v0:v1, u0:u1][inside] = cls
    frame = rgb_to_frame(np.rint(rgb).astype(np.uint8))
    if sigma_y > 0 or sigma_uv > 0:
        frame = add_sensor_noise(frame, rng, sigma_y, sigma_uv)
    return Scene(frame, mask, centres, radii, None if points_m is None else np.asarray(points_m))


def random_stick(rng: np.random.Generator, q_max_deg: float = 45.0) -> NDArray[np.float64]:
    """A random stick figure keeping the arm to the right of the shoulder, in radians."""
    r1 = rng.uniform(-70, 60)
    r2 = r1 + rng.uniform(-20, 80)
    q1, q2 = rng.uniform(-q_max_deg, q_max_deg, size=2)
    return np.radians([r1, q1, r2, q2])


def training_set(seed: int, n: int, sigma: float = 2.0) -> list[Scene]:
    rng = np.random.default_rng(seed)
    return [render(arm_points(random_stick(rng)), rng, sigma_y=sigma, sigma_uv=sigma)
            for _ in range(n)]


# --- checks of the generator itself --------------------------------------------------------------
def test_markers_land_on_their_projected_centres() -> None:
    rng = np.random.default_rng(3)
    sc = render(arm_points(np.radians([0, 0, 0, 0])), rng)
    for j, cls in enumerate((GREEN, RED, YELLOW)):
        vs, us = np.nonzero(sc.mask == cls)
        assert abs(us.mean() - sc.centres_px[j, 0]) < 0.1  # raster quantisation
        assert abs(vs.mean() - sc.centres_px[j, 1]) < 0.1
        assert abs(np.pi * sc.radii_px[j] ** 2 - us.size) < 0.1 * us.size


def test_a_stretched_arm_reads_left_to_right_in_the_image() -> None:
    sc = render(arm_points(np.radians([0, 0, 0, 0])), np.random.default_rng(0))
    # the right arm stretched out to the right: u increases shoulder -> elbow -> wrist
    assert sc.centres_px[0, 0] < sc.centres_px[1, 0] < sc.centres_px[2, 0]
    assert np.allclose(sc.centres_px[:, 1], sc.centres_px[0, 1])

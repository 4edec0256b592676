"""A coherent, seeded demonstration log for the station's views (not a simulation).

Unlike `robotlib.log.synthetic` (random values in every topic), every topic agrees: the
demonstrator draws a scripted figure (`robotlib.motion.figures.make_figure`); the Nao V3.2 top
camera (`nao_top_camera`) sees three marker discs drawn into a noisy YUV422 frame; blobs and
markers are the discs' true ellipses; the perceived stick figure is the true one plus Gaussian
noise after the registration frames; the joint targets are its closed-form inverse
(`robotlib.inverse.closed_form`) and the measured joints follow them with a first-order lag.

    python -m station.demo OUT.mcap [--frames N] [--figure KIND] [--seed S]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from robotlib.inverse.closed_form import ClosedFormInverse
from robotlib.log import CameraFrame, CameraModel, LogWriter, topics
from robotlib.log.synthetic import FPS, nao_top_camera
from robotlib.motion.figures import FIGURES, ArmGeometry, FigureSpec, make_figure
from robotlib.motion.registration import REGISTRATION_FRAMES
from robotlib.robots import load_robot
from vision.colour_table import DEFAULT_CLASSES
from vision.frame import rgb_to_frame
from vision.stick_figure import stick_from_points

SHOULDER_M = np.array([1.7, -0.05, 0.19])  # demonstrator's right shoulder in V, facing +x
MARKER_RADIUS_M = 0.035
_COLOURS = {c.name: c.display_rgb for c in DEFAULT_CLASSES}


def arm_points(figure: str, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The elbow and wrist (each (n, 3), in V) of the demonstrator drawing ``figure`` on the
    board of `robotlib.motion.figures` in n frames."""
    motion = make_figure(FigureSpec(figure, duration_s=(n - 1) / FPS), FPS)
    arm = ArmGeometry()
    elbow = SHOULDER_M + arm.upper_arm_m * motion.upper[:n]
    return elbow, elbow + arm.forearm_m * motion.lower[:n]


def _project(camera: CameraModel, points: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 3) points in V -> (N, 3) (u_px, v_px, depth_m)."""
    rot = camera.rotation()
    p = (points - np.asarray(camera.position_m)) @ rot  # into the optical frame
    z = p[:, 2]
    return np.stack([camera.fx_px * p[:, 0] / z + camera.cx_px,
                     camera.fy_px * p[:, 1] / z + camera.cy_px, z], -1)


def write_demo_log(path: str | Path, n_frames: int = 90, figure: str = "circle",
                   seed: int = 0) -> Path:
    """Write the demonstration log (module docstring) and return its path."""
    rng = np.random.default_rng(seed)
    camera = nao_top_camera()
    w, h = camera.width_px, camera.height_px
    elbow, wrist = arm_points(figure, n_frames)
    shoulder = np.repeat(SHOULDER_M[None], n_frames, axis=0)
    truth = stick_from_points(shoulder, elbow, wrist)
    perceived = truth + rng.normal(0.0, 0.03, truth.shape)
    arm = load_robot("nao").arm("right")
    targets = ClosedFormInverse(arm).solve(perceived).q
    v, u = np.mgrid[0:h, 0:w].astype(float)
    background = np.stack([70 + 40 * v / h, 80 + 30 * u / w, 90 + 0 * u], -1)
    measured = targets[0].copy()
    t0 = 1_000_000_000
    path = Path(path)
    with LogWriter(path, metadata={"scene": f"station demo ({figure})", "seed": str(seed)}) as log:
        for i in range(n_frames):
            t = t0 + round(i * 1e9 / FPS)
            img = background.copy()
            pts = _project(camera, np.stack([shoulder[i], elbow[i], wrist[i]]))
            blobs, markers = [], {}
            for (pu, pv, depth), joint, colour in zip(pts, ("shoulder", "elbow", "wrist"),
                                                      ("green", "red", "yellow"), strict=True):
                r = camera.fx_px * MARKER_RADIUS_M / depth
                cv2.circle(img, (round(pu), round(pv)), max(1, round(r)), _COLOURS[colour], -1)
                area = math.pi * r * r
                blobs.append({"colour": colour, "centre_px": [float(pu), float(pv)],
                              "area_px": area, "orientation_rad": 0.0, "major_px": 2 * r,
                              "minor_px": 2 * r, "bbox_px": [pu - r, pv - r, pu + r, pv + r]})
                markers[joint] = {"u_px": float(pu), "v_px": float(pv), "area_px": area}
            img = np.clip(img + rng.normal(0.0, 3.0, img.shape), 0, 255).astype(np.uint8)
            frame = rgb_to_frame(img)
            log.write(topics.FRAME, CameraFrame(i, camera, frame.to_bytes()).to_message(), t)
            log.write(topics.TRUTH_STICK_FIGURE, {"stick_rad": [float(x) for x in truth[i]]}, t)
            log.write(topics.TRUTH_MARKERS, {"shoulder_m": shoulder[i].tolist(),
                                         "elbow_m": elbow[i].tolist(),
                                         "wrist_m": wrist[i].tolist()}, t)
            log.write(topics.BLOBS, {"frame_seq": i, "blobs": blobs}, t + 1000)
            log.write(topics.MARKERS, {"frame_seq": i, **markers}, t + 2000)
            registering = i < REGISTRATION_FRAMES
            log.write(topics.STICK_FIGURE, {
                "frame_seq": i, "status": "registering" if registering else "ok",
                "stick_rad": None if registering else [float(x) for x in perceived[i]]},
                t + 3000)
            names = list(arm.joint_names)
            log.write(topics.JOINT_TARGETS, {"names": names,
                                               "positions_rad": targets[i].tolist(),
                                               "target_index": i}, t + 4000)
            measured += 0.35 * (targets[i] - measured)
            log.write(topics.JOINT_STATE, {"names": names,
                                             "positions_rad": measured.tolist()}, t + 5000)
            log.write(topics.CONTROLLER_STATE, {"state": "tracking", "target_index": i}, t + 6000)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m station.demo",
                                 description="write a coherent demonstration log")
    ap.add_argument("out")
    ap.add_argument("--frames", type=int, default=90)
    ap.add_argument("--figure", default="circle", choices=FIGURES)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    print(write_demo_log(args.out, args.frames, args.figure, args.seed))
    return 0


if __name__ == "__main__":
    sys.exit(main())

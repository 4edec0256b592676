"""Export a perception log as an MCAP file that Foxglove and Lichtblick show without plugins.

The native log (logs/README.md) uses private records; `export_foxglove` writes a second file
whose channels use Foxglove's well-known message schemas (`SCHEMAS`), JSON-encoded (bytes as
base64), each carrying a JSON Schema of the fields written. The conversion is a table,
`CONVERTERS`: source topic -> function(message, context) -> exported messages (the table of
what goes where is beside it); a topic added to the log later slots in with one entry there
(`register`). The output is written beside OUT and renamed into place when complete; OUT must
not exist, and nothing is written through a symlink, device or FIFO.
"""

from __future__ import annotations

import base64
import copy
import json
import math
import os
import stat
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robotlib.common.errors import BadInput
from robotlib.log import topics
from robotlib.log.reader import LogReader

PROFILE = ""  # a plain MCAP file: Foxglove needs no profile for JSON channels
LIBRARY = "robotlib.log.foxglove/1"
VIEW_FRAME = "view"
CAMERA_FRAME = "camera"
DEFAULT_SHOULDER_M = (1.8, -0.2, 0.2)  # a demonstrator's right shoulder in V (default scene)
NOMINAL_LENGTHS_M = (0.30, 0.27)  # the demonstrator puppet's upper arm and forearm
IMAGE_FORMATS = ("raw", "jpeg", "png")

# --- the JSON Schemas of what is written (Foxglove's field layout; our own text) ------------

_INT: dict[str, Any] = {"type": "integer"}
_NUM: dict[str, Any] = {"type": "number"}
_STR: dict[str, Any] = {"type": "string"}
_BOOL: dict[str, Any] = {"type": "boolean"}
_BYTES: dict[str, Any] = {"type": "string", "contentEncoding": "base64"}


def _obj(**props: dict[str, Any]) -> dict[str, Any]:
    return {"type": "object", "properties": props}


def _arr(items: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": items}


_TIME = _obj(sec=_INT, nsec=_INT)
_VEC3 = _obj(x=_NUM, y=_NUM, z=_NUM)
_QUAT = _obj(x=_NUM, y=_NUM, z=_NUM, w=_NUM)
_POSE = _obj(position=_VEC3, orientation=_QUAT)
_COLOR = _obj(r=_NUM, g=_NUM, b=_NUM, a=_NUM)
_POINT2 = _obj(x=_NUM, y=_NUM)
_KV = _obj(key=_STR, value=_STR)
_LINE = _obj(type=_INT, pose=_POSE, thickness=_NUM, scale_invariant=_BOOL, points=_arr(_VEC3),
             color=_COLOR, colors=_arr(_COLOR), indices=_arr(_INT))
_SPHERE = _obj(pose=_POSE, size=_VEC3, color=_COLOR)
_CUBE = _obj(pose=_POSE, size=_VEC3, color=_COLOR)
_TEXT3 = _obj(pose=_POSE, billboard=_BOOL, font_size=_NUM, scale_invariant=_BOOL, color=_COLOR,
              text=_STR)
_ENTITY = _obj(timestamp=_TIME, frame_id=_STR, id=_STR, lifetime=_TIME, frame_locked=_BOOL,
               metadata=_arr(_KV), arrows=_arr(_obj()), cubes=_arr(_CUBE),
               spheres=_arr(_SPHERE), cylinders=_arr(_obj()), lines=_arr(_LINE),
               triangles=_arr(_obj()), texts=_arr(_TEXT3), models=_arr(_obj()))
_DELETION = _obj(timestamp=_TIME, type=_INT, id=_STR)
_ANGLES = {"type": "object", "additionalProperties": _NUM}

SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.RawImage": _obj(timestamp=_TIME, frame_id=_STR, width=_INT, height=_INT,
                              encoding=_STR, step=_INT, data=_BYTES),
    "foxglove.CompressedImage": _obj(timestamp=_TIME, frame_id=_STR, data=_BYTES, format=_STR),
    "foxglove.CameraCalibration": _obj(timestamp=_TIME, frame_id=_STR, width=_INT, height=_INT,
                                       distortion_model=_STR, D=_arr(_NUM), K=_arr(_NUM),
                                       R=_arr(_NUM), P=_arr(_NUM)),
    "foxglove.FrameTransforms": _obj(transforms=_arr(_obj(
        timestamp=_TIME, parent_frame_id=_STR, child_frame_id=_STR, translation=_VEC3,
        rotation=_QUAT))),
    "foxglove.ImageAnnotations": _obj(
        circles=_arr(_obj(timestamp=_TIME, position=_POINT2, diameter=_NUM, thickness=_NUM,
                          fill_color=_COLOR, outline_color=_COLOR)),
        points=_arr(_obj(timestamp=_TIME, type=_INT, points=_arr(_POINT2),
                         outline_color=_COLOR, outline_colors=_arr(_COLOR), fill_color=_COLOR,
                         thickness=_NUM)),
        texts=_arr(_obj(timestamp=_TIME, position=_POINT2, text=_STR, font_size=_NUM,
                        text_color=_COLOR, background_color=_COLOR))),
    "foxglove.SceneUpdate": _obj(deletions=_arr(_DELETION), entities=_arr(_ENTITY)),
    "foxglove.Log": _obj(timestamp=_TIME, level=_INT, message=_STR, name=_STR, file=_STR,
                         line=_INT),
    "imitation.JointsPlot": _obj(timestamp=_TIME, positions_deg=_ANGLES, positions_rad=_ANGLES,
                                 target_index=_INT),
    "imitation.StickFigurePlot": _obj(timestamp=_TIME, status=_STR, angles_deg=_ANGLES,
                                      angles_rad=_ANGLES),
    "imitation.Metrics": {"type": "object", "description": "the run's metrics.json"},
    "imitation.PenPlot": _obj(timestamp=_TIME, force_n=_NUM, compression_mm=_NUM,
                              penetration_mm=_NUM, down=_BOOL),
}
for _name, _schema in SCHEMAS.items():
    _schema["title"] = _name

# --- what is written ------------------------------------------------------------------------


@dataclass(frozen=True)
class Out:
    """One exported message: topic, schema name (a key of `SCHEMAS`), log time, JSON data."""

    topic: str
    schema: str
    log_time_ns: int
    data: dict[str, Any]


@dataclass
class Context:
    """What the converters remember between messages (one export)."""

    robot: str = "nao"
    images: str = "raw"
    camera_pose: tuple[float, ...] | None = None
    shoulder_m: tuple[float, float, float] | None = None
    lengths_m: tuple[float, float] | None = None
    controller: tuple[str, str] | None = None
    arm: Any = None
    counts: dict[str, int] = field(default_factory=dict)
    ink: list[list[float]] = field(default_factory=list)  # pen-down points so far, in V


# What goes where:
#
# ========================  ==========================  ===================================
# source topic              exported topic              schema
# ========================  ==========================  ===================================
# /camera/frame             /camera/image               foxglove.RawImage (yuyv), or
#                                                       foxglove.CompressedImage (jpeg, png)
#                           /camera/calibration         foxglove.CameraCalibration
#                           /tf                         foxglove.FrameTransforms (view ->
#                                                       camera, when the camera pose changes)
# /vision/blobs             /camera/blobs               foxglove.ImageAnnotations (ellipses)
# /vision/markers           /camera/markers             foxglove.ImageAnnotations (S, E, W)
# /vision/stick_figure      /scene/perceived            foxglove.SceneUpdate
#                           /plot/stick_figure          imitation.StickFigurePlot
# /truth/stick_figure       /plot/truth_stick_figure    imitation.StickFigurePlot
# /truth/markers            /scene/true                 foxglove.SceneUpdate
# /robot/joint_state        /scene/robot                foxglove.SceneUpdate (forward model)
#                           /plot/joint_state           imitation.JointsPlot
# /robot/joint_targets      /plot/joint_targets         imitation.JointsPlot
# /truth/joints             /plot/truth_joints          imitation.JointsPlot
# /controller/state         /log                        foxglove.Log (when it changes)
# metrics.json (optional)   /metrics                    imitation.Metrics (at the log's end)
# ========================  ==========================  ===================================

# Frames: ``view`` is the view frame V (DESIGN.md §4; the robot's torso frame, x forward, y
# left, z up) and the scenes' frame; ``camera`` is the camera's optical frame (x right, y
# down, z forward) placed by the camera model each frame carries. Image annotations are in
# Foxglove's pixel convention (0, 0 is the top-left *corner*), ours plus half a pixel. The
# stick figures are drawn where they are: the true arm at its true marker centres, the robot's
# arm from its forward model (`robotlib.robots.load_robot(name).arm("right").points(q)`, the
# robot named by the log's ``imitation_config`` metadata unless given), and the perceived
# figure, which is only directions, from the true shoulder with the true segment lengths (or,
# without ground truth, from `DEFAULT_SHOULDER_M` with the demonstrator's nominal lengths).
# Plot records hold angles by name, in degrees and radians, so that Foxglove's Plot panel
# takes e.g. ``/plot/joint_state.positions_deg.RShoulderPitch``.

Converter = Callable[[dict[str, Any], int, Context], list[Out]]
CONVERTERS: dict[str, list[Converter]] = {}


def register(topic: str) -> Callable[[Converter], Converter]:
    """Add a converter for a source topic (several may convert the same one)."""
    topics.topic(topic)

    def deco(fn: Converter) -> Converter:
        CONVERTERS.setdefault(topic, []).append(fn)
        return fn

    return deco


def stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _colour(rgb: Iterable[float], a: float = 1.0) -> dict[str, float]:
    r, g, b = (float(c) / 255.0 for c in rgb)
    return {"r": r, "g": g, "b": b, "a": a}


_MARKER_RGB = {"green": (0, 200, 0), "red": (230, 0, 0), "yellow": (250, 220, 0),
               "blue": (0, 80, 255), "white": (255, 255, 255), "black": (0, 0, 0)}
_FIGURE_RGB = {"perceived": (220, 60, 0), "true": (0, 150, 0), "robot": (30, 60, 220)}
_IDENTITY_POSE = {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                  "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}


def _vec(p: Iterable[float]) -> dict[str, float]:
    x, y, z = (float(c) for c in p)
    return {"x": x, "y": y, "z": z}


# --- the camera -----------------------------------------------------------------------------

@register(topics.FRAME)
def _image(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    w, h, raw = m["width_px"], m["height_px"], bytes(m["data"])
    if ctx.images == "raw":
        return [Out("/camera/image", "foxglove.RawImage", t, {
            "timestamp": stamp(t), "frame_id": CAMERA_FRAME, "width": w, "height": h,
            "encoding": "yuyv", "step": 2 * w, "data": base64.b64encode(raw).decode()})]
    import cv2

    from vision.frame import YUV422Frame

    rgb = YUV422Frame.from_bytes(raw, w, h).to_rgb()
    ok, buf = cv2.imencode("." + ctx.images, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise BadInput(f"cannot encode a frame as {ctx.images}")
    return [Out("/camera/image", "foxglove.CompressedImage", t, {
        "timestamp": stamp(t), "frame_id": CAMERA_FRAME, "format": ctx.images,
        "data": base64.b64encode(buf.tobytes()).decode()})]


@register(topics.FRAME)
def _camera(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    c = m["camera"]
    fx, fy, cx, cy = (float(c[k]) for k in ("fx_px", "fy_px", "cx_px", "cy_px"))
    # Foxglove's principal point is in corner coordinates (0, 0 = the top-left pixel's corner)
    cx, cy = cx + 0.5, cy + 0.5
    out = [Out("/camera/calibration", "foxglove.CameraCalibration", t, {
        "timestamp": stamp(t), "frame_id": CAMERA_FRAME, "width": c["width_px"],
        "height": c["height_px"], "distortion_model": "", "D": [],
        "K": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
        "R": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        "P": [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]})]
    pose = (*map(float, c["position_m"]), *map(float, c["orientation_xyzw"]))
    if pose != ctx.camera_pose:
        ctx.camera_pose = pose
        x, y, z, qx, qy, qz, qw = pose
        out.append(Out("/tf", "foxglove.FrameTransforms", t, {"transforms": [{
            "timestamp": stamp(t), "parent_frame_id": VIEW_FRAME,
            "child_frame_id": CAMERA_FRAME, "translation": {"x": x, "y": y, "z": z},
            "rotation": {"x": qx, "y": qy, "z": qz, "w": qw}}]}))
    return out


# --- image annotations ----------------------------------------------------------------------

def _ellipse(centre: list[float], major: float, minor: float, angle: float,
             n: int = 24) -> list[dict[str, float]]:
    """An ellipse (pixel-index coordinates, v down, angle counter-clockwise on screen) as a
    polygon in Foxglove's corner coordinates."""
    a, b = max(major, 1.0) / 2, max(minor, 1.0) / 2
    s = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    du = a * np.cos(s) * math.cos(angle) - b * np.sin(s) * math.sin(angle)
    dv = -(a * np.cos(s) * math.sin(angle) + b * np.sin(s) * math.cos(angle))
    return [{"x": float(centre[0] + x + 0.5), "y": float(centre[1] + y + 0.5)}
            for x, y in zip(du, dv, strict=True)]


@register(topics.BLOBS)
def _blobs(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    points, texts = [], []
    for b in m["blobs"]:
        rgb = _MARKER_RGB.get(b["colour"], (255, 0, 255))
        points.append({"timestamp": stamp(t), "type": 2,  # LINE_LOOP
                       "points": _ellipse(b["centre_px"], b["major_px"], b["minor_px"],
                                          b["orientation_rad"]),
                       "outline_color": _colour(rgb), "outline_colors": [],
                       "fill_color": _colour(rgb, 0.25), "thickness": 1.5})
        texts.append({"timestamp": stamp(t),
                      "position": {"x": float(b["centre_px"][0]) + 0.5 + b["major_px"] / 2,
                                   "y": float(b["centre_px"][1]) + 0.5},
                      "text": f"{b['colour']} {b['area_px']:.0f} px", "font_size": 9.0,
                      "text_color": _colour((255, 255, 255)),
                      "background_color": _colour((0, 0, 0), 0.5)})
    return [Out("/camera/blobs", "foxglove.ImageAnnotations", t,
                {"circles": [], "points": points, "texts": texts})]


@register(topics.MARKERS)
def _markers(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    circles, texts = [], []
    for joint, letter in (("shoulder", "S"), ("elbow", "E"), ("wrist", "W")):
        mk = m.get(joint)
        if mk is None:
            continue
        x, y = float(mk["u_px"]) + 0.5, float(mk["v_px"]) + 0.5
        circles.append({"timestamp": stamp(t), "position": {"x": x, "y": y}, "diameter": 6.0,
                        "thickness": 2.0, "fill_color": _colour((255, 255, 255), 0.0),
                        "outline_color": _colour((255, 255, 255))})
        texts.append({"timestamp": stamp(t), "position": {"x": x + 5, "y": y - 5},
                      "text": letter, "font_size": 12.0,
                      "text_color": _colour((255, 255, 255)),
                      "background_color": _colour((0, 0, 0), 0.6)})
    return [Out("/camera/markers", "foxglove.ImageAnnotations", t,
                {"circles": circles, "points": [], "texts": texts})]


# --- stick figures in the scene -------------------------------------------------------------

def _figure_entity(name: str, pts: list[Iterable[float]], t: int, label: str) -> dict[str, Any]:
    rgb = _FIGURE_RGB[name]
    p3 = [_vec(p) for p in pts]
    return {
        "timestamp": stamp(t), "frame_id": VIEW_FRAME, "id": name,
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False,
        "metadata": [{"key": "figure", "value": name}],
        "arrows": [], "cubes": [], "cylinders": [], "triangles": [], "models": [],
        "spheres": [{"pose": {"position": p, "orientation": _IDENTITY_POSE["orientation"]},
                     "size": {"x": 0.04, "y": 0.04, "z": 0.04}, "color": _colour(rgb)}
                    for p in p3],
        "lines": [{"type": 0, "pose": _IDENTITY_POSE, "thickness": 0.015,
                   "scale_invariant": False, "points": p3, "color": _colour(rgb),
                   "colors": [], "indices": []}],
        "texts": [{"pose": {"position": {**p3[0], "z": p3[0]["z"] + 0.08},
                            "orientation": _IDENTITY_POSE["orientation"]},
                   "billboard": True, "font_size": 14.0, "scale_invariant": True,
                   "color": _colour(rgb), "text": label}],
    }


def _scene(topic: str, name: str, t: int, pts: list[Iterable[float]] | None,
           label: str) -> Out:
    if pts is None:
        return Out(topic, "foxglove.SceneUpdate", t, {
            "deletions": [{"timestamp": stamp(t), "type": 0, "id": name}], "entities": []})
    return Out(topic, "foxglove.SceneUpdate", t, {
        "deletions": [], "entities": [_figure_entity(name, pts, t, label)]})


def _angles(stick: list[float] | None) -> tuple[dict[str, float], dict[str, float]]:
    if stick is None:
        return {}, {}
    keys = ("r1", "q1", "r2", "q2")
    return ({k: math.degrees(v) for k, v in zip(keys, stick, strict=True)},
            {k: float(v) for k, v in zip(keys, stick, strict=True)})


@register(topics.STICK_FIGURE)
def _perceived(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    from vision.stick_figure import stick_directions

    s = m["stick_rad"]
    deg, rad = _angles(s)
    out = [Out("/plot/stick_figure", "imitation.StickFigurePlot", t, {
        "timestamp": stamp(t), "status": m["status"], "angles_deg": deg, "angles_rad": rad})]
    pts = None
    if s is not None:
        d = stick_directions(np.asarray(s, float))
        shoulder = np.asarray(ctx.shoulder_m or DEFAULT_SHOULDER_M, float)
        l1, l2 = ctx.lengths_m or NOMINAL_LENGTHS_M
        elbow = shoulder + l1 * d[0]
        pts = [shoulder, elbow, elbow + l2 * d[1]]
    out.append(_scene("/scene/perceived", "perceived", t, pts, f"perceived ({m['status']})"))
    return out


@register(topics.TRUTH_STICK_FIGURE)
def _truth_stick(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    deg, rad = _angles(m["stick_rad"])
    return [Out("/plot/truth_stick_figure", "imitation.StickFigurePlot", t, {
        "timestamp": stamp(t), "status": "true", "angles_deg": deg, "angles_rad": rad})]


@register(topics.TRUTH_MARKERS)
def _true_arm(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    s, e, w = (np.asarray(m[k], float) for k in ("shoulder_m", "elbow_m", "wrist_m"))
    ctx.shoulder_m = (float(s[0]), float(s[1]), float(s[2]))
    ctx.lengths_m = (float(np.linalg.norm(e - s)), float(np.linalg.norm(w - e)))
    return [_scene("/scene/true", "true", t, [s, e, w], "true")]


def _joints(topic: str, m: dict[str, Any], t: int) -> Out:
    names, pos = m["names"], m["positions_rad"]
    data: dict[str, Any] = {
        "timestamp": stamp(t),
        "positions_deg": {n: math.degrees(v) for n, v in zip(names, pos, strict=True)},
        "positions_rad": {n: float(v) for n, v in zip(names, pos, strict=True)}}
    if "target_index" in m:
        data["target_index"] = m["target_index"]
    schema = "imitation.JointsPlot"
    return Out(topic, schema, t, data)


@register(topics.JOINT_STATE)
def _robot_arm(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    out = [_joints("/plot/joint_state", m, t)]
    if ctx.arm is None:
        from robotlib.robots import load_robot

        ctx.arm = load_robot(ctx.robot).arm("right")
    names = list(m["names"])
    try:
        q = [m["positions_rad"][names.index(j)] for j in ctx.arm.joint_names]
    except ValueError:
        return out  # not this arm's joints
    p = ctx.arm.points(np.asarray(q, float))
    out.append(_scene("/scene/robot", "robot", t, [p["shoulder"], p["elbow"], p["wrist"]],
                      f"robot ({ctx.robot})"))
    return out


# --- the pen, the board and the ink ---------------------------------------------------------

BOARD_THICKNESS_M = 0.01
INK_LINE_M = 0.0015


def _board_point(board: dict[str, Any], u: float, v: float, depth: float = 0.0) -> list[float]:
    """A point of the board (u right, v up the board, depth behind the surface) in the view
    frame; a log from before the tilt has none (a vertical board)."""
    c, s_ = math.cos(board["yaw_rad"]), math.sin(board["yaw_rad"])
    tilt = float(board.get("tilt_rad", 0.0))
    ct, st = math.cos(tilt), math.sin(tilt)
    into, right, up = (c * ct, s_ * ct, -st), (s_, -c, 0.0), (c * st, s_ * st, ct)
    x, y, z = board["centre_m"]
    return [p + depth * a + u * b + v * e
            for p, a, b, e in zip((x, y, z), into, right, up, strict=True)]


def _board_orientation(board: dict[str, Any]) -> dict[str, float]:
    """The board box's quaternion: its yaw about z, then its tilt about its own y."""
    hy, ht = 0.5 * float(board["yaw_rad"]), 0.5 * float(board.get("tilt_rad", 0.0))
    return {"x": -math.sin(hy) * math.sin(ht), "y": math.cos(hy) * math.sin(ht),
            "z": math.sin(hy) * math.cos(ht), "w": math.cos(hy) * math.cos(ht)}


@register(topics.PEN)
def _pen(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    """The board as a thin white box, the ink so far as a line strip on its surface, and the
    pen's force as a plot (one sample per control step: the step's strongest)."""
    board = m["board"]
    for smp in m["samples"]:
        if smp["down"]:
            ctx.ink.append(_board_point(board, smp["u_m"], smp["v_m"], -0.0005))
    quat = _board_orientation(board)
    w, h = board["size_m"]
    entity = {
        "timestamp": stamp(t), "frame_id": VIEW_FRAME, "id": "board",
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False,
        "metadata": [{"key": "ink_points", "value": str(len(ctx.ink))}],
        "arrows": [], "cylinders": [], "triangles": [], "models": [], "spheres": [],
        "cubes": [{"pose": {"position": _vec(_board_point(board, 0.0, 0.0,
                                                          BOARD_THICKNESS_M / 2)),
                            "orientation": quat},
                   "size": {"x": BOARD_THICKNESS_M, "y": float(w), "z": float(h)},
                   "color": _colour((250, 250, 246))}],
        "lines": [] if len(ctx.ink) < 2 else [{
            "type": 0, "pose": _IDENTITY_POSE, "thickness": INK_LINE_M,
            "scale_invariant": False, "points": [_vec(p) for p in ctx.ink],
            "color": _colour((20, 30, 110)), "colors": [], "indices": []}],
        "texts": [],
    }
    out = [Out("/scene/board", "foxglove.SceneUpdate", t, {"deletions": [],
                                                          "entities": [entity]})]
    if m["samples"]:
        top = max(m["samples"], key=lambda smp: smp["force_n"])
        out.append(Out("/plot/pen", "imitation.PenPlot", t, {
            "timestamp": stamp(t), "force_n": float(top["force_n"]),
            "compression_mm": 1e3 * float(top["compression_m"]),
            "penetration_mm": 1e3 * float(top["penetration_m"]), "down": bool(top["down"])}))
    return out


@register(topics.JOINT_TARGETS)
def _targets(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    return [_joints("/plot/joint_targets", m, t)]


@register(topics.TRUTH_JOINTS)
def _truth_joints(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    return [_joints("/plot/truth_joints", m, t)]


@register(topics.CONTROLLER_STATE)
def _controller(m: dict[str, Any], t: int, ctx: Context) -> list[Out]:
    key = (m["state"], m.get("detail", ""))
    if key == ctx.controller:
        return []
    ctx.controller = key
    text = m["state"] + (f" ({key[1]})" if key[1] else "")
    if "target_index" in m:
        text += f", target {m['target_index']}"
    return [Out("/log", "foxglove.Log", t, {"timestamp": stamp(t), "level": 2, "message": text,
                                            "name": "controller", "file": "", "line": 0})]


# --- the export -----------------------------------------------------------------------------

@dataclass(frozen=True)
class ExportResult:
    path: Path
    n_in: int
    n_out: int
    by_topic: dict[str, int]
    bytes: int
    recovered: str | None


def _check_out(out: Path, src: Path) -> None:
    try:
        st = out.lstat()
    except FileNotFoundError:
        st = None
    if st is not None:
        kind = "a regular file" if stat.S_ISREG(st.st_mode) else "not a regular file"
        raise BadInput(f"{out} exists ({kind}); refusing to write over it")
    if not out.parent.is_dir():
        raise BadInput(f"folder {out.parent} does not exist")
    if out.resolve() == src.resolve():
        raise BadInput("the export never writes over its input")


def channel_schema(first: Out) -> dict[str, Any]:
    """The schema a channel is registered with: `SCHEMAS`' one, with the angle maps of a plot
    record naming the keys of the channel's first message (the joint names), so that a viewer
    offers them for plotting."""
    schema = SCHEMAS[first.schema]
    maps = [k for k, v in schema.get("properties", {}).items() if v is _ANGLES]
    if not maps:
        return schema
    out = copy.deepcopy(schema)
    for k in maps:
        names = list(first.data.get(k) or {})
        out["properties"][k] = {**_ANGLES, "properties": {n: _NUM for n in names}}
    return out


def robot_of(metadata: dict[str, str]) -> str:
    """The robot a log's run used (its ``imitation_config``), "nao" if it does not say."""
    raw = metadata.get("imitation_config")
    if raw:
        try:
            cfg = json.loads(raw)
        except (json.JSONDecodeError, RecursionError):
            return "nao"
        if isinstance(cfg, dict) and isinstance(cfg.get("robot"), str):
            return str(cfg["robot"])
    return "nao"


def find_metrics(log: Path) -> Path | None:
    """``LOG.metrics.json`` (the sample logs) or ``metrics.json`` beside ``perception.mcap``
    (a run's folder)."""
    for p in (log.with_suffix(".metrics.json"), log.parent / "metrics.json"):
        if p.is_file() and (p.name != "metrics.json" or log.name == "perception.mcap"):
            return p
    return None


def _load_metrics(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(), parse_constant=lambda c: None)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise BadInput(f"metrics {path}: not a readable JSON file ({type(exc).__name__})") \
            from None
    if not isinstance(data, dict):
        raise BadInput(f"metrics {path}: a JSON object was expected")
    return data


def export_foxglove(src: str | os.PathLike[str], out: str | os.PathLike[str], *,
                    images: str = "raw", metrics: str | os.PathLike[str] | None = None,
                    robot: str | None = None, partial: bool = False,
                    chunk_bytes: int = 4 * 1024 * 1024) -> ExportResult:
    """Write the Foxglove export of the log ``src`` to ``out`` (channels: `CONVERTERS`).

    ``metrics`` is a metrics.json to add (default: the one `find_metrics` finds, if any).
    A damaged (recovered) log is BadInput unless ``partial``, which exports what is readable.
    """
    from mcap.writer import CompressionType, Writer

    src, out = Path(src), Path(out)
    if images not in IMAGE_FORMATS:
        raise BadInput(f"images must be one of {', '.join(IMAGE_FORMATS)}, got {images!r}")
    _check_out(out, src)
    try:
        reader = LogReader(src)
    except OSError as exc:
        raise BadInput(f"cannot read log {src}: {exc.strerror or exc}") from None
    with reader:
        info = reader.info
        recovered = info.recovery.describe() if info.recovery is not None else None
        if recovered and not partial:
            raise BadInput(f"{src} is damaged ({recovered}); export what is readable with "
                           "--partial")
        metrics_path = Path(metrics) if metrics is not None else find_metrics(src)
        metrics_data = _load_metrics(metrics_path) if metrics_path is not None else None
        if robot is None:
            robot = robot_of(info.metadata)
        from robotlib.robots import load_robot

        load_robot(robot)  # an unknown robot is BadInput before anything is written
        ctx = Context(robot=robot, images=images)
        tmp = out.with_name(f".{out.name}.part-{os.getpid()}")
        flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
        try:
            fd = os.open(tmp, flags, 0o644)
        except OSError as exc:
            raise BadInput(f"cannot write {out}: {exc.strerror or exc}") from None
        n_in = 0
        by_topic: dict[str, int] = {}
        last_ns = info.start_ns or 0
        try:
            with os.fdopen(fd, "wb") as f:
                writer = Writer(f, chunk_size=chunk_bytes, compression=CompressionType.ZSTD)
                writer.start(profile=PROFILE, library=LIBRARY)
                meta = {k: v for k, v in info.metadata.items()}
                meta.update({"exported_from": src.name, "images": images})
                if recovered:
                    meta["source_recovered"] = recovered
                writer.add_metadata("imitation-export", meta)
                schema_ids: dict[str, int] = {}
                channel_ids: dict[str, int] = {}

                def emit(o: Out) -> None:
                    if o.topic not in channel_ids:
                        text = json.dumps(channel_schema(o), sort_keys=True).encode()
                        key = o.schema + text.decode()
                        if key not in schema_ids:
                            schema_ids[key] = writer.register_schema(o.schema, "jsonschema",
                                                                     text)
                        channel_ids[o.topic] = writer.register_channel(
                            o.topic, "json", schema_ids[key])
                    data = json.dumps(o.data, allow_nan=False, separators=(",", ":")).encode()
                    writer.add_message(channel_ids[o.topic], o.log_time_ns, data, o.log_time_ns,
                                       by_topic.get(o.topic, 0))
                    by_topic[o.topic] = by_topic.get(o.topic, 0) + 1

                for m in reader.messages():
                    n_in += 1
                    last_ns = m.log_time_ns
                    for conv in CONVERTERS.get(m.topic, ()):
                        for o in conv(m.data, m.log_time_ns, ctx):
                            emit(o)
                if metrics_data is not None:
                    emit(Out("/metrics", "imitation.Metrics", last_ns, metrics_data))
                writer.finish()
            size = tmp.stat().st_size
            _check_out(out, src)  # nothing was put there meanwhile
            os.replace(tmp, out)
        except ValueError as exc:  # a non-finite number in the source (the reader forbids it)
            raise BadInput(f"{src}: {exc}") from None
        finally:
            tmp.unlink(missing_ok=True)
    return ExportResult(out, n_in, sum(by_topic.values()), by_topic, size, recovered)


__all__ = ["CONVERTERS", "Context", "ExportResult", "Out", "SCHEMAS", "export_foxglove",
           "find_metrics", "register", "robot_of", "stamp"]

"""The perception log's topics, in one table: each topic's name, the record its messages
carry, its message encoding and its JSON Schema (DESIGN.md §10; logs/README.md).

Every module that writes, publishes, reads or shows messages names a topic through the
constants here (`FRAME`, `BLOBS`, ...), never by a string literal: tests/test_architecture.py
fails on a topic literal outside this module. The writer gives channel ids in the table's
order, so new topics go at the end.

Units and frames: metres, radians, the view frame V of DESIGN.md §4 (x forward, y left, z up),
pixel coordinates u right / v down with pixel centres at integer coordinates.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from robotlib.common.errors import BadInput

FRAME = "/camera/frame"
BLOBS = "/vision/blobs"
MARKERS = "/vision/markers"
STICK_FIGURE = "/vision/stick_figure"
JOINT_STATE = "/robot/joint_state"
JOINT_TARGETS = "/robot/joint_targets"
CONTROLLER_STATE = "/controller/state"
TRUTH_JOINTS = "/truth/joints"
TRUTH_MARKERS = "/truth/markers"
TRUTH_STICK_FIGURE = "/truth/stick_figure"
PEN = "/robot/pen"

SCHEMA_ENCODING = "jsonschema"
JSON_ENCODING = "json"
FRAME_ENCODING = "x-imitation-frame"  # uint32 LE header length, JSON header, raw bytes

_NUM: dict[str, Any] = {"type": "number"}
_COUNT: dict[str, Any] = {"type": "integer", "minimum": 0}


def _vec(n: int) -> dict[str, Any]:
    return {"type": "array", "items": _NUM, "minItems": n, "maxItems": n}


_NAMES: dict[str, Any] = {"type": "array", "items": {"type": "string", "minLength": 1}}
_NUMS: dict[str, Any] = {"type": "array", "items": _NUM}

CAMERA_SCHEMA: dict[str, Any] = {
    "type": "object",
    "description": "Pinhole model; the optical frame is x along u, y along v, z along the axis.",
    "required": ["name", "width_px", "height_px", "hfov_rad", "vfov_rad",
                 "fx_px", "fy_px", "cx_px", "cy_px", "position_m", "orientation_xyzw"],
    "properties": {
        "name": {"type": "string"},
        "width_px": {"type": "integer", "minimum": 1},
        "height_px": {"type": "integer", "minimum": 1},
        "hfov_rad": _NUM, "vfov_rad": _NUM,
        "fx_px": _NUM, "fy_px": _NUM, "cx_px": _NUM, "cy_px": _NUM,
        "position_m": {**_vec(3), "description": "optical centre in V"},
        "orientation_xyzw": {**_vec(4), "description": "optical frame -> V, quaternion x,y,z,w"},
    },
}

_MARKER_PX: dict[str, Any] = {
    "type": ["object", "null"],
    "description": "null when the marker is not seen (occluded)",
    "required": ["u_px", "v_px", "area_px"],
    "properties": {"u_px": _NUM, "v_px": _NUM, "area_px": _NUM},
}

_SCHEMAS: dict[str, dict[str, Any]] = {
    FRAME: {
        "title": "imitation.CameraFrame",
        "description": "Header of a YUV422 (YUYV) frame; the data_bytes raw bytes follow it.",
        "type": "object",
        "required": ["seq", "width_px", "height_px", "encoding", "data_bytes", "camera"],
        "properties": {
            "seq": _COUNT,
            "width_px": {"type": "integer", "minimum": 2},
            "height_px": {"type": "integer", "minimum": 1},
            "encoding": {"type": "string", "enum": ["yuyv"]},
            "data_bytes": _COUNT,
            "camera": CAMERA_SCHEMA,
        },
    },
    BLOBS: {
        "title": "imitation.Blobs",
        "type": "object",
        "required": ["frame_seq", "blobs"],
        "properties": {
            "frame_seq": _COUNT,
            "blobs": {"type": "array", "items": {
                "type": "object",
                "required": ["colour", "centre_px", "area_px", "orientation_rad",
                             "major_px", "minor_px", "bbox_px"],
                "properties": {
                    "colour": {"type": "string", "minLength": 1},
                    "centre_px": _vec(2), "area_px": _NUM, "orientation_rad": _NUM,
                    "major_px": _NUM, "minor_px": _NUM,
                    "bbox_px": {**_vec(4), "description": "u_min, v_min, u_max, v_max"},
                },
            }},
        },
    },
    MARKERS: {
        "title": "imitation.Markers",
        "type": "object",
        "required": ["frame_seq", "shoulder", "elbow", "wrist"],
        "properties": {"frame_seq": _COUNT, "shoulder": _MARKER_PX, "elbow": _MARKER_PX,
                       "wrist": _MARKER_PX},
    },
    STICK_FIGURE: {
        "title": "imitation.StickFigure",
        "type": "object",
        "required": ["frame_seq", "status", "stick_rad"],
        "properties": {
            "frame_seq": _COUNT,
            "status": {"type": "string", "minLength": 1,
                       "description": "e.g. ok, registering, occluded, singular"},
            "stick_rad": {**_vec(4), "type": ["array", "null"],
                          "description": "r1, q1, r2, q2 (DESIGN.md §4); null if none"},
        },
    },
    JOINT_STATE: {
        "title": "imitation.JointState",
        "type": "object",
        "required": ["names", "positions_rad"],
        "properties": {"names": _NAMES, "positions_rad": _NUMS, "velocities_rad_s": _NUMS},
    },
    JOINT_TARGETS: {
        "title": "imitation.JointTargets",
        "type": "object",
        "required": ["names", "positions_rad"],
        "properties": {"names": _NAMES, "positions_rad": _NUMS,
                       "target_index": _COUNT},
    },
    CONTROLLER_STATE: {
        "title": "imitation.ControllerState",
        "type": "object",
        "required": ["state"],
        "properties": {"state": {"type": "string", "minLength": 1}, "target_index": _COUNT,
                       "detail": {"type": "string"}},
    },
    TRUTH_JOINTS: {
        "title": "imitation.TruthJoints",
        "description": "The demonstrator's true joint angles (simulation only).",
        "type": "object",
        "required": ["names", "positions_rad"],
        "properties": {"names": _NAMES, "positions_rad": _NUMS},
    },
    TRUTH_MARKERS: {
        "title": "imitation.TruthMarkers",
        "description": "True marker centres in V, metres (simulation only).",
        "type": "object",
        "required": ["shoulder_m", "elbow_m", "wrist_m"],
        "properties": {"shoulder_m": _vec(3), "elbow_m": _vec(3), "wrist_m": _vec(3)},
    },
    TRUTH_STICK_FIGURE: {
        "title": "imitation.TruthStickFigure",
        "type": "object",
        "required": ["stick_rad"],
        "properties": {"stick_rad": _vec(4)},
    },
    PEN: {
        "title": "imitation.Pen",
        "description": "The pen's contacts with the robot's board during one control step, "
                       "one sample per physics step (DESIGN.md §15).",
        "type": "object",
        "required": ["board", "samples"],
        "properties": {
            "board": {
                "type": "object",
                "required": ["centre_m", "yaw_rad", "size_m"],
                "properties": {"centre_m": {**_vec(3), "description": "surface centre in V"},
                               "yaw_rad": {**_NUM, "description": "facing: +x of V turned"},
                               "size_m": _vec(2),
                               "tilt_rad": {**_NUM, "description": "tilted back about u: 0 "
                                            "vertical, pi/2 a table (absent: 0)"},
                               "keep_out_m": {"type": "array", "items": _vec(4),
                                              "description": "rectangles u0, v0, u1, v1 "
                                                             "never drawn in (absent: none)"}},
            },
            "samples": {"type": "array", "items": {
                "type": "object",
                "required": ["t_s", "u_m", "v_m", "force_n", "penetration_m", "compression_m",
                             "down"],
                "properties": {
                    "t_s": {**_NUM, "description": "execution time"},
                    "u_m": {"type": ["number", "null"],
                            "description": "board coordinates: right, null without contact"},
                    "v_m": {"type": ["number", "null"], "description": "up"},
                    "force_n": _NUM, "penetration_m": _NUM, "compression_m": _NUM,
                    "down": {"type": "boolean", "description": "force above the inking "
                                                              "threshold: it leaves ink"},
                },
            }},
        },
    },
}


@dataclass(frozen=True)
class Topic:
    """One row of the topic table."""

    name: str
    record: str  # the Python record a message carries (e.g. vision.markers.Markers)
    encoding: str  # message encoding: json, or x-imitation-frame for camera frames
    schema: dict[str, Any]  # JSON Schema of the message (of the header, for frames)

    @property
    def schema_name(self) -> str:
        return str(self.schema["title"])

    def schema_bytes(self) -> bytes:
        return json.dumps(self.schema, sort_keys=True, separators=(",", ":")).encode()


_RECORDS = {
    FRAME: "robotlib.log.schema.CameraFrame",
    BLOBS: "vision.blobs.Blob (one entry per blob)",
    MARKERS: "vision.markers.Markers",
    STICK_FIGURE: "robotlib.pipeline.records.PerceivedFrame (figure and status)",
    JOINT_STATE: "measured joints (names, positions)",
    JOINT_TARGETS: "commanded targets (names, positions, target index)",
    CONTROLLER_STATE: "the controller's phase",
    TRUTH_JOINTS: "the demonstrator's true joints",
    TRUTH_MARKERS: "the true marker centres",
    TRUTH_STICK_FIGURE: "the demonstrator's true stick figure",
    PEN: "robotlib.backends.world.PenTrace (one control step of it)",
}

#: The table, in channel-id order.
TABLE: tuple[Topic, ...] = tuple(
    Topic(name, _RECORDS[name], FRAME_ENCODING if name == FRAME else JSON_ENCODING, schema)
    for name, schema in _SCHEMAS.items())
BY_NAME: dict[str, Topic] = {t.name: t for t in TABLE}
NAMES: tuple[str, ...] = tuple(BY_NAME)


def topic(name: object) -> Topic:
    """The table row of a topic name; an unknown name is BadInput."""
    if not isinstance(name, str) or name not in BY_NAME:
        raise BadInput(f"unknown log topic {name!r}; the topics are: {', '.join(NAMES)}")
    return BY_NAME[name]

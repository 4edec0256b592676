"""Perception-log messages: the checker of the topics' JSON Schemas and the on-disk encodings.

DESIGN.md §10; the format is documented in logs/README.md; the topics and their schemas are the
table of `robotlib.log.topics`. Every topic has one channel. All messages are JSON objects
(message encoding ``json``, schema encoding ``jsonschema``) except the camera frame, which is a
JSON header followed by the raw YUV422 bytes (message encoding ``x-imitation-frame``; layout in
`encode_message`). The reason is measured, see logs/README.md: base64-in-JSON read at about a
quarter of the speed and compressed 16% worse.

`check` validates a message with the `jsonschema` library (draft 2020-12) against its topic's
schema, the same schema the log embeds; numbers must be finite (the JSON encoding refuses NaN
and infinities when writing and when reading).
"""

from __future__ import annotations

import functools
import json
import math
import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from jsonschema import Draft202012Validator, validators

from robotlib.common.errors import BadInput
from robotlib.log import topics as T

if TYPE_CHECKING:
    from vision.camera import Camera

FORMAT_VERSION = "1"
SUPPORTED_VERSIONS = ("1",)
PROFILE = "imitation-log"  # the MCAP Header's profile field: "this is one of ours"
METADATA_NAME = "imitation-log"  # the Metadata record carrying format_version
T.FRAME = T.FRAME

_FRAME_HEADER_LEN = struct.Struct("<I")
MAX_FRAME_HEADER_BYTES = 64 * 1024


# --- the checker --------------------------------------------------------------------------

# JSON Schema draft 2020-12 (the `jsonschema` library), with tuples accepted as arrays: a
# producer may hand the writer tuples, which are written as JSON arrays.
_TYPES = Draft202012Validator.TYPE_CHECKER.redefine(
    "array", lambda _checker, value: isinstance(value, list | tuple))
_Validator = validators.extend(Draft202012Validator, type_checker=_TYPES)


@functools.cache
def _validator(key: str) -> Any:
    """The compiled validator of a topic's schema (or of ``"camera"``, ``"frame-header"``)."""
    schema = {"camera": T.CAMERA_SCHEMA, "frame-header": _FRAME_SCHEMA_WITHOUT_CAMERA}.get(key)
    return _Validator(schema if schema is not None else T.topic(key).schema)


def _validate(value: Any, key: str, where: str) -> None:
    error = next(_validator(key).iter_errors(value), None)
    if error is not None:
        path = "".join(f"[{p}]" if isinstance(p, int) else f".{p}"
                       for p in error.absolute_path)
        raise BadInput(f"{where}{path}: {error.message}")


def check(topic: str, message: Mapping[str, Any]) -> None:
    """Raise BadInput unless ``message`` (a JSON object, without frame bytes) fits the schema.

    Beyond the schema: ``names`` and ``positions_rad`` (and ``velocities_rad_s``) have equal
    lengths where both are present. Numbers are finite: the encoding refuses NaN and
    infinities on both sides (`dumps`, `loads`).
    """
    _validate(message, T.topic(topic).name, topic)
    names = message.get("names")
    if names is not None:
        for key in ("positions_rad", "velocities_rad_s"):
            if key in message and len(message[key]) != len(names):
                raise BadInput(f"{topic}: {len(names)} names but {len(message[key])} {key}")


# --- encodings ----------------------------------------------------------------------------

def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not valid JSON")


def dumps(obj: Any) -> bytes:
    try:
        return json.dumps(obj, separators=(",", ":"), allow_nan=False).encode()
    except ValueError as exc:
        raise BadInput(f"a number in the message is not finite (NaN or infinity): {exc}"
                       ) from None
    except (TypeError, RecursionError) as exc:
        raise BadInput(f"message is not plain JSON: {exc}") from None


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):  # 1e400 overflows to inf without being a JSON constant
        raise ValueError(f"{text} is not a finite number")
    return value


def loads(data: bytes | memoryview, where: str) -> Any:
    """Parse a message's JSON: no NaN or Infinity (nor ``1e400``), nesting bounded by the
    parser's recursion limit (deep nesting is a BadInput, never a crash)."""
    try:
        return json.loads(bytes(data), parse_constant=_reject_constant,
                          parse_float=_finite_float)
    except (ValueError, RecursionError) as exc:  # UnicodeDecodeError is a ValueError
        raise BadInput(f"{where}: invalid JSON ({exc})") from None


def encode_message(topic: str, message: Mapping[str, Any]) -> bytes:
    """Check a message and encode it for its channel.

    A camera-frame message carries its YUYV bytes under ``data`` (bytes); they are stored raw
    after the JSON header: ``uint32 LE header length | header JSON | data``.
    """
    if not isinstance(message, Mapping):
        raise BadInput(f"{topic}: a message is a JSON object (dict), got {type(message).__name__}")
    if topic != T.FRAME:
        check(topic, message)
        return dumps(dict(message))
    data = message.get("data")
    if not isinstance(data, bytes | bytearray | memoryview):
        raise BadInput(f"{topic}: 'data' must be the frame's bytes")
    header = {k: v for k, v in message.items() if k != "data"}
    check(topic, header)
    _check_frame_size(header, len(data))
    head = dumps(header)
    return _FRAME_HEADER_LEN.pack(len(head)) + head + bytes(data)


def _check_frame_size(header: Mapping[str, Any], n_bytes: int) -> None:
    w, h = header["width_px"], header["height_px"]
    if w % 2:
        raise BadInput(f"{T.FRAME}: YUYV needs an even width, got {w}")
    if header["data_bytes"] != n_bytes or n_bytes != 2 * w * h:
        raise BadInput(f"{T.FRAME}: a {w}x{h} YUYV frame has {2 * w * h} bytes; "
                       f"data_bytes says {header['data_bytes']}, the data has {n_bytes}")
    cam = header["camera"]
    if (cam["width_px"], cam["height_px"]) != (w, h):
        raise BadInput(f"{T.FRAME}: the camera model is {cam['width_px']}x{cam['height_px']}"
                       f" but the frame is {w}x{h}")


_FRAME_SCHEMA = T.BY_NAME[T.FRAME].schema
_FRAME_SCHEMA_WITHOUT_CAMERA = {
    **_FRAME_SCHEMA,
    "properties": {k: v for k, v in _FRAME_SCHEMA["properties"].items() if k != "camera"},
}


def decode_frame_header(data: bytes | memoryview, where: str,
                        checked_camera: Mapping[str, Any] | None = None,
                        ) -> tuple[dict[str, Any], int]:
    """Split a frame message: (checked header, offset of the raw bytes in ``data``).

    ``checked_camera``: a camera model already checked; a header with an equal one skips
    re-checking it (the camera rarely changes between frames, and checking it is most of the
    cost of decoding a frame).
    """
    if len(data) < _FRAME_HEADER_LEN.size:
        raise BadInput(f"{where}: frame message is too short")
    (n,) = _FRAME_HEADER_LEN.unpack_from(data, 0)
    start = _FRAME_HEADER_LEN.size
    if n > MAX_FRAME_HEADER_BYTES or start + n > len(data):
        raise BadInput(f"{where}: frame header length {n} does not fit the message")
    header = loads(data[start:start + n], where)
    if not isinstance(header, dict):
        raise BadInput(f"{where}: frame header is not a JSON object")
    if checked_camera is not None and header.get("camera") == checked_camera:
        _validate(header, "frame-header", T.FRAME)
    else:
        check(T.FRAME, header)
    _check_frame_size(header, len(data) - start - n)
    return header, start + n


def decode_message(topic: str, data: bytes | memoryview, where: str,
                   checked_camera: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Inverse of `encode_message`; raises BadInput on anything that does not fit."""
    if topic == T.FRAME:
        header, offset = decode_frame_header(data, where, checked_camera)
        header["data"] = bytes(data[offset:])
        return header
    message = loads(data, where)
    if not isinstance(message, dict):
        raise BadInput(f"{where}: message is not a JSON object")
    check(topic, message)
    return message


def metadata_crc(profile: str, library: str, fields: Mapping[str, str]) -> str:
    """CRC-32 (hex) guarding the Header strings and the metadata fields (except ``crc32``)."""
    body = {k: v for k, v in fields.items() if k != "crc32"}
    blob = json.dumps([profile, library, body], sort_keys=True, separators=(",", ":"))
    return f"{zlib.crc32(blob.encode()):08x}"


# --- typed Python side of the camera topic ------------------------------------------------

@dataclass(frozen=True)
class CameraModel:
    """Pinhole camera: intrinsics in pixels, pose of the optical frame in V (metres)."""

    name: str
    width_px: int
    height_px: int
    hfov_rad: float
    vfov_rad: float
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    @classmethod
    def from_fov(cls, name: str, width_px: int, height_px: int, hfov_rad: float,
                 vfov_rad: float, position_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 orientation_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0),
                 ) -> CameraModel:
        """Intrinsics from field of view and resolution: f = (size / 2) / tan(fov / 2).

        The principal point is the image centre, ((w - 1) / 2, (h - 1) / 2), with pixel centres
        at integer coordinates.

        >>> round(CameraModel.from_fov("top", 320, 240, math.radians(47.8),
        ...                            math.radians(36.8)).fx_px, 1)
        361.1
        """
        if not (0 < hfov_rad < math.pi and 0 < vfov_rad < math.pi):
            raise BadInput(f"camera fields of view must be in (0, pi) rad, got "
                           f"{hfov_rad}, {vfov_rad}")
        return cls(name, int(width_px), int(height_px), float(hfov_rad), float(vfov_rad),
                   0.5 * width_px / math.tan(0.5 * hfov_rad),
                   0.5 * height_px / math.tan(0.5 * vfov_rad),
                   0.5 * (width_px - 1), 0.5 * (height_px - 1),
                   tuple(float(x) for x in position_m),  # type: ignore[arg-type]
                   tuple(float(x) for x in orientation_xyzw))  # type: ignore[arg-type]

    @classmethod
    def from_camera(cls, camera: Camera, name: str = "camera") -> CameraModel:
        """The log's record of a `vision.camera.Camera` (same conventions; the rotation whose
        columns are the optical axes in V becomes the quaternion x, y, z, w)."""
        from scipy.spatial.transform import Rotation

        quat = Rotation.from_matrix(camera.rotation).as_quat()
        model = cls.from_fov(name, camera.width_px, camera.height_px,
                             math.radians(camera.hfov_deg), math.radians(camera.vfov_deg),
                             tuple(float(x) for x in camera.position_m),  # type: ignore[arg-type]
                             tuple(float(x) for x in quat))  # type: ignore[arg-type]
        return model

    def to_camera(self) -> Camera:
        """The `vision.camera.Camera` this record describes (the inverse of `from_camera`)."""
        import numpy as np

        from vision.camera import Camera

        return Camera(self.width_px, self.height_px, math.degrees(self.hfov_rad),
                      math.degrees(self.vfov_rad), self.rotation(),
                      np.array(self.position_m, dtype=float))

    def rotation(self) -> Any:
        """3x3 rotation matrix: columns are the optical frame's x, y, z axes in V."""
        from scipy.spatial.transform import Rotation

        return Rotation.from_quat(self.orientation_xyzw).as_matrix()

    def to_json(self) -> dict[str, Any]:
        d = dict(self.__dict__)
        d["position_m"] = list(self.position_m)
        d["orientation_xyzw"] = list(self.orientation_xyzw)
        return d

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> CameraModel:
        _validate(d, "camera", "camera")
        fields = {k: d[k] for k in T.CAMERA_SCHEMA["required"]}
        fields["position_m"] = tuple(fields["position_m"])
        fields["orientation_xyzw"] = tuple(fields["orientation_xyzw"])
        return cls(**fields)


@dataclass(frozen=True)
class CameraFrame:
    """One YUV422 (YUYV, 2 bytes per pixel) camera frame and the camera that took it."""

    seq: int
    camera: CameraModel
    data: bytes

    @property
    def width_px(self) -> int:
        return self.camera.width_px

    @property
    def height_px(self) -> int:
        return self.camera.height_px

    def to_message(self) -> dict[str, Any]:
        return {"seq": self.seq, "width_px": self.width_px, "height_px": self.height_px,
                "encoding": "yuyv", "data_bytes": len(self.data),
                "camera": self.camera.to_json(), "data": self.data}

    @classmethod
    def from_message(cls, message: Mapping[str, Any]) -> CameraFrame:
        return cls(int(message["seq"]), CameraModel.from_json(message["camera"]),
                   bytes(message["data"]))

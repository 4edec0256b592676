"""Reader for BVH (Biovision Hierarchy) animation files, with forward kinematics.

`read_bvh` (or `parse_bvh` on text) reads the ``HIERARCHY`` of joints and the ``MOTION``
channel values and returns every joint's world position per frame (end sites named
``<parent>_End``); its docstring has the format and the forward kinematics. The hierarchy's
depth and size, frames x joints and the recording's length are bounded before the frames are
read: resource bombs are a BadInput. BVH carries no unit; ``units`` says what its numbers are
(centimetres by default, as in most exporters).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.motion.recording_files import MAX_POINTS, check_recording, read_text, unit_scale
from robotlib.motion.records import PointTrajectories

_CHANNELS = {
    "xposition": ("p", 0),
    "yposition": ("p", 1),
    "zposition": ("p", 2),
    "xrotation": ("r", 0),
    "yrotation": ("r", 1),
    "zrotation": ("r", 2),
}


@dataclass
class _Joint:
    name: str
    parent: int
    offset: NDArray[np.float64]
    channels: list[str] = field(default_factory=list)


def _rotation(axis: int, angle_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    out = np.zeros(angle_rad.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]  # the plane the rotation turns, right-handed
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


class _Tokens:
    def __init__(self, text: str, source: str) -> None:
        self.tokens = text.split()
        self.i = 0
        self.source = source

    def next(self, what: str) -> str:
        if self.i >= len(self.tokens):
            raise BadInput(f"{self.source}: the file ends early, expected {what} (truncated?)")
        tok = self.tokens[self.i]
        self.i += 1
        return tok

    def expect(self, word: str) -> None:
        tok = self.next(repr(word))
        if tok.lower() != word.lower():
            raise BadInput(f"{self.source}: expected {word!r}, found {tok!r}")

    def number(self, what: str) -> float:
        tok = self.next(what)
        try:
            value = float(tok)
        except ValueError:
            raise BadInput(f"{self.source}: {what} is not a number: {tok!r}") from None
        if not np.isfinite(value):
            raise BadInput(f"{self.source}: {what} is not finite: {tok!r}")
        return value


MAX_DEPTH = 256  # joints nested in one another; a human skeleton has about 10
MAX_JOINTS = MAX_POINTS  # joints and end sites (robotlib.motion.recording_files says why)


def _parse_joints(tk: _Tokens, root: str) -> list[_Joint]:
    """The joint tree from ``{`` after the root's name to its closing ``}``, in order.

    Iterative, with the nesting depth and the joint count bounded: a deeply nested or huge
    hierarchy is a BadInput, never a RecursionError or a memory blow-up.
    """
    joints: list[_Joint] = [_Joint(root, -1, np.zeros(3))]
    stack = [0]  # the open joints, innermost last
    tk.expect("{")
    while stack:
        index = stack[-1]
        joint = joints[index]
        name = joint.name
        tok = tk.next("OFFSET, CHANNELS, JOINT, End Site or }")
        low = tok.lower()
        if low == "offset":
            joint.offset = np.array([tk.number(f"the OFFSET of {name}") for _ in range(3)])
        elif low == "channels":
            n = tk.number(f"the channel count of {name}")
            if n != int(n) or not 0 <= n <= 6:
                raise BadInput(f"{tk.source}: {name} declares {n:g} channels (0..6 allowed)")
            for _ in range(int(n)):
                ch = tk.next(f"a channel name of {name}")
                if ch.lower() not in _CHANNELS:
                    raise BadInput(
                        f"{tk.source}: unknown channel {ch!r} in {name}; "
                        "expected X/Y/Z position or rotation"
                    )
                joint.channels.append(ch.lower())
        elif low == "joint":
            if len(stack) >= MAX_DEPTH:
                raise BadInput(f"{tk.source}: the hierarchy is nested deeper than {MAX_DEPTH} "
                               "joints")
            _add(joints, _Joint(tk.next("a joint name"), index, np.zeros(3)), tk.source)
            tk.expect("{")
            stack.append(len(joints) - 1)
        elif low == "end":
            tk.expect("Site")
            tk.expect("{")
            tk.expect("OFFSET")
            offset = np.array([tk.number(f"the End Site OFFSET of {name}") for _ in range(3)])
            tk.expect("}")
            _add(joints, _Joint(f"{name}_End", index, offset), tk.source)
        elif low == "}":
            stack.pop()
        else:
            raise BadInput(f"{tk.source}: unexpected {tok!r} in joint {name}")
    return joints


def _add(joints: list[_Joint], joint: _Joint, source: str) -> None:
    if len(joints) >= MAX_JOINTS:
        raise BadInput(f"{source}: more than {MAX_JOINTS} joints")
    joints.append(joint)


def parse_bvh(text: str, source: str = "BVH", units: str = "cm") -> PointTrajectories:
    """Parse BVH text; joint world positions come back in metres (``units`` per BVH unit).

    A ``HIERARCHY`` section declares a tree of joints (``ROOT``/``JOINT`` name ``{ OFFSET x y z
    CHANNELS n ... }``, leaves ``End Site { OFFSET ... }``); a ``MOTION`` section gives
    ``Frames:``, ``Frame Time:`` (seconds) and one line of channel values per frame, in declaration
    order.

    Forward kinematics, per joint: local translation = OFFSET + the position channels; local
    rotation = the product of the rotation channels in the order listed (``Zrotation Xrotation
    Yrotation`` gives Rz @ Rx @ Ry), angles in degrees. World rotation = parent world rotation @
    local rotation; world position = parent world position + parent world rotation @ local
    translation. End sites are named ``<parent>_End``. Reference: M. Meredith and S. Maddock,
    "Motion capture file formats explained" (Univ. of Sheffield, 2001).
    """
    scale = unit_scale(units, source)
    tk = _Tokens(text, source)
    if not tk.tokens or tk.tokens[0].upper() != "HIERARCHY":
        raise BadInput(f"{source}: not a BVH file (no HIERARCHY)")
    tk.i = 1
    tk.expect("ROOT")
    joints = _parse_joints(tk, tk.next("the root name"))
    tk.expect("MOTION")
    tk.expect("Frames:")
    n_frames = tk.number("the frame count")
    if n_frames != int(n_frames) or n_frames < 1:
        raise BadInput(f"{source}: the frame count must be a positive integer, got {n_frames}")
    tk.expect("Frame")
    tk.expect("Time:")
    frame_time_s = tk.number("the frame time")
    if frame_time_s <= 0:
        raise BadInput(f"{source}: the frame time must be positive, got {frame_time_s}")
    check_recording(int(n_frames), len(joints), n_frames * frame_time_s, source)
    n_frames = int(n_frames)
    n_channels = sum(len(j.channels) for j in joints)
    rest = tk.tokens[tk.i :]
    if len(rest) != n_frames * n_channels:
        raise BadInput(
            f"{source}: {n_frames} frames of {n_channels} channels need "
            f"{n_frames * n_channels} values, found {len(rest)} (truncated or malformed)"
        )
    try:
        values = np.array(rest, dtype=float).reshape(n_frames, n_channels)
    except ValueError:
        raise BadInput(f"{source}: the MOTION section holds a value that is not a number") from None
    if not np.all(np.isfinite(values)):
        raise BadInput(f"{source}: the MOTION section holds non-finite values")
    names = tuple(j.name for j in joints)
    if len(set(names)) != len(names):
        raise BadInput(f"{source}: joint names are not unique")

    positions = np.zeros((n_frames, len(joints), 3))
    rotations = np.zeros((n_frames, len(joints), 3, 3))
    col = 0
    for k, joint in enumerate(joints):
        t_local = np.broadcast_to(joint.offset, (n_frames, 3)).copy()
        r_local = np.broadcast_to(np.eye(3), (n_frames, 3, 3)).copy()
        for ch in joint.channels:
            kind, axis = _CHANNELS[ch]
            if kind == "p":
                t_local[:, axis] += values[:, col]
            else:
                r_local = r_local @ _rotation(axis, np.radians(values[:, col]))
            col += 1
        if joint.parent < 0:
            positions[:, k] = t_local
            rotations[:, k] = r_local
        else:
            r_parent = rotations[:, joint.parent]
            positions[:, k] = positions[:, joint.parent] + np.einsum(
                "nij,nj->ni", r_parent, t_local
            )
            rotations[:, k] = r_parent @ r_local
    times = np.arange(n_frames, dtype=float) * frame_time_s
    return PointTrajectories(times, names, positions * scale, 1.0 / frame_time_s, source)


def read_bvh(path: str | Path, units: str = "cm") -> PointTrajectories:
    """Read a BVH file and return every joint's (and end site's) world trajectory."""
    return parse_bvh(read_text(path), source=str(path), units=units)

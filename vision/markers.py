"""Markers: which blob is the shoulder, the elbow and the wrist, or why none is.

Thesis §4.6.1: the centre of the green blob is the shoulder, red the elbow, yellow the wrist.
The marker of a joint is the largest *plausible* blob of its colour (DESIGN.md §6): at least
``min_area_px`` pixels and roughly round (markers are spheres). It is never guessed: a joint's
marker is "ok", "missing" or "ambiguous", and the frame's status the worst of the three
(`find_markers` says when each). Markers whose discs touch in the image are listed in
``Markers.touching`` (`touching_joints`). Short runs of frames without a figure are bridged
later, on the stick figures (`robotlib.pipeline.stick_figure_step.bridge_gaps`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import cast

from robotlib.common.errors import BadInput
from vision.blobs import Blob

JOINTS: tuple[str, str, str] = ("shoulder", "elbow", "wrist")
#: Marker colours by joint (class names of the colour table), thesis §4.6.1.
MARKER_COLOURS: dict[str, str] = {"shoulder": "green", "elbow": "red", "wrist": "yellow"}

OK = "ok"
AMBIGUOUS = "ambiguous"
MISSING = "missing"
_SEVERITY = {OK: 0, AMBIGUOUS: 1, MISSING: 2}
#: Extra gap (pixels) under which two marker discs count as touching.
TOUCH_MARGIN_PX = 1.5


@dataclass(frozen=True)
class Marker:
    """One joint's marker in one frame: blob centre (u, v) in pixels and its area."""

    centre_px: tuple[float, float]
    area_px: float


@dataclass(frozen=True)
class Markers:
    """One frame's three markers; a joint whose marker is missing or ambiguous is None."""

    shoulder: Marker | None
    elbow: Marker | None
    wrist: Marker | None
    joint_status: tuple[str, str, str]  # per joint, in JOINTS order
    touching: tuple[str, ...] = ()  # joints whose marker discs touch another's (occlusion risk)

    @property
    def status(self) -> str:
        return max(self.joint_status, key=_SEVERITY.__getitem__)

    @property
    def complete(self) -> bool:
        """All three markers are known."""
        return all(m is not None for m in (self.shoulder, self.elbow, self.wrist))

    def marker(self, joint: str) -> Marker | None:
        if joint not in JOINTS:
            raise BadInput(f"unknown joint {joint!r}; known: {', '.join(JOINTS)}")
        return getattr(self, joint)

    def describe(self) -> str:
        """e.g. ``"missing: elbow"`` or ``"ok"``."""
        bad = [f"{j} {s}" for j, s in zip(JOINTS, self.joint_status, strict=True) if s != OK]
        return OK if not bad else f"{self.status}: " + ", ".join(bad)


def find_markers(
    blobs: Sequence[Blob],
    colour_index: Mapping[str, int],
    min_area_px: int = 4,
    min_aspect: float = 0.4,
    ambiguity_ratio: float = 0.5,
) -> Markers:
    """Choose each joint's marker among the blobs (the rules below).

    ``colour_index`` maps a joint name to the class index of its marker colour, e.g.
    ``marker_colour_index(table)``.

    - ``"missing"``: no plausible blob of that colour;
    - ``"ambiguous"``: the second plausible blob is at least ``ambiguity_ratio`` times the area of
      the largest (two comparable blobs: which is the marker is not known);
    - ``"ok"``: one clear winner.

    The frame's overall status is "ok" if all three markers are ok, else the worst of its markers
    in the order missing > ambiguous > ok.
    """
    missing = [j for j in JOINTS if j not in colour_index]
    if missing:
        raise BadInput(f"no marker colour given for {', '.join(missing)}")
    if not 0.0 < ambiguity_ratio <= 1.0:
        raise BadInput(f"ambiguity_ratio must be in (0, 1], got {ambiguity_ratio}")
    found: dict[str, Marker | None] = {}
    status: list[str] = []
    for joint in JOINTS:
        c = colour_index[joint]
        cand = sorted((b for b in blobs if b.colour == c and b.area_px >= min_area_px
                       and b.aspect >= min_aspect), key=lambda b: -b.area_px)
        if not cand:
            found[joint] = None
            status.append(MISSING)
        elif len(cand) > 1 and cand[1].area_px >= ambiguity_ratio * cand[0].area_px:
            found[joint] = None
            status.append(AMBIGUOUS)
        else:
            found[joint] = Marker(cand[0].centre_px, float(cand[0].area_px))
            status.append(OK)
    # one status per joint in JOINTS, so exactly three
    return Markers(found["shoulder"], found["elbow"], found["wrist"],
                   cast("tuple[str, str, str]", tuple(status)), touching_joints(found))


def touching_joints(markers: Mapping[str, Marker | None]) -> tuple[str, ...]:
    """Joints whose marker disc touches another marker's disc in the image.

    When two chosen markers' discs touch in the image (centre distance below the sum of their
    equivalent radii sqrt(area / pi) plus ``TOUCH_MARGIN_PX``), the nearer one may hide part of the
    other, biasing its centre and area. Both joints are listed in ``Markers.touching``; the markers
    are still reported (the bias is bounded by the marker radius), and the stick-figure estimator
    flags such frames.
    """
    out: set[str] = set()
    for i, a in enumerate(JOINTS):
        for b in JOINTS[i + 1 :]:
            ma, mb = markers.get(a), markers.get(b)
            if ma is None or mb is None:
                continue
            gap = math.dist(ma.centre_px, mb.centre_px)
            reach = math.sqrt(ma.area_px / math.pi) + math.sqrt(mb.area_px / math.pi)
            if gap < reach + TOUCH_MARGIN_PX:
                out.update((a, b))
    return tuple(j for j in JOINTS if j in out)


def marker_colour_index(class_names: Sequence[str],
                        colours: Mapping[str, str] = MARKER_COLOURS) -> dict[str, int]:
    """Joint -> class index, from a colour table's class names; an unknown colour is BadInput."""
    names = list(class_names)
    out = {}
    for joint in JOINTS:
        name = colours.get(joint)
        if name not in names:
            raise BadInput(f"marker colour {name!r} of the {joint} is not a class of the colour "
                           f"table ({', '.join(names)})")
        out[joint] = names.index(name)
    return out

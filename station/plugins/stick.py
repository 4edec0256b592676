"""The stick-figure plugin: the perceived, the true and the robot's stick figure (DESIGN.md §4).

Three figures drawn from the shoulder: perceived (``/vision/stick_figure``), the demonstrator's
true one (``/truth/stick_figure``, simulation only) and the robot's (its forward model on the
measured joints of ``/robot/joint_state``; option ``robot=nao`` picks the description, ``arm``
the arm). Two views: the image plane as the robot sees it (u = -y right, v = z up) and from
above (-y right, x forward, away from the camera). Segments have unit length for the upper
arm and 0.9 for the forearm: this compares directions, not sizes. The text gives the angle
between directions (per segment, degrees) of the perceived and the robot's figures against the
true one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.log import topics
from station import draw
from station.plugins import Plugin, View
from station.protocol import Message
from vision.stick_figure import angle_between_deg, stick_directions

if TYPE_CHECKING:
    from robotlib.robots import Arm

COLOURS = {"perceived": (220, 60, 0), "true": (0, 150, 0), "robot": (30, 60, 220)}
THICKNESS = {"true": 6, "robot": 3, "perceived": 2}  # drawn in this order: all stay visible
LOWER_LENGTH = 0.9


class StickFigures(Plugin):
    name = "stick"
    title = "stick figures: perceived, true, robot"
    topics = (topics.STICK_FIGURE, topics.TRUTH_STICK_FIGURE, topics.JOINT_STATE)

    def setup(self) -> None:
        self._robot_name = self.options.get("robot", "nao")
        self._arm_name = self.options.get("arm", "right")
        self._arm: Arm | None = None
        self.figures: dict[str, NDArray[np.float64] | None] = dict.fromkeys(COLOURS)
        self.status = "no perception yet"
        self._joints: dict | None = None  # the latest joint state not yet through the model

    def _robot_stick(self, data: dict) -> NDArray[np.float64] | None:
        if self._arm is None:
            from robotlib.robots import load_robot

            self._arm = load_robot(self._robot_name).arm(self._arm_name)
        names = list(data["names"])
        try:
            q = [data["positions_rad"][names.index(j)] for j in self._arm.joint_names]
        except ValueError:
            return None  # the joint state is not of this arm
        return np.asarray(self._arm.stick(np.asarray(q)), float)

    def consume(self, message: Message) -> None:
        d = message.data
        if message.topic == topics.STICK_FIGURE:
            self.status = d["status"]
            s = d["stick_rad"]
            self.figures["perceived"] = None if s is None else np.asarray(s, float)
        elif message.topic == topics.TRUTH_STICK_FIGURE:
            self.figures["true"] = np.asarray(d["stick_rad"], float)
        else:
            self._joints = d  # the forward model runs when the view is drawn

    def _update_robot(self) -> None:
        if self._joints is not None:
            try:
                self.figures["robot"] = self._robot_stick(self._joints)
            except BadInput:
                self.figures["robot"] = None
            self._joints = None

    def errors_deg(self) -> dict[str, tuple[float, float]]:
        """Per-segment direction error (upper, lower) in degrees against the true figure."""
        self._update_robot()
        true = self.figures["true"]
        out = {}
        for k in ("perceived", "robot"):
            s = self.figures[k]
            if s is not None and true is not None:
                e = angle_between_deg(stick_directions(s), stick_directions(true))
                out[k] = (float(e[0]), float(e[1]))
        return out

    def render(self) -> View:
        self._update_robot()
        w, h = 330, 330
        panels = []
        for title, axes in (("image plane (as the robot sees it)", (1, 2)),
                            ("from above", (1, 0))):
            img = draw.canvas(h, w)
            series = []
            for k in THICKNESS:
                s = self.figures[k]
                if s is None:
                    continue
                d = stick_directions(s)  # (2, 3) unit directions in V
                pts = np.array([[0, 0, 0], d[0], d[0] + LOWER_LENGTH * d[1]])
                u = -pts[:, axes[0]]
                v = pts[:, axes[1]]
                series.append(draw.Series(u, v, COLOURS[k], k, thickness=THICKNESS[k]))
            draw.plot(img, (0, 0, w, h), series, title=title,
                      xlabel="-y (right)", ylabel="z (up)" if axes[1] == 2 else "x (fwd)",
                      xlim=(-1.95, 1.95), ylim=(-1.95, 1.95), equal_aspect=True)
            panels.append(img)
        errs = self.errors_deg()
        missing = [k for k, s in self.figures.items() if s is None]
        lines = [f"perception status: {self.status}"]
        lines += [f"{k} vs true: upper {e[0]:.1f} deg, lower {e[1]:.1f} deg"
                  for k, e in errs.items()]
        if missing:
            lines.append("not available: " + ", ".join(missing))
        img = draw.hstack(panels)
        foot = draw.canvas(18 * len(lines) + 6, img.shape[1])
        for i, line in enumerate(lines):
            draw.text(foot, line, (8, 16 + 18 * i), 0.45)
        return View(draw.vstack([img, foot], 0), "\n".join(lines))

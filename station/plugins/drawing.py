"""The drawing plugin: the figure the robot drew beside the one the demonstrator drew.

DESIGN.md §8, §15. The demonstrator's path is its true wrist (``/truth/markers``, simulation
only) on their board (`robotlib.pipeline.drawing.board_uv`: u right, v up). The robot's
drawing is its ink (``/robot/pen``, board coordinates); pen messages without ink show "no
drawing". Only a log without pen messages (a backend that cannot draw) shows the robot's hand
(option ``point``, default ``hand``) from the forward model on ``/robot/joint_state``
(options ``robot``, default ``nao``, and ``arm``). Both at equal axes, each at its own scale.
The text gives each path's class, the shape error, and the program each is read as
(`robotlib.gesture.program`: the true hand path cut at its rests, the ink grouped by where it
lies); the ink figures' centres are marked.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from robotlib.common.errors import BadInput
from robotlib.gesture import recognise_path
from robotlib.gesture.program import InkProgram, read_ink_program, read_program
from robotlib.log import topics
from robotlib.pipeline.drawing import board_uv, drawn_path, shape_error
from station import draw
from station.plugins import Plugin, View
from station.protocol import Message

if TYPE_CHECKING:
    from robotlib.robots import Arm

MAX_POINTS = 20000


class Drawing(Plugin):
    name = "drawing"
    title = "drawing: the robot's figure beside the demonstrated one"
    topics = (topics.TRUTH_MARKERS, topics.JOINT_STATE, topics.CONTROLLER_STATE, topics.PEN)

    def setup(self) -> None:
        self._robot_name = self.options.get("robot", "nao")
        self._arm_name = self.options.get("arm", "right")
        self._point = self.options.get("point", "hand")
        self._arm: Arm | None = None
        self.demo: list[list[float]] = []
        self.demo_phase: list[str | None] = []  # per demo point, once its state arrives
        self.robot_q: list[list[float]] = []  # measured joints of the arm, in its joint order
        self.ink: list[list[float]] = []  # (u, v) of every pen-down sample
        self.ink_strokes: list[list[list[float]]] = []  # the same, split where the pen lifts
        self.pen_up = True
        self.shoulder: list[list[float]] = []  # the demonstrator's true shoulder per frame
        self._demo_program: tuple[int, str] | None = None  # (points read, the program)
        self._ink_program: tuple[int, InkProgram | None] | None = None  # (samples read, it)
        self._ink_samples = 0  # pen-down samples in ink_strokes
        self.pen_seen = False  # the log has pen messages: the robot drew with a pen

    def consume(self, message: Message) -> None:
        d = message.data
        if message.topic == topics.TRUTH_MARKERS:
            self.demo.append(list(d["wrist_m"]))
            if "shoulder_m" in d:  # a log's truth may hold the wrist only
                self.shoulder.append(list(d["shoulder_m"]))
                del self.shoulder[:-MAX_POINTS]
            self.demo_phase.append(None)
            del self.demo[:-MAX_POINTS]
            del self.demo_phase[:-MAX_POINTS]
            return
        if message.topic == topics.PEN:
            self.pen_seen = True
            self.ink.extend([s["u_m"], s["v_m"]] for s in d["samples"] if s["down"])
            del self.ink[:-MAX_POINTS]
            for sample in d["samples"]:
                if sample["down"]:
                    if self.pen_up:
                        self.ink_strokes.append([])
                    self.ink_strokes[-1].append([sample["u_m"], sample["v_m"]])
                    self._ink_samples += 1
                self.pen_up = not sample["down"]
            return
        if message.topic == topics.CONTROLLER_STATE:
            # a frame's phase follows its truth messages in the log
            if d.get("state") == "watching" and self.demo_phase and self.demo_phase[-1] is None:
                self.demo_phase[-1] = str(d.get("detail", ""))
            return
        if self._arm is None:
            from robotlib.robots import load_robot

            self._arm = load_robot(self._robot_name).arm(self._arm_name)
            if self._point not in self._arm.spec.points:
                raise BadInput(f"option point: the arm's points are "
                               f"{', '.join(self._arm.spec.points)}, got {self._point!r}")
        names = list(d["names"])
        try:
            q = [float(d["positions_rad"][names.index(j)]) for j in self._arm.joint_names]
        except ValueError:
            return
        self.robot_q.append(q)  # through the forward model, all at once, when drawn
        del self.robot_q[:-MAX_POINTS]

    @property
    def robot(self) -> list[list[float]]:
        """The robot's hand path (or option ``point``): its forward model on the joints."""
        if not self.robot_q or self._arm is None:
            return []
        pts = self._arm.points(np.asarray(self.robot_q, float))[self._point]
        return [[float(x) for x in p] for p in np.asarray(pts).reshape(-1, 3)]

    def demo_program(self) -> str:
        """The demonstration's true hand path (wrist less shoulder) read as a program, read
        again only when it has grown."""
        n = len(self.demo)
        if self._demo_program is None or self._demo_program[0] != n:
            text = "-"
            if n >= 5 and len(self.shoulder) == n:
                path = np.asarray(self.demo, float) - np.asarray(self.shoulder, float)
                try:
                    text = read_program(path).program.text
                except BadInput:
                    text = "nothing read"
            self._demo_program = (n, text)
        return self._demo_program[1]

    def ink_program(self) -> InkProgram | None:
        """The ink read as a program, or None; read again only when the ink has grown (a
        render reads it twice: the centres marked and the program's text)."""
        n = self._ink_samples
        if self._ink_program is None or self._ink_program[0] != n:
            try:
                ink: InkProgram | None = read_ink_program(
                    [np.asarray(s, float) for s in self.ink_strokes])
            except BadInput:
                ink = None
            self._ink_program = (n, ink)
        return self._ink_program[1]

    def render(self) -> View:
        w, h = 360, 340
        panels, lines, uvs = [], [], {}
        demo = self.demo
        if any(p for p in self.demo_phase):
            demo = [w for w, p in zip(self.demo, self.demo_phase, strict=True)
                    if p == "demonstration"]
        if self.ink:
            robot = ("drawn by the robot (ink)", self.ink, (30, 40, 110))
        elif self.pen_seen:  # a pen that left no ink drew nothing (no hand path instead)
            robot = ("no drawing: the robot's pen left no ink", self.ink, (30, 40, 110))
        else:
            robot = ("drawn by the robot (hand, no pen)", self.robot, (30, 60, 220))
        for label, pts, colour in (("demonstrated (true wrist)", demo, (0, 150, 0)), robot):
            img = draw.canvas(h, w)
            if pts is self.ink:
                uv = np.asarray(pts, float).reshape(-1, 2)
            else:
                uv = board_uv(np.asarray(pts, float).reshape(-1, 3)) if pts else np.zeros((0, 2))
            uvs[label] = uv
            series = [draw.Series(uv[:, 0] * 100, uv[:, 1] * 100, colour, thickness=2)]
            if len(uv):
                series.append(draw.Series(uv[:1, 0] * 100, uv[:1, 1] * 100, (220, 0, 0),
                                          "start", marker=True))
            if pts is self.ink and self.ink and (ink := self.ink_program()) is not None:
                c = ink.layout.centres_m * 100
                series.append(draw.Series(c[:, 0], c[:, 1], (200, 120, 0),
                                          f"figures 1-{len(c)} (centres)", marker=True))
            draw.plot(img, (0, 0, w, h), series, title=label, xlabel="u (cm, right)",
                      ylabel="v (cm, up)", equal_aspect=True)
            panels.append(img)
            kind = "-"
            if len(uv) >= 3:
                try:
                    kind = recognise_path(uv).name.drawing_class
                except BadInput:
                    kind = "degenerate"
            lines.append(f"{label}: {len(uv)} points, class {kind}" if len(uv)
                         else f"{label}: nothing drawn")
        ink = self.ink_program()
        lines += [f"demonstrated program: {self.demo_program()}",
                  f"robot's program: {'nothing read' if ink is None else ink.program.text}"]
        a, b = uvs.values()
        if self.ink and any(self.ink_strokes):
            # the ink as metrics.json measures it: each stroke at the ink's resolution, the
            # pen lifted between them (`robotlib.pipeline.drawing.drawn_path`)
            b = drawn_path(tuple(np.asarray(s, float) for s in self.ink_strokes if s), b)
        if len(a) >= 3 and len(b) >= 3:
            try:
                lines.append(f"shape error {shape_error(a, b):.3f} (0 = same shape)")
            except BadInput as exc:
                lines.append(f"shape error: {exc}")
        img = draw.hstack(panels)
        foot = draw.canvas(18 * len(lines) + 6, img.shape[1])
        for i, line in enumerate(lines):
            draw.text(foot, line, (8, 16 + 18 * i), 0.45)
        return View(draw.vstack([img, foot], 0), "\n".join(lines))

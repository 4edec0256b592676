"""The drawing substrate (DESIGN.md §15): gravity, motors within their limits, a spring-loaded
pen on a rigid board, and the drawing read from the ink."""

from __future__ import annotations

import contextlib
import json
from dataclasses import replace

import numpy as np
import pytest

from robotlib.backends.registry import BACKENDS
from robotlib.backends.scene import default_scene
from robotlib.backends.world import (
    MAX_LISTED_CONTACTS,
    BoardPose,
    CollisionTrace,
    open_world,
)
from robotlib.common.errors import BadInput
from robotlib.pipeline.board import fit_board, pen_contact_points, place_board
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.drawing import FORWARD_MODEL
from robotlib.pipeline.execute import execute
from robotlib.pipeline.measure import draw, measure
from robotlib.pipeline.reproduce import reproduce
from robotlib.pipeline.watch import Watched, watch
from robotlib.robots import load_robot

ARM = load_robot("nao").arm("right")
PEN = load_robot("nao").description.pen
DRAWING_POSE = np.radians([30.0, -40.0, 90.0, 50.0])


@pytest.fixture(scope="module")
def hline_targets() -> np.ndarray:
    cfg = ImitationConfig(figure="hline", perception="oracle", backend="kinematic")
    rep = reproduce(watch(cfg), cfg)
    return np.asarray(rep.targets.q)


def test_gravity_pulls_an_arm_whose_motors_let_go() -> None:
    with open_world(default_scene(), with_demonstrator=False) as world:
        backend = world.backend("right")
        backend.reset(np.radians([0.0, -10.0, 0.0, 10.0]))  # the arm held out in front
        body = world.bodies["robot"]
        for name in backend.joint_names:  # motors off: no torque left to hold the arm
            world.client.setJointMotorControl2(body.uid, body.joint_index[name], 0, force=0.0)
        backend.step(0.5)
        pitch = backend.measured()[0]
    # shoulder pitch > 0 lowers the arm in NAOqi: it swings down under gravity
    assert pitch > np.radians(30.0)


def test_motors_hold_the_arm_against_gravity_within_their_effort_limits() -> None:
    with open_world(default_scene(), with_demonstrator=False) as world:
        backend = world.backend("right")
        backend.reset(DRAWING_POSE)
        backend.step(1.0)
        err = np.degrees(np.abs(backend.measured() - DRAWING_POSE))
        forces = [world.client.getJointState(world.bodies["robot"].uid,
                                             world.bodies["robot"].joint_index[n])[3]
                  for n in backend.joint_names]
    efforts = [load_robot("nao").description.joint(n).effort for n in backend.joint_names]
    assert err.max() < 0.5  # a fraction of a degree of sag under the arm's weight
    assert all(abs(f) <= e * 1.001 for f, e in zip(forces, efforts, strict=True))
    assert max(abs(f) for f in forces) > 0.01  # the motors do carry a load


def test_a_fitted_board_lies_on_the_planned_pen_path(hline_targets: np.ndarray) -> None:
    board = place_board(ARM, hline_targets)
    depth = board.to_board(pen_contact_points(ARM, hline_targets))[:, 0]
    assert np.abs(depth).max() < PEN.travel_m / 2  # within half the spring's travel
    assert abs(np.degrees(board.yaw_rad)) < 30  # it faces the robot
    back = board.to_world(board.to_board([[0.1, -0.2, 0.15]])[:, 1:],
                          float(board.to_board([[0.1, -0.2, 0.15]])[0, 0]))
    np.testing.assert_allclose(back, [[0.1, -0.2, 0.15]], atol=1e-12)
    with pytest.raises(BadInput, match="at least two"):
        fit_board(np.zeros((1, 3)))


def _draw(targets: np.ndarray, board: BoardPose):
    with BACKENDS["pybullet"].open(ARM, np.radians(90.0), board) as backend:
        backend.reset(targets[0])
        ex = execute(backend, targets)
        return ex, backend.pen_trace()


def test_ink_appears_only_where_the_tip_touches_the_board(hline_targets: np.ndarray) -> None:
    board = place_board(ARM, hline_targets)
    ex, trace = _draw(hline_targets, board)
    assert trace.down.mean() > 0.9 and len(trace.strokes()) == 1
    inked = trace.uv_m[trace.down]
    assert np.all(np.isfinite(inked)) and np.ptp(inked[:, 0]) > 0.05  # a line ~9 cm long
    # the same motion with the board 5 cm further away: the pen never reaches it, no ink
    away = replace(board, centre_m=tuple(np.array(board.centre_m) + 0.05 * board.axes[0]))
    _, trace_away = _draw(hline_targets, away)
    assert not trace_away.down.any() and np.all(np.isnan(trace_away.uv_m))
    assert trace_away.force_n.max() == 0.0


def test_the_spring_bounds_the_force_when_the_board_comes_into_the_arms_path(
        hline_targets: np.ndarray) -> None:
    board = place_board(ARM, hline_targets)
    # 8 mm nearer the robot than planned: the spring takes it up, the force stays in its range
    near = replace(board, centre_m=tuple(np.array(board.centre_m) - 0.008 * board.axes[0]))
    ex, trace = _draw(hline_targets, near)
    assert trace.down.mean() > 0.9
    assert trace.force_n.max() <= PEN.rated_force_n[1] * 1.05
    assert trace.penetration_m.max() < 0.002  # the tip stays on the surface (< 2 mm)
    assert np.all(ex.reached_in_time)  # no stalled arm


def test_the_main_job_reads_the_drawing_from_the_ink() -> None:
    cfg = ImitationConfig(figure="vline", perception="oracle")
    watched = watch(cfg)
    rep = reproduce(watched, cfg)
    d = draw(watched, rep, cfg)
    assert d.source == "ink" and d.pen is not None
    assert d.robot_class == "vline" and d.shape_error is not None and d.shape_error < 0.15
    assert d.pen.inked_fraction > 0.9 and d.pen.strokes == 1
    assert PEN.rated_force_n[0] <= d.pen.mean_force_n <= PEN.rated_force_n[1]
    assert d.pen.max_penetration_mm < 2.0
    m = measure(watched, rep, d, cfg).to_json()
    assert m["drawing"]["pen"]["strokes"] == 1 and m["drawing"]["source"] == "ink"
    assert m["execution"]["tracking_error_deg"]["rms"] is not None
    # the arm's links collide, but the drawing keeps them off the board and the body
    assert m["execution"]["collisions"]["count"] == 0
    assert m["drawing"]["no_drawing_reason"] is None
    assert rep.execution.scene_rgb is not None and rep.execution.scene_rgb.shape == (480, 640, 3)


def test_the_kinematic_robot_cannot_draw_and_says_so() -> None:
    cfg = ImitationConfig(figure="vline", perception="oracle", backend="kinematic")
    watched = watch(cfg)
    rep = reproduce(watched, cfg)
    d = draw(watched, rep, cfg)
    assert rep.execution.pen is None and d.pen is None
    assert d.source == FORWARD_MODEL and d.inked_fraction is None
    assert d.no_drawing_reason is None
    assert d.robot_class == "vline"


def test_a_board_out_of_reach_is_no_drawing_and_says_so(hline_targets, tmp_path,
                                                        capsys) -> None:
    """No contact, no drawing: the pen never touches a board moved 10 cm away, so the robot
    drew nothing (no class, figure or shape error, and why), the job still writes its outputs,
    exits 0 and says so in one line on stderr."""
    from robotlib.cli import main

    out = tmp_path / "far"
    code = main(["imitate", "--figure", "hline", "--perception", "oracle", "--no-log",
                 "--board-offset-m", "0.1", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 0
    said = [line for line in err.splitlines() if "nothing was drawn" in line]
    assert said == ["nothing was drawn: the pen never touched the board (metrics.json: "
                    "drawing.no_drawing_reason)"]
    m = json.loads((out / "metrics.json").read_text())
    d = m["drawing"]
    assert d["source"] == "ink" and d["no_drawing_reason"] == "the pen never touched the board"
    assert d["robot_figure"] is None and d["robot_class"] is None
    assert d["shape_error"] is None and d["plan_shape_error"] is None and d["closure"] is None
    assert d["pen"]["strokes"] == 0 and d["pen"]["max_force_n"] == 0.0
    assert d["demo_class"] == "hline"  # the demonstration was read as ever
    assert m["config"]["board_offset_m"] == 0.1
    planned = place_board(ARM, hline_targets)  # where the joints level stands it
    moved = np.array(d["board"]["centre_m"]) - np.array(planned.centre_m)
    assert np.allclose(moved, 0.1 * planned.axes[0], atol=1e-9)  # along its normal, away
    assert m["execution"]["collisions"]["count"] == 0
    for name in ("drawing.png", "scene.png", "joints.png"):
        assert (out / name).stat().st_size > 1000


def _hline_run() -> tuple[Watched, ImitationConfig]:
    cfg = ImitationConfig(figure="hline", perception="oracle")
    return watch(cfg), cfg


@pytest.mark.parametrize("value", ["nan", "inf", "far"])
def test_a_bad_board_offset_is_bad_input(value, tmp_path, capsys) -> None:
    from robotlib.cli import main

    with pytest.raises(SystemExit) if value == "far" else contextlib.nullcontext():
        code = main(["imitate", "--figure", "hline", "--perception", "oracle", "--no-log",
                     "--board-offset-m", value, "--out", str(tmp_path / "o")])
        assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) <= 2 and "board-offset-m" in err[-1]  # argparse: usage + one line
    assert not (tmp_path / "o").exists()


def test_a_board_in_the_arm_path_is_a_collision_the_metrics_name() -> None:
    """The board pushed 4 cm towards the robot, into the path of its hand: the hand meets it
    (the arm's links collide), and metrics.json counts it and names the link."""
    watched, cfg = _hline_run()
    cfg = replace(cfg, board_offset_m=-0.04)
    rep = reproduce(watched, cfg)
    hits = measure(watched, rep, draw(watched, rep, cfg), cfg).to_json()[
        "execution"]["collisions"]
    assert hits["count"] > 0 and hits["first_time_s"] is not None
    assert hits["max_force_n"] > 0.1
    assert "r_wrist" in hits["links"] and "pen_tip" not in hits["links"]
    assert all(c["other"] == "board" for c in hits["contacts"])
    assert len(hits["contacts"]) == min(hits["count"], MAX_LISTED_CONTACTS)


def test_self_collisions_are_between_non_adjacent_links_only() -> None:
    """The hand raised over the head meets it (the forearm and the hand against the head);
    adjacent links (joined through links without shapes) never collide, in any pose."""
    adjacent = {("RBicep", "torso"), ("RBicep", "RForeArm"), ("RForeArm", "r_wrist"),
                ("pen_tip", "r_wrist"), ("Head", "torso"), ("LBicep", "torso")}
    rng = np.random.default_rng(0)
    with open_world(default_scene(), with_demonstrator=False) as world:
        backend = world.backend("right")
        backend.reset(np.radians([-90.0, -0.5, 0.0, 80.0]))  # the hand over the head
        backend.step(0.02)
        over_head = set(world.collision_trace().pairs)
        for q in rng.uniform(backend.limits[:, 0], backend.limits[:, 1], size=(40, 4)):
            backend.reset(q)
            backend.step(1.0 / 60.0)
        seen = {tuple(sorted(p)) for p in world.collision_trace().pairs}
        backend.reset(DRAWING_POSE)
        before = len(world.collision_trace().steps)
        backend.step(0.2)
        in_drawing_pose = len(world.collision_trace().steps) - before
    assert {("Head", "RForeArm"), ("Head", "r_wrist")} <= over_head
    assert not seen & adjacent
    assert in_drawing_pose == 0


def test_a_collision_trace_counts_contacts_not_steps() -> None:
    """Two pairs in contact: the wrist on the board over steps 3-5 and again at 9, the forearm
    on the head at 4: three contacts, the first at step 3, the links named once."""
    steps = np.array([3, 4, 4, 5, 9])
    trace = CollisionTrace(steps=steps, times_s=steps / 240.0,
                           link=("r_wrist", "r_wrist", "Head", "r_wrist", "r_wrist"),
                           other=("board", "board", "RForeArm", "board", "board"),
                           force_n=np.array([1.0, 4.0, 2.0, 1.0, 0.5]),
                           point_m=np.arange(15.0).reshape(5, 3))
    s = trace.summary()
    assert s["count"] == 3 and s["first_time_s"] == pytest.approx(3 / 240.0, abs=1e-12)
    assert s["max_force_n"] == pytest.approx(4.0, abs=1e-12)
    assert s["links"] == ["Head", "RForeArm", "r_wrist"]
    first, head, again = s["contacts"]
    assert (first["steps"], first["max_force_n"], first["point_m"]) == (3, 4.0, [3.0, 4.0, 5.0])
    assert (head["link"], head["other"], again["steps"]) == ("Head", "RForeArm", 1)
    empty = CollisionTrace(np.zeros(0, dtype=np.int64), np.zeros(0), (), (), np.zeros(0),
                           np.zeros((0, 3))).summary()
    assert empty == {"count": 0, "first_time_s": None, "max_force_n": 0.0, "links": [],
                     "contacts": []}


def test_the_scene_view_marks_a_collision_red() -> None:
    """A contact recorded on the board's face shows as a red ball in the scene view, and only
    while one is recorded."""
    from robotlib.backends.pybullet_backend import World
    from robotlib.pipeline.execute import scene_camera

    board = default_scene().robot_board
    with World(default_scene(), with_demonstrator=False) as world:
        world.add_board(board)
        eye, centre = scene_camera(board)

        def red() -> int:
            img = world.render_view(eye, centre, 320, 240).astype(int)
            return int(((img[..., 0] > 180) & (img[..., 1] < 60) & (img[..., 2] < 60)).sum())

        before = red()
        world.contacts["robot"].append((1, 0.0, "r_wrist", "board", 5.0, *board.centre_m))
        marked = red()
        world.contacts["robot"].clear()
        after = red()
    assert before == after == 0 and marked > 20

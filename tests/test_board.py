"""The robot's board at the path and figure levels: named boards and options put the world's
board where they say (size, distance, height, tilt back to a table, keep-outs), the pen inks a
tilted board and a table where planned, and bad values are one line and exit 2."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pybullet
import pytest

from robotlib.backends.registry import BACKENDS
from robotlib.backends.scene import board_names, default_scene, robot_board
from robotlib.backends.world import BoardPose, open_world
from robotlib.common.errors import BadInput
from robotlib.log.foxglove import _board_orientation, _board_point
from robotlib.pipeline.config import ImitationConfig
from robotlib.pipeline.execute import execute
from robotlib.pipeline.pen_plan import plan_pen
from robotlib.robots import load_robot

ARM = load_robot("nao").arm("right")
NAMED = ("default", "tilted-30", "table", "half", "keep-out-middle")


def test_the_named_boards_are_the_default_changed_as_named():
    assert set(NAMED) <= set(board_names())
    base = robot_board()
    assert base == default_scene().robot_board and base.tilt_rad == 0 and not base.keep_out_m
    assert robot_board("tilted-30") == replace(base, tilt_rad=math.radians(30.0))
    assert robot_board("half").size_m == (0.15, 0.15)
    assert robot_board("half").centre_m == base.centre_m
    assert robot_board("keep-out-middle").keep_out_m == ((-0.02, -0.02, 0.02, 0.02),)
    table = robot_board("table")
    assert table.tilt_rad == pytest.approx(math.pi / 2, abs=1e-12)
    np.testing.assert_allclose(table.axes[0], [0, 0, -1], atol=1e-12)  # looking down on it
    assert table.axes[2][2] == pytest.approx(0.0, abs=1e-12)  # v horizontal,
    assert table.axes[2] @ np.array([math.cos(table.yaw_rad), math.sin(table.yaw_rad), 0]) == (
        pytest.approx(1.0, abs=1e-12))  # pointing away from the robot


@pytest.mark.parametrize("tilt_deg", [0.0, 30.0, 90.0])
def test_a_tilted_boards_axes_turn_about_u(tilt_deg):
    vertical = robot_board()
    tilted = replace(vertical, tilt_rad=math.radians(tilt_deg))
    a, b = tilted.axes, vertical.axes
    np.testing.assert_allclose(a @ a.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(a[1], b[1], atol=1e-12)  # u is the axis
    assert a[2] @ b[2] == pytest.approx(math.cos(math.radians(tilt_deg)), abs=1e-12)
    # tilted back: up the board goes away from the drawer, along their viewing direction
    assert a[2] @ b[0] == pytest.approx(math.sin(math.radians(tilt_deg)), abs=1e-12)
    p = tilted.to_world([[0.03, -0.02]], depth_m=0.01)
    np.testing.assert_allclose(tilted.to_board(p), [[0.01, 0.03, -0.02]], atol=1e-12)
    moved = tilted.moved(0.05)
    assert moved.tilt_rad == tilted.tilt_rad
    np.testing.assert_allclose(np.subtract(moved.centre_m, tilted.centre_m), 0.05 * a[0],
                               atol=1e-12)


@pytest.mark.parametrize("name", NAMED)
def test_the_worlds_board_stands_where_the_board_says(name):
    board = robot_board(name)
    with open_world(default_scene(), with_demonstrator=False) as world:
        world.add_board(board)
        uid = world.robot_board[0]
        _, orn = world.client.getBasePositionAndOrientation(uid)
        r = np.array(world.client.getMatrixFromQuaternion(orn)).reshape(3, 3)
        # the box's x is the viewing direction into it, -y is u, z is v
        np.testing.assert_allclose(r[:, 0], board.axes[0], atol=1e-6)
        np.testing.assert_allclose(-r[:, 1], board.axes[1], atol=1e-6)
        np.testing.assert_allclose(r[:, 2], board.axes[2], atol=1e-6)
        # rays along the normal meet the surface at the board point, inside it only
        w, h = board.size_m
        uv = np.array([[0.0, 0.0], [0.45 * w, 0.45 * h], [-0.45 * w, -0.3 * h],
                       [0.55 * w, 0.0], [0.0, -0.55 * h]])
        starts, ends = board.to_world(uv, -0.05), board.to_world(uv, 0.05)
        hits = world.client.rayTestBatch(starts.tolist(), ends.tolist())
    for k, hit in enumerate(hits):
        if k < 3:
            assert hit[0] == uid
            np.testing.assert_allclose(board.to_board(hit[3]), [0.0, *uv[k]], atol=1e-5)
        else:
            assert hit[0] != uid  # beyond the board's edge


@pytest.mark.parametrize("name, stroke", [
    ("tilted-30", [[-0.03, -0.01], [0.03, -0.01]]),
    ("table", [[-0.02, -0.01], [0.04, -0.01]]),
])
def test_ink_lands_on_a_tilted_board_and_a_table_where_planned(name, stroke):
    board = robot_board(name)
    plan = plan_pen(ARM, board, [np.array(stroke)])
    assert plan.reached.all()
    with BACKENDS["pybullet"].open(ARM, np.radians(90.0), board) as backend:
        backend.reset(plan.q[0])
        execute(backend, plan.q)
        trace, collisions = backend.pen_trace(), backend.collision_trace()
    assert trace is not None and trace.board == board
    ink = trace.uv_m[trace.down]
    assert len(ink) > 10 and len(trace.strokes()) == 1
    a, b = np.array(stroke)
    t = np.clip((ink - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
    off = np.linalg.norm(ink - (a + t[:, None] * (b - a)), axis=1)
    assert off.max() < 0.003  # on the planned line to 3 mm, read back in board u, v
    assert np.ptp(ink[:, 0]) > 0.8 * np.linalg.norm(b - a)
    assert collisions is not None and collisions.summary()["count"] == 0


@pytest.mark.parametrize("values, says", [
    ([0.2, -0.1, 0.0, 0.3, 0.2], "got 5"),
    ([0.2, -0.1, 0.0, 0.3, 0.2, 0.1, 0.0, 0.1], "got 8"),
    ([0.2, -0.1, 0.0, 0.3, float("nan"), 0.1], "finite numbers"),
    ([0.2, "a", 0.0, 0.3, 0.2, 0.1], "list of numbers"),
    (None, "list of numbers"),
])
def test_a_malformed_board_list_from_the_robot_is_one_clear_error(values, says):
    with pytest.raises(BadInput, match=says):
        BoardPose.from_list(values)


def test_a_board_as_a_robot_memory_list_and_a_log_without_tilt_read_back():
    board = BoardPose((0.2, -0.1, 0.0), 0.3, (0.2, 0.1), 0.5, ((-0.01, -0.01, 0.0, 0.02),))
    assert BoardPose.from_list(board.to_list()) == board
    old = BoardPose.from_list([0.2, -0.1, 0.0, 0.3, 0.2, 0.1])  # written before the tilt
    assert old == BoardPose((0.2, -0.1, 0.0), 0.3, (0.2, 0.1))
    # the station's export of a pen message, with and without the tilt
    msg = {"centre_m": list(board.centre_m), "yaw_rad": board.yaw_rad,
           "tilt_rad": board.tilt_rad}
    np.testing.assert_allclose(_board_point(msg, 0.03, -0.02, 0.01),
                               board.to_world([0.03, -0.02], 0.01), atol=1e-12)
    q = _board_orientation(msg)
    r = np.array(pybullet.getMatrixFromQuaternion([q["x"], q["y"], q["z"], q["w"]])
                 ).reshape(3, 3)
    np.testing.assert_allclose(r[:, 0], board.axes[0], atol=1e-9)
    del msg["tilt_rad"]
    np.testing.assert_allclose(_board_point(msg, 0.03, -0.02), replace(
        board, tilt_rad=0.0).to_world([0.03, -0.02]), atol=1e-12)


def test_the_config_builds_the_board_of_its_options():
    cfg = ImitationConfig(figure="circle", level="figure", board="half", board_tilt_deg=20.0,
                          board_height_m=0.05, board_distance_m=0.2,
                          board_keep_out=((-0.01, -0.01, 0.01, 0.01),))
    b = cfg.robot_board
    assert b.size_m == (0.15, 0.15) and b.tilt_rad == pytest.approx(math.radians(20.0))
    assert b.centre_m[0] == 0.2 and b.centre_m[2] == 0.05
    assert b.keep_out_m == ((-0.01, -0.01, 0.01, 0.01),)
    # a recorded configuration (lists for tuples) builds the same board
    again = ImitationConfig.from_json(cfg.to_json(), "test")
    assert again.robot_board == b and again == cfg
    with pytest.raises(BadInput, match="path and figure levels"):
        ImitationConfig(figure="circle", level="joints", board="table")


@pytest.mark.parametrize("args, message", [
    (["--board", "wall"], "invalid choice: 'wall'"),
    (["--board-tilt-deg", "120"], "--board-tilt-deg must be a finite number >= 0 and <= 90"),
    (["--board-tilt-deg", "nan"], "--board-tilt-deg must be a finite number"),
    (["--board-size-m=-0.3,0.3"], "--board-size-m (each side, metres) must be"),
    (["--board-size-m", "0.3"], "a board size is 2 comma-separated numbers"),
    (["--board-distance-m", "nan"], "--board-distance-m must be a finite number > 0"),
    (["--board-height-m", "5"], "--board-height-m must be a finite number >= -1 and <= 1"),
    (["--board-keep-out", "0.1,0.1,0.5,0.2"], "is not inside the 0.3 x 0.3 m board"),
    (["--board-keep-out", "0.1,0.1,0.0,0.2"], "--board-keep-out needs U0 < U1 and V0 < V1"),
    (["--board-keep-out", "a,b,c,d"], "a keep-out region is 4 numbers"),
])
def test_bad_board_options_are_one_line_exit_2(tmp_path, args, message):
    proc = subprocess.run([sys.executable, "-m", "robotlib.cli", "imitate", "--figure",
                           "circle", "--level", "figure", *args, "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()


def test_a_board_option_at_the_joints_level_and_an_unknown_evaluate_board_exit_2(tmp_path):
    for cmd in (["imitate", "--figure", "circle", "--board", "table"],
                ["evaluate", "--figures", "circle", "--level", "figure", "--boards",
                 "default,wall"]):
        proc = subprocess.run([sys.executable, "-m", "robotlib.cli", *cmd, "--out",
                               str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
        lines = [line for line in proc.stderr.splitlines() if line.strip()]
        assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert "path and figure levels" in proc.stderr or "wall" in proc.stderr


def test_a_figure_that_cannot_be_drawn_beside_the_keep_outs_exits_1(tmp_path):
    out = tmp_path / "o"
    proc = subprocess.run([sys.executable, "-m", "robotlib.cli", "imitate", "--figure", "circle",
                           "--level", "figure", "--perception", "oracle", "--backend",
                           "kinematic", "--board-keep-out=-0.15,-0.15,0.15,0.15", "--out",
                           str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 1, proc.stderr
    assert "cannot be drawn" in proc.stderr and "0 of them" in proc.stderr
    assert "Traceback" not in proc.stderr and not (out / "metrics.json").exists()


@pytest.mark.slow
def test_metrics_json_describes_the_board_and_the_layout(tmp_path):
    out = tmp_path / "o"
    proc = subprocess.run([sys.executable, "-m", "robotlib.cli", "imitate", "--figure", "circle",
                           "--level", "figure", "--perception", "oracle", "--backend",
                           "kinematic", "--board", "keep-out-middle", "--no-log", "--out",
                           str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / "metrics.json").read_text())
    d = m["drawing"]
    assert d["board"]["keep_out_m"] == [[-0.02, -0.02, 0.02, 0.02]]
    assert d["board"]["tilt_deg"] == 0.0 and m["config"]["board"] == "keep-out-middle"
    assert d["board_layout"]["mode"] == "scaled" and d["board_layout"]["figures"] == 1
    u0, v0, u1, v1 = d["board_layout"]["figure_boxes_m"][0]
    assert u1 <= -0.02 or u0 >= 0.02 or v1 <= -0.02 or v0 >= 0.02  # beside the keep-out


def test_a_thin_board_keeps_only_the_pens_border_where_a_program_needs_it():
    """Two squares on the board tilted 30 deg back: its 3.5 cm region less the thin region's
    border leaves room for squares too small to read; inside the pen's own border they are
    legible, and inside the region."""
    from robotlib.gesture.layout import LEGIBLE_SIZE_M, plan_layout
    from robotlib.pipeline.config import FIGURE
    from robotlib.pipeline.goal import (
        PEN_BORDER_M,
        SMALL_REGION_MARGIN_SHARE,
        board_strokes,
    )
    from robotlib.pipeline.pen_plan import lift_height
    from robotlib.pipeline.pen_reach import comfortable_region

    arm = load_robot("nao").arm("right")
    board = robot_board("tilted-30")
    square = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1]])
    program = ((square,), (square + [0.3, 0.0],))
    region = comfortable_region("nao", board, lift_height(arm))
    thin = SMALL_REGION_MARGIN_SHARE * min(region.size_m)
    assert not plan_layout(program, region, (), thin, ["square"] * 2).legible(["square"] * 2)
    placed = board_strokes(arm, program, board, FIGURE, ["square", "square"])
    for p in placed.layout.figures:
        pts = np.concatenate(p.strokes)
        assert np.ptp(pts, axis=0).max() >= LEGIBLE_SIZE_M["square"] - 1e-9
        assert pts[:, 1].min() >= region.v0_m + PEN_BORDER_M - 1e-9
        assert pts[:, 1].max() <= region.v1_m - PEN_BORDER_M + 1e-9

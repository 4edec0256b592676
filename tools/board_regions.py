"""The pen's comfortable region on each named board of robotlib/scenes/imitation.toml, and on
horizontal tables over a grid of centres (``--tables``): where the layout can draw.

    python tools/board_regions.py [--robot nao] [--tables]
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace

from robotlib.backends.scene import board_names, robot_board
from robotlib.common.errors import BadInput
from robotlib.pipeline.pen_plan import lift_height
from robotlib.pipeline.pen_reach import comfortable_region
from robotlib.robots import load_robot

TABLE_XS_M = (0.10, 0.14, 0.18)  # the table centres' distances ahead of the torso
TABLE_ZS_M = (-0.06, -0.02, 0.02, 0.06)  # and heights


def describe(robot: str, name: str, board_name: str = "default", **changes: object) -> str:
    board = robot_board(board_name)
    board = replace(board, **changes) if changes else board
    try:
        r = comfortable_region(robot, board, lift_height(load_robot(robot).arm("right")))
    except BadInput as exc:
        return f"{name}: none ({exc})"
    return (f"{name}: u {r.u0_m:+.3f}..{r.u1_m:+.3f}, v {r.v0_m:+.3f}..{r.v1_m:+.3f} m = "
            f"{100 * r.size_m[0]:.1f} x {100 * r.size_m[1]:.1f} cm; keep-outs "
            f"{list(board.keep_out_m)}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="nao")
    p.add_argument("--tables", action="store_true")
    args = p.parse_args()
    for name in board_names():
        print(describe(args.robot, name, name), flush=True)
    if args.tables:
        y = robot_board("table").centre_m[1]
        for x in TABLE_XS_M:
            for z in TABLE_ZS_M:
                print(describe(args.robot, f"table at x={x} z={z}", "table",
                               centre_m=(x, y, z), tilt_rad=math.radians(90.0)), flush=True)


if __name__ == "__main__":
    main()

"""`robotlib demo`: the main job on its embedded default (what `make demo` runs).

The simulated demonstrator draws the default circle (or --figure's program); the simulated
Nao watches through its top camera, perceives the stick figure (perspective method), converts
it with the trained inverse models, smooths it and redraws the circle in PyBullet. Written to
--out: metrics.json, drawing.png, joints.png, perception.mcap, and camera_view.png (one frame
of what it saw).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from robotlib.commands.imitate import figure_program
from robotlib.commands.shared.console import hooks
from robotlib.commands.shared.options import SubParsers, add_force

#: The file demo writes beside imitate's.
CAMERA_VIEW = "camera_view.png"


def register(sub: SubParsers) -> None:
    p = sub.add_parser("demo", help="run the main job on its default", description=__doc__)
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    p.add_argument("--figure", type=figure_program, default="circle", metavar="PROGRAM",
                   help="the figure or program of figures drawn, as robotlib imitate "
                        "--figure takes it (default: circle)")
    add_force(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from robotlib.pipeline.config import ImitationConfig
    from robotlib.pipeline.demonstration import demonstration
    from robotlib.pipeline.frame_step import camera_view
    from robotlib.pipeline.job import IMITATE_OUTPUTS, imitate
    from robotlib.pipeline.run_plots import plot_camera_view

    config = ImitationConfig(figure=args.figure)

    def camera(stage: Path) -> None:
        demo = demonstration(config)
        middle = len(demo.demo_q) // 2
        plot_camera_view(stage / CAMERA_VIEW, camera_view(config.robot, demo.demo_q[middle]),
                         config.robot)

    imitate(config, args.out, force=args.force, names=(*IMITATE_OUTPUTS, CAMERA_VIEW),
            extra=camera, hooks=hooks())
    return 0

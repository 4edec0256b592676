"""`robotlib view`: render the robot's camera view of the default scene to a PNG."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from robotlib.commands.shared.options import SubParsers
from robotlib.common.errors import BadInput


def _angles(text: str) -> np.ndarray:
    try:
        values = np.radians([float(v) for v in text.split(",")])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected four numbers in degrees, got {text!r}") from None
    if values.shape != (4,) or not np.all(np.isfinite(values)):
        raise argparse.ArgumentTypeError(f"expected four finite numbers in degrees, got {text!r}")
    return values


def register(sub: SubParsers) -> None:
    p = sub.add_parser("view", help="render the robot's camera view of the default scene",
                       description=__doc__)
    p.add_argument("--out", type=Path, required=True, help="PNG file to write")
    p.add_argument("--force", action="store_true",
                   help="replace an existing --out file (never a link, folder or device)")
    p.add_argument("--robot", choices=("nao", "nao-v5"), default="nao")
    p.add_argument("--demonstrator-joints", type=_angles, default=np.radians([0, 0, 0, 0]),
                   metavar="E,F,T,ELBOW",
                   help="the demonstrator's shoulder elevation, flexion, twist and elbow, "
                        "degrees (default: the registration pose, arm stretched out)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from robotlib.common.output_files import check_destination, staged_file
    from robotlib.pipeline.frame_step import camera_view
    from robotlib.pipeline.run_plots import plot_camera_view

    if args.out.suffix.lower() != ".png":
        raise BadInput(f"--out must be a .png file, got {args.out}")
    # checked before the render, written beside it and moved into place
    # (robotlib.common.output_files)
    out = check_destination(args.out, "file", overwrite=args.force)
    view = camera_view(args.robot, args.demonstrator_joints)
    with staged_file(out, overwrite=args.force) as tmp:
        counts = plot_camera_view(tmp, view, args.robot)
    print(f"wrote {out}: {counts}")
    return 0

"""`robotlib imitate`: the demonstrator draws, the robot watches through its camera and
redraws; results and plots are written to --out (metrics.json, drawing.png, joints.png)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from robotlib.backends.registry import BACKENDS
from robotlib.commands.shared.console import Publisher, hooks
from robotlib.commands.shared.options import (
    SubParsers,
    add_force,
    add_live,
    frame_rate,
    numbers,
    seed,
)
from robotlib.common.errors import BadInput
from robotlib.motion import FRAMES as MOTION_FRAMES
from robotlib.motion.figures import FIGURES
from robotlib.motion.program import parse_program
from robotlib.pipeline.config import LEVELS, ImitationConfig
from robotlib.pipeline.inverse import INVERSE_MODELS
from robotlib.pipeline.stick_figure_step import SOURCES


def add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--perception", choices=SOURCES.names, default="perspective",
                   help="stick-figure perception (default: perspective)")
    p.add_argument("--robot", choices=("nao", "nao-v5"), default="nao")
    p.add_argument("--backend", choices=BACKENDS.names, default="pybullet")
    p.add_argument("--inverse", choices=INVERSE_MODELS.names, default="nets",
                   help="the thesis's neural inverse models, or the exact closed form")
    p.add_argument("--colour-table", type=Path, help="colour table file (default: the trained "
                   "default)")
    p.add_argument("--inverse-models", type=Path, help="inverse model file (default: the "
                   "trained default for the robot)")
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--out", type=Path, required=True, help="output folder")
    add_force(p)


def figure_program(text: str) -> str:
    """A figure or a program of figures (`robotlib.motion.program.parse_program`)."""
    try:
        parse_program(text)
    except BadInput as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def add_demonstration(p: argparse.ArgumentParser, several: bool = False) -> None:
    """The demonstration's options (``several``: a program of figures, recordings repeated)."""
    src = p.add_mutually_exclusive_group(required=True)
    if several:
        src.add_argument("--figure", type=figure_program, metavar="PROGRAM",
                         help=f"a figure ({', '.join(FIGURES)}) or a program of them drawn in "
                              "order, side by side: KIND[*N][:key=value,...] joined by commas "
                              "(circle,line-left; circle*3)")
        src.add_argument("--motion", type=Path, action="append",
                         help="a recorded motion: .bvh, .c3d or .trc; repeated, the "
                              "recordings are done one after another, each from rest to rest")
        p.add_argument("--no-rest-between", action="store_true",
                       help="a program's arm turns straight from one figure to the next "
                            "instead of resting (hanging) between them")
    else:
        src.add_argument("--figure", choices=FIGURES)
        src.add_argument("--motion", type=Path, help="a recorded motion: .bvh, .c3d or .trc")
    p.add_argument("--markers", help="ROLE=NAME,... names of the recording's points "
                   "(roles: right_shoulder, right_elbow, right_wrist, left_shoulder, pelvis)")
    p.add_argument("--noise", type=float, default=2.0, metavar="SIGMA",
                   help="camera noise on Y and U/V, 8-bit code values (default 2)")
    p.add_argument("--from-rest", action="store_true",
                   help="a scripted figure starts and ends with the arm hanging, as a person's")
    p.add_argument("--phase", type=float, default=0.0, metavar="FRACTION",
                   help="where a recording's first camera frame falls after its first sample, "
                        "as a fraction of a frame, 0 <= FRACTION < 1 (default 0)")
    p.add_argument("--motion-frame", choices=MOTION_FRAMES,
                   help="a recording's arm: world (the hand where it went, in the performer's "
                        "stance, retargeted onto the puppet's arm by the wrist; the default at "
                        "the path and figure levels) or body (its posture in the torso of each "
                        "sample; the default at the joints level)")
    p.add_argument("--fps", type=frame_rate, metavar="RATE",
                   help="the robot's camera rate, frames per second (the Nao's runs at 15 or "
                        f"30; default: {scene_fps(False):g} for --figure, {scene_fps(True):g} "
                        "for --motion, from robotlib/scenes/imitation.toml)")


def scene_fps(recording: bool) -> float:
    """The camera rate of the scene (`[scene]`, or `[recording]` for recorded motion)."""
    from robotlib.backends.scene import default_scene

    return default_scene(recording=recording).camera_fps


def add_level(p: argparse.ArgumentParser) -> None:
    p.add_argument("--level", choices=LEVELS,
                   help="what the robot imitates: the arm's joints (the thesis), the hand's "
                        "path on the drawing plane, or the figure it makes (default: joints "
                        "for --figure, figure for --motion)")


def register(sub: SubParsers) -> None:
    p = sub.add_parser("imitate", help="watch a demonstration and redraw it", description=__doc__)
    add_demonstration(p, several=True)
    add_level(p)
    add_common(p)
    p.add_argument("--board-offset-m", type=float, default=0.0, metavar="DX",
                   help="stand the robot's board DX metres further along its normal than where "
                        "it is planned (away from the robot; negative: towards it), unknown to "
                        "the plan: out of reach the pen leaves no ink, in the arm's path the "
                        "arm collides (default 0)")
    add_board(p)
    p.add_argument("--no-log", action="store_true", help="do not write the perception log")
    p.add_argument("--publish", type=int, metavar="PORT",
                   help="stream every message to a station listening on 127.0.0.1:PORT "
                        "(station serve --listen PORT)")
    add_robot(p)
    p.set_defaults(func=run)


def add_board(p: argparse.ArgumentParser) -> None:
    """The robot's board at the path and figure levels (robotlib.backends.scene.robot_board)."""
    from robotlib.backends.scene import board_names

    g = p.add_argument_group("the robot's board (path and figure levels)")
    g.add_argument("--board", choices=board_names(), default="default",
                   help="a named board of robotlib/scenes/imitation.toml (default: default)")
    g.add_argument("--board-size-m", type=numbers("a board size", 2), metavar="W,H",
                   help="its width and height, metres")
    g.add_argument("--board-distance-m", type=float, metavar="X",
                   help="its centre's distance ahead of the robot's torso, metres")
    g.add_argument("--board-height-m", type=float, metavar="Z",
                   help="its centre's height above the robot's torso origin, metres")
    g.add_argument("--board-tilt-deg", type=float, metavar="DEG",
                   help="tilted back about its horizontal axis: 0 vertical .. 90 a table")
    g.add_argument("--arm-start", metavar="NAME|P,R,Y,E",
                   help="the arm's start posture: one of robotlib/scenes/imitation.toml's "
                        "[arm_postures] (rest, raised, side, folded) or four joint angles in "
                        "degrees; the pen comes to the board from there clear of it (default: "
                        "the arm starts over the first stroke)")
    g.add_argument("--board-keep-out", type=numbers("a keep-out region", 4), action="append",
                   metavar="U0,V0,U1,V1", help="a rectangle of the board (metres from its "
                   "centre, u right, v up the board) never drawn in; repeat for more")


def board_options(args: argparse.Namespace) -> dict[str, Any]:
    """The board options of the command line, as `ImitationConfig` fields."""
    return {"board": getattr(args, "board", "default"),
            "board_size_m": getattr(args, "board_size_m", None),
            "board_distance_m": getattr(args, "board_distance_m", None),
            "board_height_m": getattr(args, "board_height_m", None),
            "board_tilt_deg": getattr(args, "board_tilt_deg", None),
            "board_keep_out": None if getattr(args, "board_keep_out", None) is None
            else tuple(args.board_keep_out),
            "arm_start": getattr(args, "arm_start", None)}


def speed_fraction(text: str) -> float:
    """The arm's speed as a fraction of its joints' maximum speeds."""
    from robotlib.backends.naoqi_client import SPEED_FRACTION_CAP

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a speed fraction is a number, got {text!r}") from None
    if not (math.isfinite(value) and 0 < value <= SPEED_FRACTION_CAP):
        raise argparse.ArgumentTypeError(f"a speed fraction is in (0, {SPEED_FRACTION_CAP:g}], "
                                         f"got {text!r}")
    return value


def add_robot(p: argparse.ArgumentParser) -> None:
    """The options of a live run on a robot through NAOqi (robotlib.pipeline.live)."""
    g = p.add_argument_group("a robot through NAOqi")
    add_live(g, "watch and draw on this robot (a Nao, or robotlib naoqi-sim) instead of the "
             "in-process world; --fps is then 15 or 30", "the demonstration lasts this long "
             "(default: found online, the arm back at rest for 1 s)")
    g.add_argument("--speed-fraction", type=speed_fraction, default=None,
                   help="the arm's speed, a fraction of its joints' maximum (default and "
                        "highest: 0.2)")
    g.add_argument("--start-posture", metavar="NAME",
                   help="ALRobotPosture's posture to take first (e.g. StandInit; moves the "
                        "whole robot: default none)")
    g.add_argument("--dry-run", action="store_true",
                   help="connect, read the arm's limits and one camera image, move nothing")


def live_options(args: argparse.Namespace) -> object:
    """The live run's options (BadInput for ones that need --robot-url or a camera rate the
    Nao does not have)."""
    from robotlib.backends.naoqi_client import SPEED_FRACTION_CAP, check_url
    from robotlib.pipeline.live import LiveOptions

    if args.robot_url is None:
        for name in ("speed_fraction", "duration", "start_posture"):
            if getattr(args, name) is not None:
                raise BadInput(f"--{name.replace('_', '-')} needs --robot-url")
        if args.dry_run:
            raise BadInput("--dry-run needs --robot-url")
        return None
    fps = scene_fps(args.motion is not None) if args.fps is None else args.fps
    if fps not in (15, 30):
        raise BadInput(f"the Nao's camera runs at 15 or 30 fps, got --fps {fps:g}")
    return LiveOptions(url=check_url(args.robot_url), fps=int(fps),
                       speed_fraction=args.speed_fraction or SPEED_FRACTION_CAP,
                       duration_s=args.duration, dry_run=args.dry_run,
                       start_posture=args.start_posture)


def config_from_args(args: argparse.Namespace) -> ImitationConfig:
    if args.markers and not args.motion:
        raise BadInput("--markers names the points of a --motion recording")
    motions = args.motion or []
    if args.no_rest_between and args.figure is None:
        raise BadInput("--no-rest-between applies to a --figure program")
    return ImitationConfig(
        figure=args.figure, motion_path=motions[0] if motions else None,
        more_motions=tuple(motions[1:]), rest_between=not args.no_rest_between,
        markers=args.markers,
        perception=args.perception, robot=args.robot, backend=args.backend,
        inverse=args.inverse, seed=args.seed, colour_table=args.colour_table,
        inverse_models=args.inverse_models, noise_sigma=args.noise,
        level=args.level or "auto", from_rest=args.from_rest, fps=args.fps, phase=args.phase,
        motion_frame=args.motion_frame or "auto",
        board_offset_m=getattr(args, "board_offset_m", 0.0), **board_options(args))


def run(args: argparse.Namespace) -> int:
    from robotlib.pipeline.job import imitate

    options = live_options(args)
    config = config_from_args(args)
    if options is not None:
        from robotlib.pipeline.live import LiveOptions, imitate_live

        assert isinstance(options, LiveOptions)
        if args.publish is not None:
            raise BadInput("--publish is for the in-process run")
        imitate_live(config, args.out, options, write_log=not args.no_log, force=args.force,
                     hooks=hooks())
        return 0
    port = args.publish
    if port is not None and not 0 < port < 65536:
        raise BadInput(f"--publish needs a port in 1..65535, got {port}")
    imitate(config, args.out, write_log=not args.no_log, force=args.force,
            stream=None if port is None else lambda: Publisher(port), hooks=hooks())
    return 0

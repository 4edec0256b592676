"""`robotlib naoqi-sim`: a simulated Nao served over NAOqi on a local address: the PyBullet
world of `imitate` (the demonstrator, the boards, the pen, gravity, motors) behind ALMotion,
ALVideoDevice, ALRobotPosture and ALMemory. The demonstrator starts when the camera is first
subscribed. Runs until Ctrl-C or SIGTERM; prints the URL it listens on."""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from types import FrameType

from robotlib.commands.shared.options import SubParsers, frame_rate, seed
from robotlib.common.errors import BadInput
from robotlib.motion.figures import FIGURES


def register(sub: SubParsers) -> None:
    p = sub.add_parser("naoqi-sim", help="serve a simulated Nao over NAOqi",
                       description=__doc__)
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--figure", choices=FIGURES)
    src.add_argument("--motion", type=Path, help="a recorded motion: .bvh, .c3d or .trc")
    p.add_argument("--markers", help="ROLE=NAME,... names of the recording's points")
    p.add_argument("--listen", default="tcp://127.0.0.1:9559",
                   help="the address to serve on (default tcp://127.0.0.1:9559; port 0: any "
                        "free port, printed)")
    p.add_argument("--speed", type=float, default=1.0,
                   help="simulated seconds per wall-clock second (default 1: real time)")
    p.add_argument("--fps", type=int, choices=(15, 30), default=None,
                   help="the camera rate the demonstration is prepared at (a client may "
                        "subscribe at the other; default: the scene's)")
    p.add_argument("--throttle-fps", type=frame_rate, metavar="RATE",
                   help="serve only this many of the camera's frames per second (a slow "
                        "camera link: the others are lost)")
    p.add_argument("--robot", choices=("nao", "nao-v5"), default="nao")
    p.add_argument("--from-rest", action="store_true",
                   help="a scripted figure starts and ends with the arm hanging")
    p.add_argument("--noise", type=float, default=2.0, metavar="SIGMA",
                   help="camera noise on Y and U/V, 8-bit code values (default 2)")
    p.add_argument("--seed", type=seed, default=0)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from robotlib.naoqi.sim import SimNao, serve
    from robotlib.pipeline.config import ImitationConfig

    if args.markers and not args.motion:
        raise BadInput("--markers names the points of a --motion recording")
    if args.motion is not None and not args.motion.is_file():
        raise BadInput(f"{args.motion}: no such file")
    config = ImitationConfig(figure=args.figure, motion_path=args.motion, markers=args.markers,
                             robot=args.robot, seed=args.seed, noise_sigma=args.noise,
                             from_rest=args.from_rest, fps=args.fps)
    sim = SimNao(config, speed=args.speed, throttle_fps=args.throttle_fps)

    def stop(signum: int, frame: FrameType | None) -> None:
        sim.stop()

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    serve(sim, args.listen, lambda url: print(f"naoqi-sim: listening on {url}", flush=True))
    print("naoqi-sim: stopped", file=sys.stderr)
    return 0

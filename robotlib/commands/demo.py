"""`robotlib demo`: the main job on its embedded default (what `make demo` runs).

The simulated demonstrator draws the default circle; the simulated Nao watches through its top
camera, perceives the stick figure (perspective method), converts it with the trained inverse
models, smooths it and redraws the circle in PyBullet. Written to --out: metrics.json,
drawing.png, joints.png, perception.mcap, and camera_view.png (one frame of what it saw).
"""

from __future__ import annotations

from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("demo", help="run the main job on its default", description=__doc__)
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    p.set_defaults(func=run)


def run(args) -> int:
    from robotlib.backends.scene import Scene
    from robotlib.imitation.job import run_imitation
    from robotlib.imitation.run import ImitationConfig, demonstration
    from robotlib.sim.views import save_camera_view

    config = ImitationConfig(figure="circle")
    run_imitation(config, args.out)
    demo = demonstration(config)
    middle = len(demo.demo_q) // 2
    print(save_camera_view(args.out / "camera_view.png", Scene(), demo.demo_q[middle]))
    return 0

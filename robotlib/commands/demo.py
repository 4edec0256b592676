"""`robotlib demo`: the main job on its embedded default (what `make demo` runs).

Until the imitation chain lands, this renders the robot's camera view of the default scene.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def register(sub) -> None:
    p = sub.add_parser("demo", help="run the main job on its default", description=__doc__)
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    p.set_defaults(func=run)


def run(args) -> int:
    from robotlib.backends.scene import Scene
    from robotlib.sim.views import save_camera_view

    args.out.mkdir(parents=True, exist_ok=True)
    print(save_camera_view(args.out / "camera_view.png", Scene(),
                           np.radians([-60.0, 10.0, 43.0, 118.0])))  # drawing the circle
    return 0

"""`robotlib train`: rebuild the trained artefacts from a seed (what `make models` runs).

- ``colour-table``: a GRNN colour table from labelled rendered frames of the default scene
  (or from image/mask pairs labelled with the station's labeler);
- ``inverse``: the thesis's three inverse-model networks for a robot's arm;
- ``all``: both, into robotlib/models/.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from robotlib.commands.shared.options import SubParsers, seed
from robotlib.inverse.workspace import WORKSPACES


def register(sub: SubParsers) -> None:
    p = sub.add_parser("train", help="rebuild trained artefacts from a seed",
                       description=__doc__)
    what = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    ct = what.add_parser("colour-table", help="train the colour table")
    ct.add_argument("--frames", type=int, default=60, help="rendered training frames")
    ct.add_argument("--seed", type=seed, default=0)
    ct.add_argument("--out", type=Path, help="table file (default: the project's default)")
    ct.add_argument("--report", type=Path, help="folder for the sigma and resolution plots")
    ct.add_argument("--images", type=Path, nargs="+", help="train on these images instead of "
                    "rendered frames (with --masks, e.g. made by `station label`)")
    ct.add_argument("--masks", type=Path, nargs="+", help="one label mask PNG per image")
    ct.add_argument("--classes", type=Path, help="colour classes JSON (default: the thesis's "
                    "six plus none)")
    ct.add_argument("--yuv-png", action="store_true", help="the images hold YUV in their "
                    "R, G, B channels (as Aibo frames do)")
    add_force(ct, "--report")
    ct.set_defaults(func=run_colour_table)
    inv = what.add_parser("inverse", help="train the inverse models")
    inv.add_argument("--robot", choices=("nao", "nao-v5"), default="nao")
    inv.add_argument("--seed", type=seed, default=0)
    inv.add_argument("--out", type=Path, help="model file (default: the project's default)")
    inv.add_argument("--report", type=Path, help="folder for the learning curves")
    inv.add_argument("--workspace", choices=WORKSPACES, default="drawing",
                     help="the thesis's drawing workspace (21 x 29 shoulder grid), or a wide one "
                          "for recorded motion (the arm hanging to raised overhead)")
    add_force(inv, "--report")
    inv.set_defaults(func=run_inverse)
    al = what.add_parser("all", help="everything make models builds")
    al.add_argument("--seed", type=seed, default=0)
    add_force(al, "out/models")
    al.set_defaults(func=run_all)


def add_force(p: argparse.ArgumentParser, folder: str) -> None:
    p.add_argument("--force", action="store_true",
                   help=f"replace a previous run's plots in {folder} (its other files are kept)")


def run_colour_table(args: argparse.Namespace) -> int:
    from robotlib.models import DEFAULT_COLOUR_TABLE
    from robotlib.training.colour_table import train_default_colour_table

    if getattr(args, "images", None) or getattr(args, "masks", None):
        return _train_from_labels(args)
    from robotlib.common.output_files import check_output_folder
    from robotlib.training.colour_table import REPORT_FILES

    if args.report is not None:
        check_output_folder(args.report, REPORT_FILES, force=getattr(args, "force", False),
                            what="--report")
    out = args.out or DEFAULT_COLOUR_TABLE
    train_default_colour_table(out, n_frames=args.frames, seed=args.seed, report=args.report)
    return 0


def run_inverse(args: argparse.Namespace) -> int:
    from robotlib.common.output_files import check_output_folder
    from robotlib.inverse import nets_file
    from robotlib.inverse.nets import REPORT_FILES, train_inverse_models
    from robotlib.inverse.workspace import WIDE_HYPERPARAMETERS, wide_workspace
    from robotlib.models import inverse_model_path
    from robotlib.robots import load_robot

    if args.report is not None:
        check_output_folder(args.report, REPORT_FILES, force=getattr(args, "force", False),
                            what="--report")
    robot = load_robot(args.robot)
    workspace = getattr(args, "workspace", "drawing")
    out = args.out or inverse_model_path(robot.name, "right", workspace)
    extra = {}
    if workspace == "wide":
        extra = {"workspace": wide_workspace(robot.arm("right")), **WIDE_HYPERPARAMETERS}
    models = train_inverse_models(robot=args.robot, arm="right", seed=args.seed,
                                  progress=True, plot_dir=args.report, **extra)
    nets_file.save(models, out)
    print(f"wrote {out}")
    return 0


def run_all(args: argparse.Namespace) -> int:
    from robotlib.common.output_files import check_output_folder
    from robotlib.inverse.nets import REPORT_FILES as INVERSE_PLOTS
    from robotlib.training.colour_table import REPORT_FILES as TABLE_PLOTS

    report = Path("out") / "models"  # the plots beside the run, not in the package
    runs = [("colour-table", None, None)] + [
        (f"inverse-{robot}-{workspace}", robot, workspace)
        for robot in ("nao", "nao-v5") for workspace in ("drawing", "wide")]
    for name, _, _ in runs:  # every folder checked before the first training
        check_output_folder(report / name, TABLE_PLOTS if name == "colour-table"
                            else INVERSE_PLOTS, force=args.force, what="--report")
    for name, robot, workspace in runs:
        if robot is None:
            run_colour_table(argparse.Namespace(out=None, frames=60, seed=args.seed,
                                                report=report / name, force=args.force))
        else:
            run_inverse(argparse.Namespace(robot=robot, seed=args.seed, out=None,
                                           workspace=workspace, report=report / name,
                                           force=args.force))
    return 0


def _train_from_labels(args: argparse.Namespace) -> int:
    from robotlib.common.errors import BadInput
    from vision import table_file
    from vision.labels import class_counts, load_training_set
    from vision.table_training import train_colour_table

    if not (args.images and args.masks):
        raise BadInput("--images and --masks go together, one mask per image")
    if args.out is None:
        raise BadInput("give --out for a table trained on your own images (the default table "
                       "belongs to the simulated scene)")
    frames, masks, classes = load_training_set(args.images, args.masks, args.classes,
                                               yuv_png=args.yuv_png)
    counts = class_counts(masks, classes)
    table = train_colour_table(frames, masks, classes=classes, seed=args.seed, provenance={
        "source": "labelled images", "images": [str(p) for p in args.images],
        "masks": [str(p) for p in args.masks], "labelled_pixels": counts})
    args.out.parent.mkdir(parents=True, exist_ok=True)
    table_file.save(table, args.out)
    print(f"wrote {args.out}: sigma {table.sigma:g}; labelled pixels "
          + ", ".join(f"{k} {v}" for k, v in counts.items()))
    return 0

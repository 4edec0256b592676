"""Real images: label an Aibo ERS-7 frame with seeds, train a colour table, check it on another.

The shared data (../shared/data/images/) holds real ERS-7 camera frames (YUV in the PNG's R, G,
B) and Tekkotsu's CMVision threshold map ``7general.tm`` (`load_tm`). `run` labels one frame
from seeds with the labeler's flood fill, trains a `ColourTable` (GRNN) on it, classifies
another frame of the same scene and compares it with Tekkotsu's table per class (`agreement`:
recall and precision against Tekkotsu, a reference classifier, not ground truth), and draws
both frames, the seed mask, our classes and Tekkotsu's side by side.

    python -m station.aibo_check [--data DIR] [--out PNG] [--json] [--train F --test F]
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.common.output_files import write_image
from station import draw
from station.labeler import Seed, colourise, read_image, seed_mask
from vision.colour_table import ColourClass
from vision.frame import YUV422Frame
from vision.table_training import train_colour_table

TM_HEADER_BYTES = 20
TM_SHAPE = (16, 64, 64)
DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "images"

#: Tekkotsu's classes (default.col): index, name, display colour.
TEKKOTSU_CLASSES: tuple[ColourClass, ...] = (
    ColourClass("unclassified", (128, 128, 128)), ColourClass("unsaturated", (167, 152, 116)),
    ColourClass("green", (108, 191, 73)), ColourClass("yellow", (188, 166, 13)),
    ColourClass("orange", (235, 127, 52)), ColourClass("pink", (235, 99, 163)),
    ColourClass("blue", (120, 158, 208)))

#: Our classes for the scene, with Tekkotsu's display colours.
SCENE_CLASSES: tuple[ColourClass, ...] = (
    ColourClass("none", (128, 128, 128)), *TEKKOTSU_CLASSES[2:])

TRAIN_FRAME, TEST_FRAME = "test4.png", "test3.png"
TOLERANCE = 10
SEEDS_TEST4: tuple[Seed, ...] = (
    *(Seed(x, y, "green") for x, y in ((20, 130), (100, 140), (170, 145), (130, 110),
                                       (40, 100), (150, 125), (200, 150), (10, 150))),
    *(Seed(x, y, "orange") for x, y in ((75, 100), (80, 80), (165, 95), (180, 80), (62, 55),
                                        (95, 55))),
    *(Seed(x, y, "blue") for x, y in ((125, 50), (120, 75), (128, 35), (55, 90), (190, 110),
                                      (195, 90))),
    *(Seed(x, y, "yellow") for x, y in ((38, 55), (50, 48), (62, 45))),
    *(Seed(x, y, "pink") for x, y in ((1, 80), (2, 76))),
)
#: test3.png has much pink tape but no yellow: the reverse check (--train test3.png).
SEEDS_TEST3: tuple[Seed, ...] = (
    *(Seed(x, y, "green") for x, y in ((20, 140), (60, 150), (150, 120), (190, 110),
                                       (180, 140), (100, 150), (200, 155), (10, 120))),
    *(Seed(x, y, "pink") for x, y in ((60, 50), (100, 50), (150, 50), (180, 50), (132, 115),
                                      (103, 70))),
    *(Seed(x, y, "orange") for x, y in ((130, 80), (140, 60), (120, 95), (150, 90), (30, 50))),
    *(Seed(x, y, "blue") for x, y in ((40, 80), (35, 95), (80, 115), (165, 70), (80, 25),
                                      (110, 10))),
)
SEEDS: dict[str, tuple[Seed, ...]] = {"test4.png": SEEDS_TEST4, "test3.png": SEEDS_TEST3}


def load_tm(path: str | Path) -> NDArray[np.uint8]:
    """A CMVision ``.tm`` threshold map -> (16, 64, 64) uint8 indexed [Y>>4][U>>2][V>>2].

    The file is a 20-byte header, then the table; Tekkotsu's classes (``default.col``) are 0
    unclassified, 1 unsaturated, 2 green, 3 yellow, 4 orange, 5 pink, 6 blue.
    """
    p = Path(path)
    if not p.is_file():
        raise BadInput(f"threshold map not found: {p}")
    raw = p.read_bytes()
    n = int(np.prod(TM_SHAPE))
    if len(raw) != TM_HEADER_BYTES + n:
        raise BadInput(f"{p}: a 16x64x64 threshold map has {TM_HEADER_BYTES + n} bytes, "
                       f"got {len(raw)}")
    return np.frombuffer(raw, np.uint8, offset=TM_HEADER_BYTES).reshape(TM_SHAPE).copy()


def tm_classify(tm: NDArray[np.uint8], frame: YUV422Frame) -> NDArray[np.uint8]:
    """Classify a frame with a threshold map -> (H, W) Tekkotsu class indices."""
    yuv = frame.to_yuv444().astype(np.intp)
    return tm[yuv[..., 0] >> 4, yuv[..., 1] >> 2, yuv[..., 2] >> 2]


@dataclass(frozen=True)
class ClassAgreement:
    name: str
    tekkotsu_px: int  # pixels Tekkotsu gives this class
    ours_px: int  # pixels we give it
    both_px: int

    @property
    def recall(self) -> float:
        return self.both_px / self.tekkotsu_px if self.tekkotsu_px else float("nan")

    @property
    def precision(self) -> float:
        return self.both_px / self.ours_px if self.ours_px else float("nan")


def agreement(ours: NDArray[np.uint8], our_classes: tuple[ColourClass, ...],
              theirs: NDArray[np.uint8]) -> list[ClassAgreement]:
    """Per class of ours (except none), matched to Tekkotsu's class of the same name."""
    tek = [c.name for c in TEKKOTSU_CLASSES]
    out = []
    for i, c in enumerate(our_classes):
        if c.name == "none" or c.name not in tek:
            continue
        a, b = ours == i, theirs == tek.index(c.name)
        out.append(ClassAgreement(c.name, int(b.sum()), int(a.sum()), int((a & b).sum())))
    return out


@dataclass(frozen=True)
class CheckResult:
    rows: list[ClassAgreement]
    seed_counts: dict[str, int]
    sigma: float
    png: Path | None
    train_frame: str = TRAIN_FRAME
    test_frame: str = TEST_FRAME

    def to_json(self) -> dict:
        return {"train_frame": self.train_frame, "test_frame": self.test_frame,
                "sigma": self.sigma,
                "labelled_px": self.seed_counts, "png": str(self.png) if self.png else None,
                "classes": [{"name": r.name, "tekkotsu_px": r.tekkotsu_px,
                             "ours_px": r.ours_px, "agree_px": r.both_px,
                             "recall_vs_tekkotsu": round(r.recall, 4),
                             "precision_vs_tekkotsu": round(r.precision, 4)} for r in self.rows]}


def _panel(rgb: NDArray[np.uint8], caption: str) -> NDArray[np.uint8]:
    return draw.with_caption(draw.fit(rgb, 2 * rgb.shape[1]), caption)


def run(data_dir: str | Path = DEFAULT_DATA, out_png: str | Path | None = None,
        seed: int = 0, train_frame: str = TRAIN_FRAME, test_frame: str = TEST_FRAME
        ) -> CheckResult:
    """Label, train, classify, compare (below); write the PNG if ``out_png``.

    `run` (by default) labels ``test4.png`` (green carpet, orange and blue pyramids, a blue can, a
    yellow banana, a scrap of pink tape) from the seeds in `SEEDS_TEST4` with the labeler's flood
    fill, trains a `ColourTable` (GRNN) on that one frame, classifies a different frame of the same
    scene, ``test3.png`` (``--train test3.png --test test4.png`` reverses the pair, with the seeds
    of `SEEDS_TEST3`; test3 has no yellow), and compares it with Tekkotsu's table per class: for
    each of our classes, of the pixels Tekkotsu gives that colour, the share we give it too (recall
    against Tekkotsu), and of the pixels we give it, the share Tekkotsu agrees with (precision).
    Tekkotsu's table is a reference classifier, not ground truth. The side-by-side PNG shows the
    two frames, the seed mask, our classes and Tekkotsu's.
    """
    if train_frame not in SEEDS:
        raise BadInput(f"there are seeds for {', '.join(SEEDS)}, not {train_frame!r}")
    if train_frame == test_frame:
        raise BadInput("test on a different frame than the labelled one")
    seeds = SEEDS[train_frame]
    data = Path(data_dir)
    cam = data / "aibo_ers7_camera"
    train = read_image(cam / train_frame, yuv_png=True)
    test = read_image(cam / test_frame, yuv_png=True)
    tm = load_tm(data / "tekkotsu_colour_table" / "7general.tm")
    mask = seed_mask(train, seeds, SCENE_CLASSES, TOLERANCE)
    counts = np.bincount(mask.ravel(), minlength=len(SCENE_CLASSES))
    table = train_colour_table([train], [mask], classes=SCENE_CLASSES, seed=seed,
                              provenance={"source": f"aibo_ers7_camera/{train_frame}, seeds"})
    ours = table.classify(test)
    theirs = tm_classify(tm, test)
    rows = agreement(ours, SCENE_CLASSES, theirs)
    png = None
    if out_png is not None:
        tek_rgb = colourise(theirs, TEKKOTSU_CLASSES)
        top = draw.hstack([_panel(train.to_rgb(), f"labelled: {train_frame}"),
                           _panel(colourise(mask, SCENE_CLASSES),
                                  f"seed mask ({len(seeds)} seeds, tol {TOLERANCE})"),
                           _panel(table.colourise(table.classify(train)), "ours on the same")])
        bottom = draw.hstack([_panel(test.to_rgb(), f"tested: {test_frame}"),
                              _panel(table.colourise(ours), "ours (GRNN table, 1 frame)"),
                              _panel(tek_rgb, "Tekkotsu 7general.tm")])
        lines = ["agreement with Tekkotsu on " + test_frame + " (recall / precision):  " +
                 ",  ".join(f"{r.name} {100 * r.recall:.0f}% / {100 * r.precision:.0f}%"
                            for r in rows)]
        foot = draw.canvas(26, bottom.shape[1])
        draw.text(foot, lines[0], (8, 18), 0.45)
        png = Path(out_png)
        png.parent.mkdir(parents=True, exist_ok=True)
        img = draw.vstack([top, bottom, foot])
        write_image(png, cv2.cvtColor(img, cv2.COLOR_RGB2BGR), overwrite=True)
    return CheckResult(rows, {c.name: int(n) for c, n in zip(SCENE_CLASSES, counts,
                                                              strict=True)},
                       table.sigma, png, train_frame, test_frame)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m station.aibo_check", description=__doc__
                                 .split("\n")[0])
    ap.add_argument("--data", default=str(DEFAULT_DATA), help="the shared images folder")
    ap.add_argument("--out", default="out/station/aibo_check.png", help="side-by-side PNG")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    ap.add_argument("--train", default=TRAIN_FRAME, help=f"labelled frame: {', '.join(SEEDS)}")
    ap.add_argument("--test", default=TEST_FRAME, help="frame to classify")
    args = ap.parse_args(argv)
    try:
        res = run(args.data, args.out, train_frame=args.train, test_frame=args.test)
    except BadInput as exc:
        print(f"aibo_check: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(res.to_json(), indent=1))
        return 0
    print(f"labelled pixels in {res.train_frame}: " +
          ", ".join(f"{k} {v}" for k, v in res.seed_counts.items()))
    print(f"sigma {res.sigma:g}; on {res.test_frame}, against Tekkotsu's 7general.tm:")
    print(f"{'class':8s} {'tekkotsu px':>11s} {'ours px':>8s} {'recall':>7s} {'precision':>9s}")
    for r in res.rows:
        print(f"{r.name:8s} {r.tekkotsu_px:11d} {r.ours_px:8d} {100 * r.recall:6.1f}% "
              f"{100 * r.precision:8.1f}%")
    print(f"wrote {res.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

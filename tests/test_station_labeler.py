"""The labeler (seed flood fill, class files, training sets), the `station` command's front
ends and their bad-input handling, and the real-image check against Tekkotsu's table."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from robotlib.common.errors import BadInput
from station.aibo_check import load_tm, run, tm_classify
from station.cli import main
from station.demo import write_demo_log
from station.labeler import (
    Seed,
    class_counts,
    load_classes,
    load_training_set,
    parse_seed,
    read_image,
    seed_mask,
)
from vision.colour_table import DEFAULT_CLASSES
from vision.frame import rgb_to_frame
from vision.labels import load_mask
from vision.table_training import train_colour_table


def _scene(rng: np.random.Generator) -> np.ndarray:
    """Three flat noisy colour regions: green left, red square, blue right."""
    img = np.zeros((60, 80, 3), np.float64)
    img[:, :40] = (20, 160, 30)
    img[:, 40:] = (30, 40, 200)
    img[20:40, 10:30] = (210, 20, 20)
    return np.clip(img + rng.normal(0, 3, img.shape), 0, 255).astype(np.uint8)


def test_seeds_flood_fill_their_region_only() -> None:
    frame = rgb_to_frame(_scene(np.random.default_rng(0)))
    mask = seed_mask(frame, [Seed(2, 2, "green"), Seed(20, 30, "red"), Seed(70, 50, "blue")],
                     DEFAULT_CLASSES, tolerance=20)
    names = [c.name for c in DEFAULT_CLASSES]
    want = np.full((60, 80), names.index("green"), np.uint8)
    want[:, 40:] = names.index("blue")
    want[20:40, 10:30] = names.index("red")
    inner = (slice(1, -1), slice(1, -1))  # chroma of pixel pairs straddles edges
    agree = (mask == want)[inner].mean()
    assert agree > 0.97
    # the red square is not leaked into: no red outside it
    outside = np.ones_like(mask, bool)
    outside[19:41, 9:31] = False
    assert not (mask[outside] == names.index("red")).any()
    counts = class_counts([mask], DEFAULT_CLASSES)
    assert sum(counts.values()) == 60 * 80 and counts["red"] > 350


def test_a_tight_tolerance_labels_less() -> None:
    frame = rgb_to_frame(_scene(np.random.default_rng(1)))
    loose = seed_mask(frame, [Seed(2, 2, "green")], DEFAULT_CLASSES, tolerance=25)
    tight = seed_mask(frame, [Seed(2, 2, "green")], DEFAULT_CLASSES, tolerance=1)
    assert (tight > 0).sum() < (loose > 0).sum()


def test_seed_and_class_errors() -> None:
    assert parse_seed(" 4, 7 ,green") == Seed(4, 7, "green")
    for bad in ("4,7", "a,7,green", "4,7,", "1,2,3,4"):
        with pytest.raises(BadInput):
            parse_seed(bad)
    frame = rgb_to_frame(_scene(np.random.default_rng(0)))
    with pytest.raises(BadInput, match="unknown class"):
        seed_mask(frame, [Seed(1, 1, "mauve")], DEFAULT_CLASSES)
    with pytest.raises(BadInput, match="outside"):
        seed_mask(frame, [Seed(80, 1, "green")], DEFAULT_CLASSES)


def test_classes_file_and_training_set_round_trip(tmp_path: Path) -> None:
    classes_file = tmp_path / "classes.json"
    classes_file.write_text(json.dumps({"classes": [
        {"name": "none", "display_rgb": [0, 0, 0]},
        {"name": "carpet", "display_rgb": [0, 255, 0]},
        {"name": "tape", "display_rgb": [255, 0, 255]}]}))
    classes = load_classes(classes_file)
    assert [c.name for c in classes] == ["none", "carpet", "tape"]
    rng = np.random.default_rng(2)
    img = _scene(rng)
    cv2.imwrite(str(tmp_path / "img.png"), img[:, :, ::-1])
    frame = read_image(tmp_path / "img.png")
    mask = seed_mask(frame, [Seed(2, 2, "carpet"), Seed(20, 30, "tape")], classes, 20)
    cv2.imwrite(str(tmp_path / "mask.png"), mask)
    frames, masks, cls = load_training_set([tmp_path / "img.png"], [tmp_path / "mask.png"],
                                           classes_file)
    assert cls == classes and np.array_equal(masks[0], mask)
    table = train_colour_table(frames, masks, classes=cls, seed=0, bits=5)
    test = rgb_to_frame(_scene(np.random.default_rng(9)))  # another noisy draw of the scene
    out = table.classify(test)
    assert (out[25:35, 15:25] == 2).mean() > 0.95  # the tape square
    assert (out[5:15, 5:35] == 1).mean() > 0.95  # the carpet
    for bad in ([{"name": "green", "display_rgb": [1, 2, 3]}], [{"name": "none"}], {"x": 1}):
        classes_file.write_text(json.dumps(bad))
        with pytest.raises(BadInput):
            load_classes(classes_file)
    with pytest.raises(BadInput, match="masks"):
        load_training_set([tmp_path / "img.png"], [], None)
    cv2.imwrite(str(tmp_path / "small.png"), mask[:10])
    with pytest.raises(BadInput, match="is 80x10"):
        load_training_set([tmp_path / "img.png"], [tmp_path / "small.png"], None)


def test_label_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cv2.imwrite(str(tmp_path / "img.png"), _scene(np.random.default_rng(3))[:, :, ::-1])
    rc = main(["label", str(tmp_path / "img.png"), "--seed", "2,2,green", "--seed", "20,30,red",
               "--out", str(tmp_path / "m.png"), "--preview", str(tmp_path / "p.png"),
               "--tolerance", "20"])
    assert rc == 0
    mask = load_mask(tmp_path / "m.png")
    assert mask[2, 2] == 1 and mask[30, 20] == 2
    assert "green" in capsys.readouterr().out
    prev = cv2.imread(str(tmp_path / "p.png"))[:, :, ::-1]
    assert tuple(prev[30, 20]) == DEFAULT_CLASSES[2].display_rgb


@pytest.mark.parametrize("argv, message", [
    (["label", "missing.png", "--seed", "1,1,green", "--out", "m.png"], "image not found"),
    (["label", "IMG", "--seed", "1;1;green", "--out", "m.png"], "a seed is x,y,class"),
    (["label", "IMG", "--seed", "1,1,green", "--out", "m.png", "--classes", "nope.json"],
     "classes file not found"),
    (["render", "missing.mcap", "--plugin", "raw", "--out", "o"], "log not found"),
    (["render", "IMG", "--plugin", "raw", "--out", "o"], "not an MCAP file"),
    (["render", "LOG", "--plugin", "nope", "--out", "o"], "unknown plugin"),
    (["render", "LOG", "--plugin", "raw", "--every", "0", "--out", "o"], "--every"),
    (["serve", "--port", "0"], "not both or neither"),
    (["serve", "LOG", "--plugin", "nope", "--port", "0"], "unknown plugin"),
])
def test_bad_input_exits_2_with_one_line(argv: list[str], message: str, tmp_path: Path,
                                         monkeypatch: pytest.MonkeyPatch,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    cv2.imwrite("img.png", _scene(np.random.default_rng(3))[:, :, ::-1])
    write_demo_log("log.mcap", n_frames=3)
    argv = [{"IMG": "img.png", "LOG": "log.mcap"}.get(a, a) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_render_command_writes_pngs_and_a_video(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    log = write_demo_log(tmp_path / "log.mcap", n_frames=12)
    assert main(["render", str(log), "--plugin", "stick", "--at", "0.5", "--out",
                 str(tmp_path / "o")]) == 0
    assert (tmp_path / "o" / "stick_at_0.5s.png").is_file()
    assert main(["render", str(log), "--plugin", "raw", "--video", "--out",
                 str(tmp_path / "v")]) == 0
    cap = cv2.VideoCapture(str(tmp_path / "v" / "raw.mp4"))
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    assert n == 12
    assert main(["plugins"]) == 0
    assert "vision" in capsys.readouterr().out


def test_tekkotsu_table_lookup(tmp_path: Path) -> None:
    tm = np.zeros((16, 64, 64), np.uint8)
    tm[8, 16, 40] = 5
    (tmp_path / "t.tm").write_bytes(b"\0" * 20 + tm.tobytes())
    loaded = load_tm(tmp_path / "t.tm")
    assert np.array_equal(loaded, tm)
    from station.labeler import yuv444_to_frame

    yuv = np.zeros((2, 2, 3), np.uint8)
    yuv[:] = (8 * 16 + 3, 16 * 4 + 1, 40 * 4 + 2)  # Y>>4 = 8, U>>2 = 16, V>>2 = 40
    assert (tm_classify(loaded, yuv444_to_frame(yuv)) == 5).all()
    (tmp_path / "short.tm").write_bytes(b"\0" * 100)
    with pytest.raises(BadInput, match="bytes"):
        load_tm(tmp_path / "short.tm")


def test_real_aibo_frames_agree_with_tekkotsu(shared_data: Path, tmp_path: Path) -> None:
    images = shared_data / "images"
    if not (images / "tekkotsu_colour_table" / "7general.tm").is_file():
        pytest.skip("Tekkotsu reference table not found")
    res = run(images, tmp_path / "aibo.png")
    rows = {r.name: r for r in res.rows}
    assert set(rows) == {"green", "yellow", "orange", "pink", "blue"}
    # one labelled frame generalises to another frame of the scene for the big regions
    assert rows["green"].recall > 0.85
    assert rows["orange"].precision > 0.9 and rows["orange"].recall > 0.3
    assert rows["blue"].precision > 0.9 and rows["blue"].recall > 0.3
    img = cv2.imread(str(res.png))
    assert img is not None and img.shape[0] > 600

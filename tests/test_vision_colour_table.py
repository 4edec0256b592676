"""The GRNN colour table: accuracy on held-out synthetic frames, sigma choice, the fast lookup,
table files (and damaged ones), label masks."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from vision import DEFAULT_CLASSES, ColourClass, ColourTable, YUV422Frame, table_file
from vision.labels import load_mask, save_mask
from vision.studies import resolution_study
from vision.study_plots import plot_resolution_study, plot_sigma_curve
from vision.table_training import gather_pixels, train_colour_table

try:
    from test_vision_scene import BLACK, BLUE, GREEN, RED, WHITE, YELLOW, training_set
except ImportError:  # tests/ imported as a package
    from tests.test_vision_scene import BLACK, BLUE, GREEN, RED, WHITE, YELLOW, training_set

SIGMAS = (1.0, 2.0, 4.0, 8.0, 16.0)


@pytest.fixture(scope="module")
def scenes():
    return training_set(seed=11, n=6), training_set(seed=12, n=4)


@pytest.fixture(scope="module")
def table(scenes) -> ColourTable:
    train, _ = scenes
    return train_colour_table([s.frame for s in train], [s.mask for s in train], seed=0, bits=6,
                             sigmas=SIGMAS, cap_per_class=800)


def precision_recall(pred: np.ndarray, truth: np.ndarray, c: int) -> tuple[float, float]:
    tp = np.sum((pred == c) & (truth == c))
    return tp / max(np.sum(pred == c), 1), tp / max(np.sum(truth == c), 1)


def test_held_out_frames_are_classified_correctly(scenes, table) -> None:
    _, test = scenes
    pred = np.stack([table.classify(s.frame) for s in test])
    truth = np.stack([s.mask for s in test])
    for c in (GREEN, RED, YELLOW, BLUE, WHITE, BLACK):
        if not np.any(truth == c):
            continue
        p, r = precision_recall(pred, truth, c)
        # the marker edge pixels share chroma with the background (4:2:2), so precision < 1
        assert p > 0.85, (DEFAULT_CLASSES[c].name, p)
        assert r > 0.95, (DEFAULT_CLASSES[c].name, r)
    assert np.mean(pred[truth == 0] == 0) > 0.995  # background stays "none"


def test_sigma_is_the_best_on_held_out_pixels(table) -> None:
    curve = table.sigma_curve
    assert curve is not None and curve.sigmas == SIGMAS
    assert table.sigma == curve.best_sigma
    assert max(curve.balanced_accuracy) == curve.balanced_accuracy[SIGMAS.index(table.sigma)]
    assert curve.n_heldout > 0.2 * (curve.n_train + curve.n_heldout)


def test_fast_lookup_matches_plain_indexing(scenes, table) -> None:
    frame = scenes[1][0].frame
    fast = table.classify(frame)
    plain = table.classify_yuv(frame.to_yuv444())
    assert fast.dtype == np.uint8 and fast.shape == frame.shape
    assert np.array_equal(fast, plain)


@pytest.mark.parametrize("size", [(176, 144), (208, 160)])
def test_other_robot_resolutions_classify_the_same_way(table, size) -> None:
    w, h = size
    data = np.random.default_rng(w).integers(0, 256, size=(h, w, 2), dtype=np.uint8)
    frame = YUV422Frame(data)
    assert np.array_equal(table.classify(frame), table.classify_yuv(frame.to_yuv444()))


def test_table_cells_follow_the_index_formula() -> None:
    # a 2-bit table whose class is the Y level of the cell: the lookup must read Y from both
    # pixels of a pair and U, V from the right bytes
    lut = (np.arange(64) >> 4).astype(np.uint8)
    t = ColourTable(lut, 2, DEFAULT_CLASSES[:4])
    data = np.array([[[0, 255], [64, 0], [128, 17], [255, 200]]], np.uint8)  # Y0 U Y1 V Y2 U Y3 V
    assert t.classify(YUV422Frame(data)).tolist() == [[0, 1, 2, 3]]
    lut_v = (np.arange(64) & 3).astype(np.uint8)  # class = V level
    t = ColourTable(lut_v, 2, DEFAULT_CLASSES[:4])
    assert t.classify(YUV422Frame(data)).tolist() == [[0, 0, 3, 3]]


def test_unseen_colours_are_none_and_an_all_black_frame_is_black(table) -> None:
    magenta = np.array([[[200, 40, 220]]], np.uint8)  # YUV far from every training colour
    assert table.classify_yuv(magenta)[0, 0] == 0
    black = YUV422Frame(np.tile(np.array([0, 128], np.uint8), (240, 320, 1)))
    cls = table.classify(black)
    assert set(np.unique(cls).tolist()) <= {0, BLACK}


def test_save_and_load_round_trip(tmp_path, scenes, table) -> None:
    path = tmp_path / "table.npz"
    table_file.save(table, path)
    back = table_file.load(path)
    assert np.array_equal(back.lut, table.lut)
    assert back.classes == table.classes and back.bits == table.bits
    assert back.sigma == table.sigma and back.sigma_curve == table.sigma_curve
    assert back.provenance["n_frames"] == 6
    frame = scenes[1][1].frame
    assert np.array_equal(back.classify(frame), table.classify(frame))


def test_damaged_or_foreign_table_files_are_bad_input(tmp_path, table) -> None:
    good = tmp_path / "good.npz"
    table_file.save(table, good)
    raw = good.read_bytes()
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(BadInput, match="truncated or corrupt"):
        table_file.load(truncated)
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"\x93NUMPY not really" * 10)
    with pytest.raises(BadInput):
        table_file.load(garbage)
    with pytest.raises(BadInput, match="not found"):
        table_file.load(tmp_path / "absent.npz")

    def rewrite(name: str, meta_edit=None, lut=None):
        meta = table_file.metadata(table)
        if meta_edit:
            meta_edit(meta)
        p = tmp_path / name
        np.savez(p, lut=table.lut if lut is None else lut,
                 meta=np.frombuffer(json.dumps(meta).encode(), np.uint8))
        return p

    with pytest.raises(BadInput, match="version 99"):
        table_file.load(rewrite("v99.npz", lambda m: m.update(format_version=99)))
    with pytest.raises(BadInput, match="not a colour table"):
        table_file.load(rewrite("other.npz", lambda m: m.update(format="something-else")))
    with pytest.raises(BadInput, match="entries"):
        table_file.load(rewrite("short.npz", lut=table.lut[:100]))
    with pytest.raises(BadInput, match="incomplete"):
        table_file.load(rewrite("nosigma.npz", lambda m: m.pop("sigma")))
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, lut=np.array([object()], dtype=object), meta=np.zeros(3, np.uint8))
    with pytest.raises(BadInput):  # object arrays need pickle: refused, not executed
        table_file.load(pickled)
    with zipfile.ZipFile(tmp_path / "empty.npz", "w"):
        pass
    with pytest.raises(BadInput, match="not a colour table"):
        table_file.load(tmp_path / "empty.npz")


def test_masks_round_trip_as_png_and_bad_masks_are_rejected(tmp_path) -> None:
    import cv2

    mask = np.random.default_rng(0).integers(0, 7, size=(24, 32), dtype=np.uint8)
    save_mask(tmp_path / "m.png", mask)
    assert np.array_equal(load_mask(tmp_path / "m.png"), mask)
    cv2.imwrite(str(tmp_path / "rgb.png"), np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(BadInput, match="1-channel"):
        load_mask(tmp_path / "rgb.png")
    (tmp_path / "bad.png").write_bytes(b"not a png")
    with pytest.raises(BadInput, match="not a readable image"):
        load_mask(tmp_path / "bad.png")
    frame = YUV422Frame(np.zeros((24, 32, 2), np.uint8))
    rng = np.random.default_rng(0)
    with pytest.raises(BadInput, match="only 7 classes"):
        gather_pixels([(frame, np.full((24, 32), 9, np.uint8))], 7, 10, rng)
    with pytest.raises(BadInput, match="shape"):
        gather_pixels([(frame, np.zeros((10, 10), np.uint8))], 7, 10, rng)


def test_gather_caps_each_class(scenes) -> None:
    train, _ = scenes
    x, y = gather_pixels([(s.frame, s.mask) for s in train], 7, 50, np.random.default_rng(0))
    counts = np.bincount(y, minlength=7)
    assert counts.max() <= 50 and counts[GREEN] == 50 and x.shape == (len(y), 3)


def test_classes_are_configurable_and_names_are_checked(scenes) -> None:
    train, _ = scenes
    two = (ColourClass("none", (0, 0, 0)), ColourClass("marker", (255, 0, 0)))
    masks = [(s.mask == GREEN).astype(np.uint8) for s in train[:2]]
    t = train_colour_table([s.frame for s in train[:2]], masks, classes=two, seed=1, bits=4,
                          sigmas=(4.0,), cap_per_class=300)
    assert t.class_names == ("none", "marker") and t.class_index("marker") == 1
    with pytest.raises(BadInput, match="unknown colour class 'purple'"):
        t.class_index("purple")
    with pytest.raises(BadInput, match='class 0 must be "none"'):
        ColourTable(np.zeros(8, np.uint8), 1, (two[1], two[0]))
    with pytest.raises(BadInput, match="2 frames but 1 masks"):
        train_colour_table([s.frame for s in train[:2]], masks[:1], classes=two)
    with pytest.raises(BadInput, match="needs a YUV422Frame"):
        t.classify(np.zeros((240, 320, 2), np.uint8))  # type: ignore[arg-type]


def test_resolution_study_measures_accuracy_against_size(tmp_path, scenes) -> None:
    train, test = scenes
    rows = resolution_study([s.frame for s in train], [s.mask for s in train],
                            [s.frame for s in test], [s.mask for s in test], sigma=4.0,
                            bits_list=(2, 5), cap_per_class=400)
    assert [r.size_bytes for r in rows] == [2**6, 2**15]
    assert rows[1].balanced_accuracy > rows[0].balanced_accuracy
    assert rows[1].agreement_with_exact > 0.97
    plot_resolution_study(rows, tmp_path / "res.png")
    assert (tmp_path / "res.png").stat().st_size > 1000


def test_sigma_curve_plot_is_written(tmp_path, table) -> None:
    out = tmp_path / "sigma.png"
    plot_sigma_curve(table.sigma_curve, out)
    assert out.stat().st_size > 1000

"""The colour table on real robot-camera frames: five Aibo ERS-7 images (208x160) and Tekkotsu's
CMVision threshold map ``7general.tm`` (LGPL-2.1), from /work/shared/data/images (README there).

The threshold map is a reference classifier, not ground truth: we check that our lookup reads
the real frames exactly as the map's own indexing does, and that a GRNN trained on three frames
labelled by it reproduces it on the two held-out frames.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from vision import ColourClass, YUV422Frame
from vision.cmvision import load_cmvision_tm
from vision.frame import yuv444_to_frame
from vision.table_training import train_colour_table

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "images"
pytestmark = pytest.mark.skipif(not DATA.is_dir(), reason=f"reference data not found at {DATA}")
TM = DATA / "tekkotsu_colour_table" / "7general.tm"


def tekkotsu_classes() -> list[ColourClass]:
    """Classes and display colours from Tekkotsu's default.col; 'unclassified' becomes 'none'."""
    text = (DATA / "tekkotsu_colour_table" / "default.col").read_text(encoding="utf-8")
    out = []
    for m in re.finditer(r'^(\d+) \((\d+) (\d+) (\d+)\) "([^"]+)"', text, flags=re.M):
        idx, r, g, b, name = int(m[1]), int(m[2]), int(m[3]), int(m[4]), m[5]
        assert idx == len(out)
        out.append(ColourClass("none" if idx == 0 else name, (r, g, b)))
    return out


def ers7_frames() -> list[YUV422Frame]:
    import cv2

    frames = []
    for k in range(1, 6):
        img = cv2.imread(str(DATA / "aibo_ers7_camera" / f"test{k}.png"), cv2.IMREAD_UNCHANGED)
        yuv = img[:, :, ::-1].copy()  # stored as R=Y, G=U, B=V; OpenCV reads BGR
        frames.append(yuv444_to_frame(yuv))  # 4:2:2, as the camera delivers it
    return frames


@pytest.fixture(scope="module")
def reference():
    classes = tekkotsu_classes()
    table = load_cmvision_tm(TM, classes)
    raw = TM.read_bytes()
    tm = np.frombuffer(raw[20:], np.uint8).reshape(16, 64, 64)  # [Y>>4][U>>2][V>>2]
    frames = ers7_frames()
    labels = []
    for f in frames:
        y = f.to_yuv444()
        labels.append(tm[y[..., 0] >> 4, y[..., 1] >> 2, y[..., 2] >> 2])
    return classes, table, frames, labels


def test_threshold_map_lookup_matches_its_own_indexing(reference) -> None:
    classes, table, frames, labels = reference
    assert [c.name for c in classes][:3] == ["none", "unsaturated", "green"]
    assert all(f.shape == (160, 208) for f in frames)
    for f, lab in zip(frames, labels, strict=True):
        assert np.array_equal(table.classify(f), lab)


def test_grnn_reproduces_the_reference_on_held_out_real_frames(reference) -> None:
    classes, _, frames, labels = reference
    grnn = train_colour_table(frames[:3], labels[:3], classes=classes, seed=0, bits=6,
                             sigmas=(1.0, 2.0, 4.0, 8.0), cap_per_class=1000)
    # measured (seed 0, cap 1000): agreement 0.92 and 0.82; green and blue recall >= 0.986
    for f, lab in zip(frames[3:], labels[3:], strict=True):
        pred = grnn.classify(f)
        assert np.mean(pred == lab) > 0.78
        for name in ("green", "blue"):
            c = grnn.class_index(name)
            assert np.mean(pred[lab == c] == c) > 0.95


def test_damaged_threshold_maps_are_bad_input(tmp_path) -> None:
    raw = TM.read_bytes()
    cut = tmp_path / "cut.tm"
    cut.write_bytes(raw[:-100])
    with pytest.raises(BadInput, match="truncated"):
        load_cmvision_tm(cut, tekkotsu_classes())
    other = tmp_path / "other.tm"
    other.write_bytes(b"PNG\n" + raw[4:])
    with pytest.raises(BadInput, match="not a CMVision threshold map"):
        load_cmvision_tm(other, tekkotsu_classes())
    odd = tmp_path / "odd.tm"
    odd.write_bytes(raw.replace(b"16 64 64", b"16 64 63", 1))
    with pytest.raises(BadInput, match="powers of two"):
        load_cmvision_tm(odd, tekkotsu_classes())
    with pytest.raises(BadInput, match="names only 3"):
        load_cmvision_tm(TM, tekkotsu_classes()[:3])

"""`robotlib log export --foxglove`: every exported message against Foxglove's published JSON
schemas (../shared/data/foxglove_schemas), every camera frame, stick figure and joint sample of
the source in the export, the robot's arm from its forward model, and bad input."""

from __future__ import annotations

import base64
import copy
import json
import math
import os
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import SHARED_DATA

from robotlib.common.errors import BadInput
from robotlib.log import LogReader, topics
from robotlib.log import foxglove as fx
from robotlib.robots import load_robot

ROOT = Path(__file__).resolve().parents[1]
CIRCLE = ROOT / "logs" / "circle.mcap"
SCHEMA_DIR = Path(os.environ.get("FOXGLOVE_SCHEMAS", SHARED_DATA / "foxglove_schemas"))


def _strict(schema: Any) -> Any:
    """The schema with every property required and no other allowed, at every level: what
    Foxglove reads must be complete and spelt right, not just well-typed."""
    s = copy.deepcopy(schema)

    def walk(node: Any) -> None:
        if isinstance(node, dict):
            if node.get("type") == "object" and "properties" in node:
                node["required"] = list(node["properties"])
                node["additionalProperties"] = False
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(s)
    return s


@pytest.fixture(scope="module")
def validators() -> dict[str, Any]:
    jsonschema = pytest.importorskip("jsonschema")
    if not SCHEMA_DIR.is_dir():
        pytest.skip(f"Foxglove's JSON schemas not found at {SCHEMA_DIR} (../shared/data/"
                    "foxglove_schemas; set FOXGLOVE_SCHEMAS to point elsewhere)")
    out = {}
    for p in SCHEMA_DIR.glob("*.json"):
        schema = json.loads(p.read_text())
        cls = jsonschema.validators.validator_for(schema)
        out[f"foxglove.{p.stem}"] = (cls(schema), cls(_strict(schema)))
    for name, schema in fx.SCHEMAS.items():  # ours: checked against the schema we embed
        if not name.startswith("foxglove."):
            cls = jsonschema.validators.validator_for(schema)
            out[name] = (cls(schema), cls(schema))
    return out


def _read(path: Path) -> list[tuple[str, str, str, int, dict]]:
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f)
        return [(ch.topic, sc.name, sc.encoding, m.log_time, json.loads(m.data))
                for sc, ch, m in reader.iter_messages()]


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("fox") / "circle.foxglove.mcap"
    t0 = time.perf_counter()
    res = fx.export_foxglove(CIRCLE, out)
    dt = time.perf_counter() - t0
    print(f"\nexport of {CIRCLE.name} ({CIRCLE.stat().st_size} bytes): {dt:.2f} s, "
          f"{res.bytes} bytes, {res.n_out} messages")
    msgs = _read(out)
    by: dict[str, list] = defaultdict(list)
    for topic, _, _, t, data in msgs:
        by[topic].append((t, data))
    with LogReader(CIRCLE) as r:
        src = [(m.topic, m.log_time_ns, m.data) for m in r.messages()]
    return {"path": out, "result": res, "messages": msgs, "by": by, "src": src}


def test_every_exported_message_holds_to_foxglove_schemas(exported, validators) -> None:  # type: ignore[no-untyped-def]
    seen = set()
    for topic, schema, encoding, _, data in exported["messages"]:
        assert encoding == "jsonschema"
        loose, strict = validators[schema]
        errors = [e.message for e in strict.iter_errors(data)]
        assert not errors and loose.is_valid(data), (topic, schema, errors[:3])
        seen.add(schema)
    assert {"foxglove.RawImage", "foxglove.CameraCalibration", "foxglove.FrameTransforms",
            "foxglove.ImageAnnotations", "foxglove.SceneUpdate", "foxglove.Log",
            "imitation.JointsPlot", "imitation.StickFigurePlot", "imitation.Metrics",
            "imitation.PenPlot"} <= seen


def test_every_frame_stick_figure_and_joint_sample_is_in_the_export(exported) -> None:  # type: ignore[no-untyped-def]
    by, src = exported["by"], exported["src"]

    def of(topic: str) -> list[tuple[int, dict]]:
        return [(t, d) for tp, t, d in src if tp == topic]

    frames = of(topics.FRAME)
    images = by["/camera/image"]
    assert len(images) == len(frames) == 120
    for (t, d), (te, img) in zip(frames, images, strict=True):
        assert te == t and img["timestamp"] == fx.stamp(t)
        assert base64.b64decode(img["data"]) == bytes(d["data"])
        assert (img["width"], img["height"], img["encoding"], img["step"]) == \
            (d["width_px"], d["height_px"], "yuyv", 2 * d["width_px"])
    sticks = of(topics.STICK_FIGURE)
    plots, scenes = by["/plot/stick_figure"], by["/scene/perceived"]
    assert len(plots) == len(scenes) == len(sticks) == 120
    for (t, d), (tp, p), (ts, sc) in zip(sticks, plots, scenes, strict=True):
        assert tp == ts == t and p["status"] == d["status"]
        if d["stick_rad"] is None:
            assert p["angles_rad"] == {} and sc["deletions"][0]["id"] == "perceived"
        else:
            assert [p["angles_rad"][k] for k in ("r1", "q1", "r2", "q2")] == d["stick_rad"]
            assert sc["entities"][0]["id"] == "perceived"
    for source, target in ((topics.JOINT_STATE, "/plot/joint_state"),
                           (topics.JOINT_TARGETS, "/plot/joint_targets"),
                           (topics.TRUTH_JOINTS, "/plot/truth_joints")):
        samples = of(source)
        got = by[target]
        assert len(got) == len(samples) > 0, source
        for (t, d), (tg, g) in zip(samples, got, strict=True):
            assert tg == t
            assert [g["positions_rad"][n] for n in d["names"]] == d["positions_rad"]
            assert g["positions_deg"][d["names"][0]] == pytest.approx(
                math.degrees(d["positions_rad"][0]))
    assert len(by["/camera/blobs"]) == len(of(topics.BLOBS))
    assert len(by["/camera/markers"]) == len(of(topics.MARKERS))
    assert len(by["/scene/true"]) == len(of(topics.TRUTH_MARKERS))
    # the board with its ink: every pen-down sample of the log is a point of the ink line
    pens = of(topics.PEN)
    boards = by["/scene/board"]
    assert len(boards) == len(pens) > 0 and len(by["/plot/pen"]) == len(pens)
    down = sum(smp["down"] for _, d in pens for smp in d["samples"])
    ink = boards[-1][1]["entities"][0]["lines"][0]["points"]
    assert down > 100 and len(ink) == down
    assert boards[-1][1]["entities"][0]["cubes"][0]["size"]["y"] == pens[0][1]["board"]["size_m"][0]
    assert len(by["/metrics"]) == 1
    assert by["/metrics"][0][1]["drawing"] == json.loads(
        (ROOT / "logs" / "circle.metrics.json").read_text())["drawing"]


def test_the_robot_arm_is_its_forward_model_and_the_camera_its_pose(exported) -> None:  # type: ignore[no-untyped-def]
    arm = load_robot("nao").arm("right")
    states = [(t, d) for tp, t, d in exported["src"] if tp == topics.JOINT_STATE]
    scenes = exported["by"]["/scene/robot"]
    assert len(scenes) == len(states) == 90
    for (t, d), (ts, sc) in zip(states, scenes, strict=True):
        assert ts == t
        q = [d["positions_rad"][d["names"].index(j)] for j in arm.joint_names]
        p = arm.points(np.asarray(q))
        line = sc["entities"][0]["lines"][0]["points"]
        for got, want in zip(line, (p["shoulder"], p["elbow"], p["wrist"]), strict=True):
            assert [got["x"], got["y"], got["z"]] == pytest.approx(list(want), abs=1e-12)
        assert sc["entities"][0]["frame_id"] == fx.VIEW_FRAME
    tf = exported["by"]["/tf"]
    assert len(tf) == 1  # a fixed camera: one transform
    first = next(d for tp, _, d in exported["src"] if tp == topics.FRAME)["camera"]
    tr = tf[0][1]["transforms"][0]
    assert (tr["parent_frame_id"], tr["child_frame_id"]) == (fx.VIEW_FRAME, fx.CAMERA_FRAME)
    assert [tr["translation"][k] for k in "xyz"] == first["position_m"]
    assert [tr["rotation"][k] for k in "xyzw"] == first["orientation_xyzw"]
    # the perceived figure starts at the true shoulder
    sc = next(d for _, d in exported["by"]["/scene/perceived"] if d["entities"])
    true = exported["by"]["/scene/true"][0][1]["entities"][0]["lines"][0]["points"][0]
    assert sc["entities"][0]["lines"][0]["points"][0] == pytest.approx(true)


def test_compressed_images_and_one_entry_per_new_topic(tmp_path: Path, validators,  # type: ignore[no-untyped-def]
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """jpeg frames validate as foxglove.CompressedImage; a converter added to the table for a
    topic (as the pen's ink will be) appears in the export with nothing else changed."""
    extra = dict(fx.CONVERTERS)
    monkeypatch.setattr(fx, "CONVERTERS", extra)

    @fx.register(topics.TRUTH_STICK_FIGURE)
    def _label(m: dict, t: int, ctx: fx.Context) -> list[fx.Out]:
        return [fx.Out("/extra/label", "foxglove.Log", t, {
            "timestamp": fx.stamp(t), "level": 1, "message": "truth", "name": "test",
            "file": "", "line": 0})]

    out = tmp_path / "c.mcap"
    fx.export_foxglove(CIRCLE, out, images="jpeg")
    msgs = _read(out)
    kinds = {(tp, sc) for tp, sc, _, _, _ in msgs}
    assert ("/camera/image", "foxglove.CompressedImage") in kinds
    assert sum(tp == "/extra/label" for tp, *_ in msgs) == 120
    for _, schema, _, _, data in msgs:
        assert validators[schema][1].is_valid(data), schema
    import cv2

    img = next(d for tp, _, _, _, d in msgs if tp == "/camera/image")
    rgb = cv2.imdecode(np.frombuffer(base64.b64decode(img["data"]), np.uint8), cv2.IMREAD_COLOR)
    assert rgb.shape == (240, 320, 3)


def _cli(capfd: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """`robotlib log export ... --foxglove` in process: (exit code, stdout, stderr)."""
    from robotlib.cli import main

    capfd.readouterr()
    try:
        code = main(["log", "export", *args, "--foxglove"])
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capfd.readouterr()
    return code, out, err


@pytest.mark.parametrize("case", ["not-a-log", "damaged", "out-exists", "out-symlink",
                                  "out-device", "out-fifo", "no-folder", "bad-metrics"])
def test_bad_input_exits_2_with_one_line(tmp_path: Path, case: str,
                                         capfd: pytest.CaptureFixture[str]) -> None:
    src, out = CIRCLE, tmp_path / "out.mcap"
    extra: list[str] = []
    if case == "not-a-log":
        src = tmp_path / "x.mcap"
        src.write_bytes(b"not a log")
    elif case == "damaged":
        src = tmp_path / "cut.mcap"
        data = CIRCLE.read_bytes()
        src.write_bytes(data[: len(data) // 2])
    elif case == "out-exists":
        out.write_bytes(b"old")
    elif case == "out-symlink":
        (tmp_path / "target").write_bytes(b"precious")
        out.symlink_to(tmp_path / "target")
    elif case == "out-device":
        out = Path("/dev/null")
    elif case == "out-fifo":
        os.mkfifo(out)
    elif case == "no-folder":
        out = tmp_path / "no" / "out.mcap"
    elif case == "bad-metrics":
        (tmp_path / "m.json").write_text("{not json")
        extra = ["--metrics", str(tmp_path / "m.json")]
    code, _, err = _cli(capfd, str(src), str(out), *extra)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    if case == "out-exists":
        assert out.read_bytes() == b"old"
    if case == "out-symlink":
        assert out.is_symlink() and (tmp_path / "target").read_bytes() == b"precious"
    if case == "out-fifo":
        assert out.is_fifo()
    assert not list(tmp_path.glob(".*.part-*"))
    if case == "damaged":  # what is readable can still be exported, on request
        code, out_text, err = _cli(capfd, str(src), str(tmp_path / "partial.mcap"), "--partial")
        assert code == 0, err
        assert "damaged" in out_text


def test_an_unknown_robot_is_bad_input(tmp_path: Path) -> None:
    with pytest.raises(BadInput):
        fx.export_foxglove(CIRCLE, tmp_path / "o.mcap", robot="r2d2")
    assert not (tmp_path / "o.mcap").exists()


def test_the_export_reads_in_mcaps_own_reader_and_keeps_the_metadata(exported) -> None:  # type: ignore[no-untyped-def]
    from mcap.reader import make_reader

    with open(exported["path"], "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == exported["result"].n_out
    assert meta["imitation-export"]["exported_from"] == "circle.mcap"
    assert "imitation_config" in meta["imitation-export"]

"""Perception-log format: round trips, schema checks, chunking, identity and version checks."""

from __future__ import annotations

import json
import math
import zlib
from pathlib import Path

import pytest
import zstandard
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.writer import Writer as McapWriter

from robotlib.common.errors import BadInput
from robotlib.log import (
    CameraFrame,
    CameraModel,
    LogReader,
    LogWriter,
    synthetic,
    topics,
)
from robotlib.log import schema as S
from robotlib.log.writer import LIBRARY

W, H = 32, 24  # small frames keep the tests fast


@pytest.fixture()
def small_log(tmp_path: Path):
    path = tmp_path / "small.mcap"
    written, chunks = synthetic.write_log(path, 40, seed=3, width_px=W, height_px=H,
                                          chunk_duration_s=0.5)
    return path, written, chunks


def test_round_trip_every_topic(small_log) -> None:
    path, written, _ = small_log
    assert {t for t, _, _ in written} == set(topics.NAMES)
    with LogReader(path) as log:
        got = [(m.topic, m.data, m.log_time_ns) for m in log.messages()]
        assert log.info.recovery is None
        assert log.info.message_count == len(written)
        assert log.info.frame_size_px == (W, H)
    assert got == written
    for topic in topics.NAMES:  # per topic, in order, nothing lost or reordered
        assert [m for t, m, _ in got if t == topic] == [m for t, m, _ in written if t == topic]


def test_round_trip_frame_bytes_are_raw(small_log) -> None:
    path, written, _ = small_log
    frames = [m for t, m, _ in written if t == topics.FRAME]
    with LogReader(path) as log:
        back = [CameraFrame.from_message(m.data) for m in log.messages([topics.FRAME])]
    assert [f.data for f in back] == [f["data"] for f in frames]
    assert all(len(f.data) == 2 * W * H for f in back)
    assert back[5].camera == synthetic.nao_top_camera(W, H)


def test_mcap_library_reads_our_logs(small_log) -> None:
    """Interop: mcap's own readers (indexed and streaming, CRCs on) accept the file."""
    path, written, _ = small_log
    with open(path, "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == S.PROFILE
        summary = reader.get_summary()
        assert summary.statistics.message_count == len(written)
        got = []
        for sch, channel, message in reader.iter_messages():
            assert sch.encoding == "jsonschema"
            json.loads(sch.data)  # the schema is JSON
            if channel.topic != topics.FRAME:
                assert channel.message_encoding == "json"
                got.append((channel.topic, json.loads(message.data), message.log_time))
        meta = list(reader.iter_metadata())
        assert meta[0].name == S.METADATA_NAME
        assert meta[0].metadata["format_version"] == S.FORMAT_VERSION
    assert got == [w for w in written if w[0] != topics.FRAME]
    with open(path, "rb") as f:
        assert sum(1 for _ in StreamReader(f, validate_crcs=True).records) > len(written)


def test_time_and_topic_selection(small_log) -> None:
    path, written, _ = small_log
    with LogReader(path) as log:
        lo, hi = log.relative_ns(0.5), log.relative_ns(1.2)
        got = [(m.topic, m.log_time_ns) for m in
               log.messages(["/vision/stick_figure", "/truth/stick_figure"], lo, hi)]
    want = [(t, ns) for t, _, ns in written
            if t in ("/vision/stick_figure", "/truth/stick_figure") and lo <= ns < hi]
    assert got == want and len(want) > 10


def test_chunks_bounded_by_log_time_and_bytes(tmp_path: Path) -> None:
    _, chunks = synthetic.write_log(tmp_path / "a.mcap", 60, width_px=W, height_px=H,
                                    chunk_duration_s=0.5)
    with LogReader(tmp_path / "a.mcap") as log:
        spans = [(c.end_ns - c.start_ns) / 1e9 for c in log.info.chunks]
    assert len(chunks) == len(spans) >= 7  # 4 s of log at 0.5 s per chunk
    assert max(spans) < 0.5
    # a byte bound: 320x240 frames are 153,600 bytes, so 400 kB holds at most 2 of them
    written, chunks = synthetic.write_log(tmp_path / "b.mcap", 12, all_topics=False,
                                          chunk_bytes=400_000, chunk_duration_s=100.0)
    assert max(c.n_messages for c in chunks) == 2 and sum(c.n_messages for c in chunks) == 12


def test_camera_model_from_fov() -> None:
    cam = CameraModel.from_fov("top", 320, 240, math.radians(47.8), math.radians(36.8))
    # a point on the image edge is seen at half the field of view
    assert math.degrees(math.atan((320 / 2) / cam.fx_px)) == pytest.approx(47.8 / 2)
    assert math.degrees(math.atan((240 / 2) / cam.fy_px)) == pytest.approx(36.8 / 2)
    assert (cam.cx_px, cam.cy_px) == (159.5, 119.5)
    assert CameraModel.from_json(cam.to_json()) == cam
    with pytest.raises(BadInput, match="field"):
        CameraModel.from_fov("top", 320, 240, 0.0, 0.5)


def _frame(**change):
    msg = CameraFrame(0, synthetic.nao_top_camera(W, H), bytes(2 * W * H)).to_message()
    msg.update(change)
    return msg


@pytest.mark.parametrize(("topic", "message", "match"), [
    ("/nope", {}, "unknown log topic"),
    ("/truth/stick_figure", {"stick_rad": [0.0, 1.0, 2.0]}, "is too short"),
    ("/truth/stick_figure", {"stick_rad": [0.0, 1.0, 2.0, float("nan")]}, "finite"),
    ("/truth/stick_figure", {}, "'stick_rad' is a required property"),
    ("/truth/stick_figure", {"stick_rad": ["a", 1, 2, 3]},
     r"stick_rad\[0\]: 'a' is not of type 'number'"),
    ("/truth/stick_figure", {"stick_rad": [True, 1, 2, 3]}, "True is not of type 'number'"),
    ("/robot/joint_state", {"names": ["a", "b"], "positions_rad": [0.0]}, "2 names but 1"),
    ("/vision/markers", {"frame_seq": -1, "shoulder": None, "elbow": None, "wrist": None},
     "less than the minimum of 0"),
    ("/vision/stick_figure", {"frame_seq": 0, "status": "ok", "stick_rad": [0, 0, 0, 0],
                              "extra": {1, 2}}, "not plain JSON"),
    ("/controller/state", ["state"], "JSON object"),
    (topics.FRAME, _frame(data=bytes(10)), "has 1536 bytes"),
    (topics.FRAME, _frame(data="text"), "frame's bytes"),
    (topics.FRAME, _frame(encoding="rgb"), "not one of"),
    (topics.FRAME, _frame(width_px=16, data_bytes=768, data=bytes(768)), "camera model is 32x24"),
])
def test_writer_rejects_bad_messages(tmp_path: Path, topic, message, match) -> None:
    with LogWriter(tmp_path / "x.mcap") as log:
        with pytest.raises(BadInput, match=match):
            log.write(topic, message, 0)
        log.write("/controller/state", {"state": "idle"}, 0)  # still usable afterwards
    with LogReader(tmp_path / "x.mcap") as log:
        assert [m.data for m in log.messages()] == [{"state": "idle"}]


def test_writer_rejects_bad_times_metadata_and_existing_files(tmp_path: Path) -> None:
    path = tmp_path / "x.mcap"
    with LogWriter(path) as log:
        log.write("/controller/state", {"state": "a"}, 10)
        for bad in (5, -1, 1.5, True, 2**64):
            with pytest.raises(BadInput, match="log.time"):
                log.write("/controller/state", {"state": "b"}, bad)
    with pytest.raises(BadInput, match="exists"):
        LogWriter(path)
    with pytest.raises(BadInput, match="str to str"):
        LogWriter(tmp_path / "y.mcap", metadata={"seed": 3})
    with pytest.raises(BadInput, match="reserved"):
        LogWriter(tmp_path / "z.mcap", metadata={"format_version": "9"})


def test_writer_keeps_data_when_the_run_fails(tmp_path: Path) -> None:
    """A failed run never becomes the log; what it wrote is kept, whole, beside it."""
    path = tmp_path / "x.mcap"
    with pytest.raises(RuntimeError), LogWriter(path) as log:
        log.write("/controller/state", {"state": "a"}, 0)
        raise RuntimeError("the controller crashed")
    assert not path.exists()
    with LogReader(log.partial_path) as r:
        assert r.info.recovery is None and r.info.message_count == 1
    with pytest.raises(BadInput, match="interrupted recording: recover it"):
        LogWriter(path)
    # a failure before any message leaves nothing behind
    with pytest.raises(RuntimeError), LogWriter(tmp_path / "y.mcap"):
        raise RuntimeError("bad input found before the first frame")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.mcap.partial"]


def test_empty_log_is_valid(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "e.mcap", metadata={"scene": "none"}):
        pass
    with LogReader(tmp_path / "e.mcap") as log:
        assert log.info.message_count == 0 and log.info.recovery is None
        assert log.info.metadata["scene"] == "none"
        assert list(log.messages()) == []


def _foreign_log(path: Path, profile: str, fields: dict[str, str] | None) -> None:
    with open(path, "wb") as f:
        w = McapWriter(f)
        w.start(profile=profile, library=LIBRARY)
        if fields is not None:
            w.add_metadata(S.METADATA_NAME, fields)
        sid = w.register_schema("x", "jsonschema", b"{}")
        cid = w.register_channel("/controller/state", "json", sid)
        w.add_message(cid, 0, b'{"state":"a"}', 0)
        w.finish()


def _signed(fields: dict[str, str]) -> dict[str, str]:
    """The log's metadata fields with their right CRC."""
    return {**fields, "crc32": S.metadata_crc(S.PROFILE, LIBRARY, fields)}


@pytest.mark.parametrize(("profile", "fields", "message"), [
    ("ros2", None, "not an imitation log"),
    (S.PROFILE, None, "metadata record is gone or damaged"),
    (S.PROFILE, _signed({"format_version": "99"}), "version '99' is not supported"),
    (S.PROFILE, {"format_version": "1", "crc32": "00000000"}, "fails its CRC"),
])
def test_rejects_mcap_files_that_are_not_ours_or_of_another_version(
        tmp_path: Path, profile: str, fields: dict[str, str] | None, message: str) -> None:
    _foreign_log(tmp_path / "other.mcap", profile, fields)
    with pytest.raises(BadInput, match=message):
        LogReader(tmp_path / "other.mcap")


def test_rejects_channels_of_other_topics_or_schemas(tmp_path: Path) -> None:
    """A log with our header whose chunks carry a foreign channel is damaged from there."""
    _foreign_log(tmp_path / "f.mcap", S.PROFILE, _signed({"format_version": "1"}))  # schema "x"
    with LogReader(tmp_path / "f.mcap") as log, pytest.raises(BadInput, match="wrong schema"):
        log.info  # noqa: B018


def test_reader_rejects_missing_non_mcap_and_directories(tmp_path: Path) -> None:
    with pytest.raises(BadInput, match="no such log file"):
        LogReader(tmp_path / "missing.mcap")
    with pytest.raises(BadInput, match="not a file"):
        LogReader(tmp_path)
    (tmp_path / "t.mcap").write_text("hello, not a log\n")
    with pytest.raises(BadInput, match="not an MCAP file"):
        LogReader(tmp_path / "t.mcap")


def test_reader_rejects_schema_violations_inside_valid_chunks(tmp_path: Path) -> None:
    """A hostile writer with correct CRCs still cannot hand out garbage messages."""
    path = tmp_path / "h.mcap"
    with LogWriter(path) as log:
        log.write("/truth/stick_figure", {"stick_rad": [0.0, 0.0, 0.0, 0.0]}, 0)
    data = bytearray(path.read_bytes())
    # rewrite the chunk uncompressed, with a NaN in the message, and fix up every CRC
    with LogReader(path) as r:
        chunk = r.info.chunks[0]


    body = bytes(data[chunk.start_byte + 9:chunk.end_byte])
    comp_len_at = 8 + 8 + 8 + 4 + 4 + 4
    raw = zstandard.ZstdDecompressor().decompress(body[comp_len_at + 8:])
    bad = raw.replace(b"[0.0,0.0,0.0,0.0]", b"[0.0,0.0,0.0,NaN]")
    new_body = (body[:16] + len(bad).to_bytes(8, "little") + zlib.crc32(bad).to_bytes(4, "little")
                + (0).to_bytes(4, "little") + len(bad).to_bytes(8, "little") + bad)
    out = data[:chunk.start_byte] + bytes([6]) + len(new_body).to_bytes(8, "little") + new_body
    path.write_bytes(bytes(out))  # the rest of the file is gone: a recovered log
    with LogReader(path) as r:
        assert r.info.recovery is not None and r.info.message_count == 1
        with pytest.raises(BadInput, match="invalid JSON"):
            list(r.messages())


def test_camera_model_may_change_between_frames(tmp_path: Path) -> None:
    cams = [synthetic.nao_top_camera(W, H),
            CameraModel.from_fov("moved", W, H, 0.9, 0.7, position_m=(0.1, 0.0, 0.2))]
    frames = [CameraFrame(i, cams[(i // 2) % 2], bytes([i]) * (2 * W * H)).to_message()
              for i in range(7)]
    with LogWriter(tmp_path / "c.mcap") as log:
        for i, f in enumerate(frames):
            log.write(topics.FRAME, f, i)
    with LogReader(tmp_path / "c.mcap") as log:
        back = []
        for m in log.messages():
            m.data["camera"]["fx_px"] = -1.0  # callers own what they get
            back.append(m.data)
    for f in frames:
        f["camera"]["fx_px"] = -1.0
    assert back == frames
    assert [b["camera"]["name"] for b in back] == ["CameraTop"] * 2 + ["moved"] * 2 \
        + ["CameraTop"] * 2 + ["moved"]


def test_camera_model_from_vision_camera() -> None:
    from vision.camera import Camera

    cam = Camera.looking_forward(320, 240, 47.8, 36.8, position_m=(0.05, 0.0, 0.19),
                                 pitch_down_deg=10.0)
    model = CameraModel.from_camera(cam, "CameraTop")
    assert (model.fx_px, model.fy_px, model.cx_px, model.cy_px) == pytest.approx(
        (cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px))
    assert model.rotation() == pytest.approx(cam.rotation)
    assert model.position_m == pytest.approx((0.05, 0.0, 0.19))
    # the synthetic Nao camera's quaternion looks along +x of V with the image upright
    r = synthetic.nao_top_camera().rotation()
    assert r[:, 2] == pytest.approx([1, 0, 0]) and r[:, 1] == pytest.approx([0, 0, -1])


def test_read_speed_benchmark_reads_every_frame() -> None:
    from robotlib.log.bench import compare_frame_encodings, read_speed

    assert read_speed(n_frames=6, width_px=32, height_px=24, repeats=1) > 0
    sizes = compare_frame_encodings(n_frames=4, frames_per_chunk=2)
    # base64 carries 4 characters per 3 bytes: it cannot compress smaller than the raw bytes
    assert sizes["base64-json"]["bytes_per_frame"] > sizes["json-header+raw"]["bytes_per_frame"]

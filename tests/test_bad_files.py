"""Every hostile file of issue 16 exits 2 with one line, never a traceback, within bounds.

Each case is read twice: by its reader function (BadInput, one line, bounded time and memory:
no claimed size is allocated) and by the real command line that reads it (exit code 2 and
one line on stderr): `robotlib imitate --motion`, `--colour-table`, `--inverse-models`, and
`robotlib log info` / `log recover` for logs.
"""

from __future__ import annotations

import time
import tracemalloc
from pathlib import Path

import bad_files as B
import pytest

from robotlib.cli import main
from robotlib.common.errors import BadInput
from robotlib.inverse import nets_file
from robotlib.log import LogReader
from robotlib.motion import read_points
from vision import table_file

MAX_PEAK_BYTES = 64 * 1024 * 1024
MAX_SECONDS = 10.0

CASES = {
    # motion files
    "trc NumFrames nan": ("motion", ".trc", lambda t: B.trc(n_frames="nan")),
    "trc NumFrames 1e400": ("motion", ".trc", lambda t: B.trc(n_frames="1e400")),
    "trc NumMarkers nan": ("motion", ".trc", lambda t: B.trc(n_markers="nan")),
    "trc NumMarkers 1e400": ("motion", ".trc", lambda t: B.trc(n_markers="1e400")),
    "trc NumFrames 1e12": ("motion", ".trc", lambda t: B.trc(n_frames="1e12")),
    "bvh nested 100000 deep": ("motion", ".bvh", lambda t: B.deep_bvh()),
    "c3d claims 65535 frames": ("motion", ".c3d", B.c3d_many_frames),
    # issue 33: a motion file's total work (joints, samples, duration) is bounded
    "bvh 4000 joints without channels": ("motion", ".bvh", lambda t: B.bvh_bare_joints()),
    "bvh 600 joints": ("motion", ".bvh", lambda t: B.bvh_bare_joints(600, 4)),
    "bvh 300 s of 1 s samples": ("motion", ".bvh", lambda t: B.bvh_long()),
    "bvh 121 s at 1 kHz": ("motion", ".bvh", lambda t: B.bvh_long(121.0, 0.001)),
    "trc 501 markers": ("motion", ".trc", lambda t: B.trc(n_markers="501")),
    "trc NumFrames at 100 Hz for 300 s": ("motion", ".trc", lambda t: B.trc(n_frames="30000")),
    "trc times spanning 300 s": ("motion", ".trc", lambda t: B.trc_long_times()),
    # colour tables
    "colour table bits Infinity": ("table", ".npz", lambda t: B.colour_table_bits("Infinity")),
    "colour table bits 1e400": ("table", ".npz", lambda t: B.colour_table_bits("1e400")),
    "colour table JSON 100000 deep": ("table", ".npz", lambda t: B.colour_table_deep_json()),
    "colour table npy claims 2^40 entries": ("table", ".npz",
                                             lambda t: B.colour_table_huge_npy()),
    "colour table 64 MiB zip bomb": ("table", ".npz", lambda t: B.colour_table_zip_bomb()),
    # inverse models
    "inverse layer size Infinity": ("inverse", ".npz", lambda t: B.inverse_layer("Infinity")),
    "inverse layer size 1e400": ("inverse", ".npz", lambda t: B.inverse_layer("1e400")),
    "inverse hidden size 1e400": ("inverse", ".npz", lambda t: B.inverse_hidden("1e400")),
    "inverse layer size 1e9": ("inverse", ".npz", lambda t: B.inverse_layer("1000000000")),
    # perception logs
    "log record of 2^63 bytes": ("log", ".mcap", lambda t: B.log_huge_record()),
    "log chunk claims 2^40 bytes": ("log", ".mcap", lambda t: B.log_huge_chunk_claim()),
    "log message 100000 deep": ("log-messages", ".mcap",
                                lambda t: B.log_with_message(B.deep_json())),
    "log message with 1e400": ("log-messages", ".mcap", lambda t: B.log_with_message(
        b'{"state": "x", "target_index": 1e400}')),
    "log message with NaN": ("log-messages", ".mcap", lambda t: B.log_with_message(
        b'{"state": "x", "detail": NaN}')),
    "log frame claims 2^60 bytes": ("log-messages", ".mcap", lambda t: B.log_with_message(
        B.frame_claiming(2**60), topic="/camera/frame")),
}


def _read(kind: str, path: Path) -> None:
    if kind == "motion":
        read_points(path)
    elif kind == "table":
        table_file.load(path)
    elif kind == "inverse":
        nets_file.load(path)
    else:
        with LogReader(path) as r:
            for _ in r.messages():
                pass


def _argv(kind: str, path: Path, tmp: Path) -> list[str]:
    out = str(tmp / "out")
    fast = ["--backend", "kinematic", "--no-log", "--out", out]
    if kind == "motion":
        return ["imitate", "--motion", str(path), "--perception", "oracle", "--inverse",
                "closed-form", *fast]
    if kind == "table":
        return ["imitate", "--figure", "hline", "--colour-table", str(path), *fast]
    if kind == "inverse":
        return ["imitate", "--figure", "hline", "--perception", "oracle", "--inverse-models",
                str(path), *fast]
    if kind == "log":
        return ["log", "info", str(path)]
    return ["log", "recover", str(path), str(tmp / "recovered.mcap")]


@pytest.fixture(params=sorted(CASES), ids=sorted(CASES))
def case(request, tmp_path):
    kind, suffix, build = CASES[request.param]
    path = tmp_path / f"bad{suffix}"
    path.write_bytes(build(tmp_path))
    return kind, path


def test_the_reader_raises_one_line_within_bounds(case) -> None:
    kind, path = case
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        with pytest.raises(BadInput) as err:
            _read(kind, path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - t0 < MAX_SECONDS
    assert peak < MAX_PEAK_BYTES, peak
    assert "\n" not in str(err.value) and str(path) in str(err.value)


def test_the_command_exits_2_with_one_line(case, tmp_path, capsys) -> None:
    kind, path = case
    try:
        rc = main(_argv(kind, path, tmp_path))
    except SystemExit as exc:
        rc = int(exc.code or 0)
    _, err = capsys.readouterr()
    assert rc == 2, err
    assert err.count("\n") == 1 and err.startswith("robotlib: error: "), err
    assert "Traceback" not in err
    assert not (tmp_path / "recovered.mcap").exists()


def test_the_valid_samples_are_read(tmp_path) -> None:
    """The files the hostile ones are made from are themselves fine."""
    for kind, suffix, data in [("motion", ".trc", B.trc()), ("motion", ".bvh", B.bvh()),
                               ("motion", ".bvh", B.bvh_long(119.0, 1 / 30)),  # near the limit
                               ("motion", ".c3d", B.c3d(tmp_path)),
                               ("table", ".npz", B.COLOUR_TABLE.read_bytes()),
                               ("inverse", ".npz", B.INVERSE.read_bytes()),
                               ("log-messages", ".mcap", B.log_with_message(
                                   b'{"state": "x", "extra": [[1]]}'))]:
        path = tmp_path / f"good{suffix}"
        path.write_bytes(data)
        _read(kind, path)

"""C3D through the `c3d` library: Intel, DEC and MIPS files, real clips, bad files as BadInput.

Test files come from two independent writers (tests/c3d_files.py): the library's own (Intel)
and ours (all three layouts).
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from c3d_files import write_layout, write_with_library
from hypothesis import given, settings
from hypothesis import strategies as st

from robotlib.common.errors import BadInput
from robotlib.motion import load_motion, read_c3d, read_trc
from vision.stick_figure import angle_between_deg

UTD = Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap" / "utd_mhad"
CLIP = UTD / "a9_s1_t1.trc"
CLIPS = sorted(UTD.glob("*.trc")) if UTD.is_dir() else []

NAMES = ["RSHO", "RELB", "RWRI", "LSHO", "Subject:LASI", "RASI"]
LAYOUTS = ["intel", "dec", "mips"]


def _points(rng, n=7):
    return rng.uniform(-2.0, 2.0, size=(n, len(NAMES), 3))


def test_float_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(1)
    pts = _points(rng).astype(np.float32).astype(float)  # representable in float32
    pts[3, 2] = np.nan  # an invalid sample
    path = write_with_library(tmp_path / "f.c3d", NAMES, pts, 120.0, fmt="float", units="m",
                              scale=0.01)
    traj = read_c3d(path)
    assert list(traj.names) == NAMES
    assert traj.rate_hz == 120.0
    np.testing.assert_array_equal(traj.points_m, pts)  # NaN compares equal here
    np.testing.assert_allclose(traj.times_s, np.arange(7) / 120.0)
    assert path.stat().st_size % 512 == 0


def test_int_round_trip_is_exact_on_the_grid(tmp_path):
    rng = np.random.default_rng(2)
    step_m = 2.0**-12  # an exact binary step, 0.24 mm
    pts = rng.integers(-32000, 32000, size=(9, len(NAMES), 3)) * step_m
    pts[0, 0] = np.nan
    path = write_with_library(tmp_path / "i.c3d", NAMES, pts, 100.0, fmt="int", units="m",
                              scale=step_m)
    np.testing.assert_array_equal(read_c3d(path).points_m, pts)
    # the data section holds 16-bit words: half the float file's size
    f = write_with_library(tmp_path / "f.c3d", NAMES, pts, 100.0, fmt="float", units="m")
    assert f.stat().st_size > path.stat().st_size


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("fmt", ["float", "int"])
def test_every_processor_layout_is_read(tmp_path, layout, fmt):
    """Intel, DEC (VAX floats) and MIPS (big-endian) files give the same points."""
    rng = np.random.default_rng(3)
    step_m = 2.0**-11
    pts = rng.integers(-30000, 30000, size=(5, len(NAMES), 3)) * step_m  # exact in both
    pts[2, 4] = np.nan
    path = write_layout(tmp_path / f"{layout}.c3d", NAMES, pts, 60.0, processor=layout,
                        fmt=fmt, units="m", scale=step_m)
    assert path.read_bytes()[512 + 3] == {"intel": 84, "dec": 85, "mips": 86}[layout]
    traj = read_c3d(path)
    assert list(traj.names) == NAMES and traj.rate_hz == 60.0
    np.testing.assert_array_equal(traj.points_m, pts)


def test_millimetre_files_are_read_in_metres(tmp_path):
    rng = np.random.default_rng(3)
    pts = _points(rng)
    for fmt, tol in (("float", 1e-7), ("int", 2.0 / 32000 / 2 * 1.01)):
        path = write_with_library(tmp_path / f"{fmt}.c3d", NAMES, pts, 50.0, fmt=fmt)
        traj = read_c3d(path)
        # int: half a step of (max |coordinate| / 32000) mm; float: float32 rounding
        assert np.max(np.abs(traj.points_m - pts)) <= tol


@pytest.mark.skipif(not CLIP.is_file(), reason=f"reference clip not found: {CLIP}")
@pytest.mark.parametrize(("writer", "layout", "fmt"), [
    ("library", "intel", "float"), ("library", "intel", "int"), ("ours", "dec", "float"),
    ("ours", "mips", "float"), ("ours", "dec", "int")])
def test_a_clip_through_c3d_gives_the_same_arm_motion(tmp_path, writer, layout, fmt):
    traj = read_trc(CLIP)
    path = tmp_path / "clip.c3d"
    if writer == "library":
        write_with_library(path, traj.names, traj.points_m, traj.rate_hz, fmt=fmt)
    else:
        write_layout(path, traj.names, traj.points_m, traj.rate_hz, processor=layout, fmt=fmt)
    via_c3d, via_trc = load_motion(path), load_motion(CLIP)
    assert via_c3d.n_frames == via_trc.n_frames
    # the TRC's time stamps are rounded to 10 us, the C3D's are exact multiples of 1/30 s
    assert np.max(angle_between_deg(via_c3d.upper, via_trc.upper)) < 0.5
    assert np.max(angle_between_deg(via_c3d.lower, via_trc.lower)) < 0.5


@pytest.mark.slow
@pytest.mark.skipif(not CLIPS, reason=f"UTD-MHAD clips not found at {UTD}")
def test_every_utd_clip_reads_the_same_in_every_layout(tmp_path):
    for clip in CLIPS:
        traj = read_trc(clip)
        for layout in LAYOUTS:
            path = write_layout(tmp_path / "c.c3d", traj.names, traj.points_m, traj.rate_hz,
                                processor=layout)
            got = read_c3d(path)
            assert got.names == traj.names, clip
            finite = np.isfinite(traj.points_m)
            assert np.array_equal(np.isfinite(got.points_m), finite), clip
            # float32 millimetres: well under a micrometre for points within 2 m
            assert np.max(np.abs(got.points_m[finite] - traj.points_m[finite])) < 1e-6, clip


def _good_file(tmp_path) -> bytes:
    path = write_with_library(tmp_path / "g.c3d", NAMES, _points(np.random.default_rng(4)),
                              100.0)
    return path.read_bytes()


def _expect_bad(tmp_path, data: bytes, message: str) -> None:
    path = tmp_path / "bad.c3d"
    path.write_bytes(data)
    with pytest.raises(BadInput, match=message):
        read_c3d(path)


def test_truncated_c3d_is_bad_input(tmp_path):
    data = _good_file(tmp_path)
    blocks = len(data) // 512
    _expect_bad(tmp_path, data[: 512 * (blocks - 1)], "truncated")
    _expect_bad(tmp_path, data[:700], "truncated|damaged")
    _expect_bad(tmp_path, data[:300], "not a C3D file")


def test_corrupt_c3d_is_bad_input(tmp_path):
    data = bytearray(_good_file(tmp_path))
    param = (data[0] - 1) * 512
    bad_key = bytearray(data)
    bad_key[1] = 0x51
    _expect_bad(tmp_path, bytes(bad_key), "not a C3D file")
    odd = bytearray(data)
    odd[param + 3] = 99
    _expect_bad(tmp_path, bytes(odd), "unknown C3D processor type 99")
    beyond = bytearray(data)
    beyond[0] = 200  # the parameter section would start beyond the file
    _expect_bad(tmp_path, bytes(beyond), "truncated before the parameter section")
    frames = bytearray(data)
    struct.pack_into("<H", frames, 8, 60000)  # the header claims 60000 frames (600 s)
    _expect_bad(tmp_path, bytes(frames), "truncated|damaged|longer than a demonstration")
    _expect_bad(tmp_path, b"", "not a C3D file")


def test_c3d_marker_roles_and_prefixes(tmp_path):
    """Plug-in-Gait names resolve by default; a Vicon 'Subject:' prefix is ignored."""
    names = NAMES + ["LPSI", "RPSI"]
    shoulder, elbow, wrist = (0.0, -0.2, 1.4), (0.0, -0.2, 1.1), (0.27, -0.2, 1.1)
    frame = [shoulder, elbow, wrist, (0.0, 0.2, 1.4), (0.1, 0.12, 0.9), (0.1, -0.12, 0.9)]
    frame += [(-0.1, 0.08, 0.95), (-0.1, -0.08, 0.95)]  # the pelvis centre is below the neck
    pts = np.repeat(np.array([frame]), 5, axis=0)
    path = write_with_library(tmp_path / "pig.c3d", names, pts, 100.0)
    m = load_motion(path, fps=100.0)
    assert "pelvis=Subject:LASI+RASI+LPSI+RPSI" in m.source
    np.testing.assert_allclose(m.upper, [[0, 0, -1]] * 5, atol=1e-6)
    np.testing.assert_allclose(m.lower, [[1, 0, 0]] * 5, atol=1e-6)
    with pytest.raises(BadInput, match="no point named 'RWRA' for role right_wrist"):
        load_motion(path, markers="right_wrist=RWRA")


@settings(max_examples=25, deadline=None)
@given(
    n_frames=st.integers(1, 40),
    n_points=st.integers(1, 12),
    seed=st.integers(0, 2**32 - 1),
    fmt=st.sampled_from(["float", "int"]),
    layout=st.sampled_from(LAYOUTS),
)
def test_c3d_round_trip_property(tmp_path_factory, n_frames, n_points, seed, fmt, layout):
    rng = np.random.default_rng(seed)
    step_m = 2.0**-10
    pts = rng.integers(-30000, 30000, size=(n_frames, n_points, 3)) * step_m
    pts[rng.random((n_frames, n_points)) < 0.1] = np.nan
    names = [f"M{i}" for i in range(n_points)]
    path = write_layout(tmp_path_factory.mktemp("c3d") / "p.c3d", names, pts, 60.0,
                        processor=layout, fmt=fmt, units="m", scale=step_m)
    traj = read_c3d(path)
    assert list(traj.names) == names
    np.testing.assert_array_equal(traj.points_m, pts)


def test_a_dec_zero_float_parameter_is_a_one_line_error(tmp_path):
    """A limitation of the `c3d` library: it converts a DEC float parameter of 0.0 (here
    ANALOG:RATE, in a file without analog channels) to -1.7e38, then finds the file
    inconsistent. That is a BadInput naming the layout, not a traceback."""
    pts = np.zeros((3, 2, 3))
    write_layout(tmp_path / "dec0.c3d", ["A", "B"], pts, 100.0, processor="dec",
                 analog_rate=0.0)
    with pytest.raises(BadInput, match="damaged C3D file .DEC layout: .*analog rate"):
        read_c3d(tmp_path / "dec0.c3d")
    write_layout(tmp_path / "intel0.c3d", ["A", "B"], pts, 100.0, analog_rate=0.0)
    np.testing.assert_array_equal(read_c3d(tmp_path / "intel0.c3d").points_m, pts)


@pytest.mark.parametrize("layout", ["intel", "dec"])
def test_our_test_files_are_read_alike_by_ezc3d(tmp_path, layout):
    """Optional: a third implementation (ezc3d, C++) reads our Intel and DEC files to the same
    points, so the test files are what those layouts are (ezc3d 1.7 reads no MIPS file).
    Skipped unless ezc3d is installed."""
    ezc3d = pytest.importorskip("ezc3d", reason="optional cross-check: pip install ezc3d")
    rng = np.random.default_rng(9)
    pts = rng.uniform(-2.0, 2.0, size=(4, 3, 3)).astype(np.float32).astype(float)
    path = write_layout(tmp_path / f"{layout}.c3d", ["A", "B", "C"], pts, 100.0,
                        processor=layout, units="m", scale=0.01)
    theirs = ezc3d.c3d(str(path))["data"]["points"][:3].transpose(2, 1, 0)  # (frames, pts, 3)
    np.testing.assert_allclose(theirs, pts, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(read_c3d(path).points_m, pts)

"""C3D: our writer and reader round-trip exactly (int and float), bad files are BadInput."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robotlib.motion import load_motion, read_c3d, read_trc, write_c3d
from vision.errors import BadInput
from vision.stick_figure import angle_between_deg

UTD = Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap" / "utd_mhad"
CLIP = UTD / "a9_s1_t1.trc"

NAMES = ["RSHO", "RELB", "RWRI", "LSHO", "Subject:LASI", "RASI"]


def _points(rng, n=7):
    return rng.uniform(-2.0, 2.0, size=(n, len(NAMES), 3))


def test_float_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(1)
    pts = _points(rng).astype(np.float32).astype(float)  # representable in float32
    pts[3, 2] = np.nan  # an invalid sample
    path = tmp_path / "f.c3d"
    write_c3d(path, NAMES, pts, 120.0, fmt="float", units="m")
    traj = read_c3d(path)
    assert list(traj.names) == NAMES
    assert traj.rate_hz == 120.0
    np.testing.assert_array_equal(traj.points_m, pts)  # NaN compares equal here
    np.testing.assert_allclose(traj.times_s, np.arange(7) / 120.0)
    assert path.stat().st_size % 512 == 0


def test_int_round_trip_is_exact_on_the_grid(tmp_path):
    rng = np.random.default_rng(2)
    step_m = 2.0**-12  # an exact binary step, 0.24 mm
    steps = rng.integers(-32000, 32000, size=(9, len(NAMES), 3))
    pts = steps * step_m
    pts[0, 0] = np.nan
    path = tmp_path / "i.c3d"
    write_c3d(path, NAMES, pts, 100.0, fmt="int", units="m", scale=step_m)
    traj = read_c3d(path)
    np.testing.assert_array_equal(traj.points_m, pts)
    # the data section holds 16-bit words: half the float file's size
    write_c3d(tmp_path / "f.c3d", NAMES, pts, 100.0, fmt="float", units="m")
    assert (tmp_path / "f.c3d").stat().st_size > path.stat().st_size


def test_millimetre_files_are_read_in_metres(tmp_path):
    rng = np.random.default_rng(3)
    pts = _points(rng)
    for fmt, tol in (("float", 1e-7), ("int", 2.0 / 32000 / 2 * 1.01)):
        path = tmp_path / f"{fmt}.c3d"
        write_c3d(path, NAMES, pts, 50.0, fmt=fmt, units="mm")
        traj = read_c3d(path)
        # int: half a step of (max |coordinate| / 32000) mm; float: float32 rounding
        assert np.max(np.abs(traj.points_m - pts)) <= tol


@pytest.mark.skipif(not CLIP.is_file(), reason=f"reference clip not found: {CLIP}")
@pytest.mark.parametrize("fmt", ["float", "int"])
def test_a_clip_through_c3d_gives_the_same_arm_motion(tmp_path, fmt):
    traj = read_trc(CLIP)
    path = tmp_path / "clip.c3d"
    write_c3d(path, traj.names, traj.points_m, traj.rate_hz, fmt=fmt, units="mm")
    via_c3d, via_trc = load_motion(path), load_motion(CLIP)
    assert via_c3d.n_frames == via_trc.n_frames
    # the TRC's time stamps are rounded to 10 us, the C3D's are exact multiples of 1/30 s
    assert np.max(angle_between_deg(via_c3d.upper, via_trc.upper)) < 0.5
    assert np.max(angle_between_deg(via_c3d.lower, via_trc.lower)) < 0.5


def _good_file(tmp_path) -> bytes:
    path = tmp_path / "g.c3d"
    write_c3d(path, NAMES, _points(np.random.default_rng(4)), 100.0)
    return path.read_bytes()


def _expect_bad(tmp_path, data: bytes, message: str) -> None:
    path = tmp_path / "bad.c3d"
    path.write_bytes(data)
    with pytest.raises(BadInput, match=message):
        read_c3d(path)


def test_truncated_c3d_is_bad_input(tmp_path):
    data = _good_file(tmp_path)
    # the padded data section is 512 bytes; 7 frames x 6 points x 16 bytes = 672 -> 2 blocks
    _expect_bad(tmp_path, data[: 512 * 3 + 100], "truncated")
    _expect_bad(tmp_path, data[:700], "truncated|parameter")
    _expect_bad(tmp_path, data[:300], "not a C3D file")


def test_corrupt_c3d_is_bad_input(tmp_path):
    data = bytearray(_good_file(tmp_path))
    bad_key = bytearray(data)
    bad_key[1] = 0x51
    _expect_bad(tmp_path, bytes(bad_key), "not a C3D file")
    dec = bytearray(data)
    dec[512 + 3] = 85
    _expect_bad(tmp_path, bytes(dec), "DEC-format")
    mips = bytearray(data)
    mips[512 + 3] = 86
    _expect_bad(tmp_path, bytes(mips), "MIPS-format")
    used = bytearray(data)
    struct.pack_into("<H", used, 2, 5)  # the header disagrees with POINT:USED
    _expect_bad(tmp_path, bytes(used), "POINT:USED is 6 but the header says 5")
    _expect_bad(tmp_path, b"", "not a C3D file")


def test_writer_rejects_bad_arrays(tmp_path):
    with pytest.raises(BadInput, match="N, M, 3"):
        write_c3d(tmp_path / "x.c3d", NAMES, np.zeros((4, 2, 3)), 100.0)
    with pytest.raises(BadInput, match="unknown C3D format"):
        write_c3d(tmp_path / "x.c3d", NAMES, np.zeros((4, 6, 3)), 100.0, fmt="dec")
    with pytest.raises(BadInput, match="overflow"):
        write_c3d(tmp_path / "x.c3d", NAMES, np.ones((4, 6, 3)), 100.0, fmt="int", scale=1e-6)


def test_c3d_marker_roles_and_prefixes(tmp_path):
    """Plug-in-Gait names resolve by default; a Vicon 'Subject:' prefix is ignored."""
    names = NAMES + ["LPSI", "RPSI"]
    shoulder, elbow, wrist = (0.0, -0.2, 1.4), (0.0, -0.2, 1.1), (0.27, -0.2, 1.1)
    frame = [shoulder, elbow, wrist, (0.0, 0.2, 1.4), (0.1, 0.12, 0.9), (0.1, -0.12, 0.9)]
    frame += [(-0.1, 0.08, 0.95), (-0.1, -0.08, 0.95)]  # the pelvis centre is below the neck
    pts = np.repeat(np.array([frame]), 5, axis=0)
    path = tmp_path / "pig.c3d"
    write_c3d(path, names, pts, 100.0)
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
)
def test_c3d_round_trip_property(tmp_path_factory, n_frames, n_points, seed, fmt):
    rng = np.random.default_rng(seed)
    step_m = 2.0**-10
    pts = rng.integers(-30000, 30000, size=(n_frames, n_points, 3)) * step_m
    pts[rng.random((n_frames, n_points)) < 0.1] = np.nan
    names = [f"M{i}" for i in range(n_points)]
    path = tmp_path_factory.mktemp("c3d") / "p.c3d"
    write_c3d(path, names, pts, 60.0, fmt=fmt, units="m", scale=step_m)
    traj = read_c3d(path)
    assert list(traj.names) == names
    np.testing.assert_array_equal(traj.points_m, pts)


@pytest.mark.filterwarnings("ignore::UserWarning")  # the library warns about absent analog data
def test_cross_check_with_the_c3d_library(tmp_path):
    """Optional: the independent `c3d` package (EmbodiedCognition/py-c3d) reads our files and
    writes files that we read. Skipped unless that package is installed."""
    c3dlib = pytest.importorskip("c3d", reason="optional cross-check: pip install c3d")
    rng = np.random.default_rng(8)
    mm = rng.uniform(-2000, 2000, size=(6, 3, 3)).astype(np.float32).astype(float)
    names = ["RSHO", "RELB", "RWRI"]
    ours = tmp_path / "ours.c3d"
    write_c3d(ours, names, mm / 1000.0, 100.0, fmt="float", units="mm")
    with ours.open("rb") as fh:
        reader = c3dlib.Reader(fh)
        assert [label.strip() for label in reader.point_labels] == names
        got = np.array([p[:, :3] for _, p, _ in reader.read_frames()])
    np.testing.assert_allclose(got, mm, rtol=0, atol=1e-3)  # float32 millimetres

    writer = c3dlib.Writer(point_rate=100.0, analog_rate=0.0, point_scale=-0.1)
    writer.set_point_labels(names)
    frames = []
    for k in range(6):
        p = np.zeros((3, 5))
        p[:, :3] = mm[k]
        p[1, 3] = -1.0 if k == 2 else 0.0  # one invalid sample
        frames.append((p, np.zeros((0, 0))))
    writer.add_frames(frames)
    theirs = tmp_path / "theirs.c3d"
    with theirs.open("wb") as fh:
        writer.write(fh)
    traj = read_c3d(theirs)
    expected = mm / 1000.0
    expected[2, 1] = np.nan
    assert traj.names == tuple(names) and traj.rate_hz == 100.0
    np.testing.assert_allclose(traj.points_m, expected, atol=1e-12)

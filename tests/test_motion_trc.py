"""TRC reading, body frame, resampling and gaps, tested on the real UTD-MHAD clips."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.motion import (
    PointTrajectories,
    arm_motion_from_points,
    load_motion,
    parse_trc,
    read_trc,
)
from vision.stick_figure import angle_between_deg

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
UTD = DATA / "mocap" / "utd_mhad"
CLIPS = sorted(UTD.glob("*.trc")) if UTD.is_dir() else []
needs_data = pytest.mark.skipif(not CLIPS, reason=f"reference clips not found in {UTD}")


def _rotation(axis, angle_rad):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle_rad) * k + (1 - np.cos(angle_rad)) * k @ k


@needs_data
@pytest.mark.parametrize("path", CLIPS, ids=[p.name for p in CLIPS])
def test_every_utd_clip_gives_unit_directions_at_15_fps(path):
    traj = read_trc(path)
    assert len(traj.names) == 20 and traj.rate_hz == 30.0
    m = load_motion(path)
    assert m.fps == 15.0
    np.testing.assert_allclose(np.diff(m.times_s), 1 / 15.0, atol=1e-12)
    assert m.times_s[0] == 0.0
    # the clip's duration is kept: the last output frame is within one frame of the end
    assert traj.times_s[-1] - traj.times_s[0] - m.times_s[-1] < 1 / 15.0
    for d in (m.upper, m.lower):
        assert np.all(np.isfinite(d))
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
    # The performer starts with the arm hanging (README): the upper arm points down.
    assert angle_between_deg(m.upper[0], [0.0, 0.0, -1.0]) < 25.0
    # and the arm is raised at some point (every action is drawn in front of the body)
    assert np.max(m.lower[:, 0]) > 0.7, "forearm should point forward (towards the sensor)"


@needs_data
@pytest.mark.parametrize("action, sign", [("a9", -1), ("a10", +1)])
def test_circle_direction_fixes_handedness(action, sign):
    """a9 is drawn clockwise, a10 counter-clockwise; seen from behind, as the performer sees it.

    A mirrored body frame (left and right swapped) would flip both signs.
    """
    for subject in ("s1", "s2"):
        m = load_motion(UTD / f"{action}_{subject}_t1.trc")
        _, wrist = m.joint_points(0.30, 0.27)
        u, v = -wrist[:, 1], wrist[:, 2]  # image coordinates from behind: right, up
        raised = v > -0.2
        c = np.array([u[raised].mean(), v[raised].mean()])
        ang = np.unwrap(np.arctan2(v[raised] - c[1], u[raised] - c[0]))
        turns = (ang[-1] - ang[0]) / (2 * np.pi)
        assert sign * turns > 0.7, f"{action}_{subject}: {turns:.2f} turns"


@needs_data
def test_rotating_and_translating_a_clip_leaves_directions_unchanged():
    traj = read_trc(CLIPS[0])
    ref = arm_motion_from_points(traj)
    rng = np.random.default_rng(7)
    for axis in ([0.0, 1.0, 0.0], rng.normal(size=3)):  # about the vertical, then any axis
        rot = _rotation(axis, rng.uniform(0.3, 6.0))
        moved = traj.points_m @ rot.T + rng.normal(size=3) * 2.0
        m = arm_motion_from_points(
            PointTrajectories(traj.times_s, traj.names, moved, traj.rate_hz, "moved")
        )
        np.testing.assert_allclose(m.upper, ref.upper, atol=1e-9)
        np.testing.assert_allclose(m.lower, ref.lower, atol=1e-9)


@needs_data
def test_a_mirror_image_is_not_the_same_motion():
    traj = read_trc(CLIPS[0])
    mirrored = traj.points_m * np.array([-1.0, 1.0, 1.0])
    swap = {"Left": "Right", "Right": "Left"}
    names = tuple(
        next((n.replace(a, b, 1) for a, b in swap.items() if n.startswith(a)), n)
        for n in traj.names
    )
    ref = arm_motion_from_points(traj)
    m = arm_motion_from_points(PointTrajectories(traj.times_s, names, mirrored, 30.0, "mirror"))
    # the left arm of the mirror is the right arm: its lateral component flips sign
    assert np.max(angle_between_deg(m.upper, ref.upper)) > 5.0


@needs_data
def test_explicit_markers_override_defaults():
    a = load_motion(CLIPS[0])
    b = load_motion(CLIPS[0], markers="right_wrist=RightHand,pelvis=Spine")
    c = load_motion(CLIPS[0], markers={"right_wrist": "RightWrist", "pelvis": "HipCenter"})
    np.testing.assert_allclose(c.lower, a.lower, atol=1e-12)
    assert np.max(angle_between_deg(b.lower, a.lower)) > 1.0
    assert "right_wrist=RightHand" in b.source


@needs_data
def test_unknown_marker_name_lists_the_available_ones():
    with pytest.raises(BadInput, match=r"right_elbow.*available: Head, ShoulderCenter"):
        load_motion(CLIPS[0], markers="right_elbow=RELB")
    with pytest.raises(BadInput, match="unknown role"):
        load_motion(CLIPS[0], markers="nose=Head")


@needs_data
def test_missing_samples_are_bridged_within_the_limit():
    traj = read_trc(CLIPS[0])
    ref = arm_motion_from_points(traj, fps=30.0)
    pts = traj.points_m.copy()
    k = traj.names.index("RightElbow")
    pts[20:23, k] = np.nan  # 3 samples at 30 Hz: a 0.133 s hole between valid samples
    m = arm_motion_from_points(
        PointTrajectories(traj.times_s, traj.names, pts, 30.0, "gap"), fps=30.0
    )
    assert m.n_frames == ref.n_frames and np.all(np.isfinite(m.upper))
    assert ref.gap_filled is None
    np.testing.assert_array_equal(np.flatnonzero(m.gap_filled), [20, 21, 22])  # reported
    # interpolated frames stay near the recorded ones (the arm moves little in 0.1 s)
    assert np.max(angle_between_deg(m.upper[20:23], ref.upper[20:23])) < 15.0
    np.testing.assert_allclose(m.upper[:19], ref.upper[:19], atol=1e-12)  # before the hole

    pts[10:40, k] = np.nan  # a 1 s hole
    with pytest.raises(BadInput, match="gap of 1.033 s"):
        arm_motion_from_points(PointTrajectories(traj.times_s, traj.names, pts, 30.0, "gap"))
    m = arm_motion_from_points(
        PointTrajectories(traj.times_s, traj.names, pts, 30.0, "gap"), max_gap_s=2.0
    )
    assert np.all(np.isfinite(m.lower))


@needs_data
def test_mostly_missing_clip_is_rejected_and_ends_are_trimmed():
    traj = read_trc(CLIPS[0])
    pts = traj.points_m.copy()
    k = traj.names.index("RightWrist")
    pts[:5, k] = np.nan
    m = arm_motion_from_points(
        PointTrajectories(traj.times_s, traj.names, pts, 30.0, "t"), fps=30.0
    )
    assert m.n_frames == traj.n_frames - 5
    pts[: int(0.6 * traj.n_frames), k] = np.nan
    with pytest.raises(BadInput, match="mostly missing"):
        arm_motion_from_points(PointTrajectories(traj.times_s, traj.names, pts, 30.0, "t"))


def _small_trc(rows: list[str], n_frames: int | None = None, units: str = "mm") -> str:
    names = ["RightShoulder", "RightElbow", "RightWrist", "LeftShoulder", "HipCenter"]
    head = [
        "PathFileType\t4\t(X/Y/Z)\tsmall.trc",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits",
        f"100\t100\t{len(rows) if n_frames is None else n_frames}\t{len(names)}\t{units}",
        "Frame#\tTime\t" + "\t\t\t".join(names) + "\t\t",
        "\t\t" + "\t".join(f"X{i}\tY{i}\tZ{i}" for i in range(1, 6)),
        "",
    ]
    return "\n".join(head + rows) + "\n"


# Standing facing +x (z up), arm hanging: shoulder (0,-200,1400) mm, elbow 300 mm below it.
_ROW = "0\t-200\t1400\t0\t-200\t1100\t{wx}\t-200\t{wz}\t0\t200\t1400\t0\t0\t900"


def _rows(n: int, missing_wrist_at: int | None = None) -> list[str]:
    out = []
    for i in range(n):
        row = _ROW.format(wx=270, wz=1100)  # forearm straight forward
        if i == missing_wrist_at:
            row = row.replace("\t270\t-200\t1100\t", "\t\t\t\t")
        out.append(f"{i + 1}\t{i / 100:.2f}\t{row}")
    return out


def test_small_trc_units_and_missing_cells():
    traj = parse_trc(_small_trc(_rows(4, missing_wrist_at=2)))
    np.testing.assert_allclose(traj.point("RightShoulder")[0], [0.0, -0.2, 1.4])
    assert np.all(np.isnan(traj.point("RightWrist")[2]))
    np.testing.assert_allclose(traj.times_s, [0.0, 0.01, 0.02, 0.03])
    m = arm_motion_from_points(traj, fps=100.0)
    np.testing.assert_allclose(m.upper, [[0.0, 0.0, -1.0]] * 4, atol=1e-12)
    np.testing.assert_allclose(m.lower, [[1.0, 0.0, 0.0]] * 4, atol=1e-12)


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda t: t[: t.rindex("\t")], "cells, expected 17"),  # cut inside the last row
        (lambda t: t.rsplit("\n", 2)[0] + "\n", "header says 4 frames but 3"),  # a row lost
        (lambda t: t.replace("\t1100\t0\t200", "\t1l00\t0\t200", 1), "not a number"),
        (lambda t: t.replace("\tmm", "\tfurlong"), "unknown length unit"),
        (lambda t: t.replace("PathFileType", "Garbage"), "not a TRC file"),
        (lambda t: t.replace("\t5\tmm", "\t6\tmm"), "NumMarkers is 6"),
        (lambda t: "\n".join(t.splitlines()[:3]), "not a TRC file"),
    ],
)
def test_malformed_trc_is_bad_input(mutate, message):
    with pytest.raises(BadInput, match=message):
        parse_trc(mutate(_small_trc(_rows(4))))


def test_trc_file_errors(tmp_path):
    with pytest.raises(BadInput, match="no such file"):
        load_motion(tmp_path / "absent.trc")
    (tmp_path / "clip.xyz").write_text("x")
    with pytest.raises(BadInput, match="unknown motion file type"):
        load_motion(tmp_path / "clip.xyz")
    p = tmp_path / "c.trc"
    p.write_text(_small_trc(_rows(4)))
    with pytest.raises(BadInput, match="frame rate"):
        load_motion(p, fps=float("nan"))
    with pytest.raises(BadInput, match="frame rate"):
        load_motion(p, fps=-15)


def test_trc_times_must_increase():
    rows = _rows(3)
    rows[2] = rows[2].replace("\t0.02\t", "\t0.00\t", 1)
    with pytest.raises(BadInput, match="strictly increasing"):
        parse_trc(_small_trc(rows))


def test_trc_with_windows_line_endings_and_bom(tmp_path):
    path = tmp_path / "win.trc"
    path.write_bytes(b"\xef\xbb\xbf" + _small_trc(_rows(3)).replace("\n", "\r\n").encode())
    traj = read_trc(path)
    assert traj.n_frames == 3 and traj.names[0] == "RightShoulder"
    np.testing.assert_allclose(traj.point("HipCenter")[1], [0.0, 0.0, 0.9])

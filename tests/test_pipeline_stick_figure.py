"""Step 5's sources behind one interface, and short gaps bridged on the stick figures."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.pipeline.records import GroundTruth, Observation, PerceivedFrame
from robotlib.pipeline.stick_figure_step import MAX_GAP_FRAMES, PERCEPTION, SOURCES, bridge_gaps
from vision.stick_figure import stick_error_deg


def _frames(n: int, gaps: set[int], n_reg: int = 0) -> tuple[list[PerceivedFrame], np.ndarray]:
    t = np.linspace(0, 1, n)
    truth = np.stack([0.2 + 0.5 * t, 0.3 * t, -0.4 + t, 0.1 + 0.2 * t], axis=1)
    out = []
    for i in range(n):
        if i < n_reg:
            out.append(PerceivedFrame(np.full(4, np.nan), "registering"))
        elif i in gaps:
            out.append(PerceivedFrame(np.full(4, np.nan), "missing"))
        else:
            out.append(PerceivedFrame(truth[i], "ok"))
    return out, truth


def test_short_gaps_are_interpolated_and_flagged() -> None:
    frames, truth = _frames(12, {5, 6, 7}, n_reg=2)
    out = bridge_gaps(frames)
    for t in (5, 6, 7):
        assert out[t].status == "interpolated" and out[t].has_figure
        # a smooth motion: the great-circle interpolation lands near the truth
        assert stick_error_deg(out[t].stick, truth[t]).max() < 1.0
    assert [p.status for p in out[:2]] == ["registering"] * 2
    assert out[4] is frames[4] and out[8] is frames[8]


def test_frames_a_log_lost_are_never_filled_nor_bridged_across() -> None:
    frames, _ = _frames(12, {7}, n_reg=2)
    lost = PerceivedFrame(np.full(4, np.nan), "lost")
    frames[4] = frames[5] = lost
    out = bridge_gaps(frames)
    assert [p.status for p in out[4:6]] == ["lost"] * 2 and not out[4].has_figure
    assert out[7].status == "interpolated"  # a marker missing beside them is bridged
    frames[6] = PerceivedFrame(np.full(4, np.nan), "missing")  # after the lost ones
    out = bridge_gaps(frames)
    assert out[6].status == "missing"  # a lost frame before it: nothing to bridge from


def test_long_gaps_and_gaps_at_the_ends_stay_missing() -> None:
    frames, _ = _frames(14, {2, 3, 4, 5} | {8} | {13}, n_reg=1)
    frames[1] = PerceivedFrame(np.full(4, np.nan), "missing")  # a gap right after registration
    out = bridge_gaps(frames)
    assert MAX_GAP_FRAMES == 3
    assert [p.status for p in out[1:6]] == ["missing"] * 5  # 5 frames: too long
    assert out[8].status == "interpolated"
    assert out[13].status == "missing"  # at the end: nothing after it to interpolate to
    # the frame before the gap is a registration frame, so even a longer limit leaves it
    assert bridge_gaps(frames, max_gap=5)[3].status == "missing"
    longer, _ = _frames(10, {3, 4, 5, 6})
    assert bridge_gaps(longer)[4].status == "missing"
    assert bridge_gaps(longer, max_gap=4)[4].status == "interpolated"
    assert bridge_gaps(frames, max_gap=0) == tuple(frames)
    with pytest.raises(BadInput):
        bridge_gaps(frames, max_gap=-1)


def test_every_source_is_chosen_by_name_and_an_unknown_one_is_bad_input() -> None:
    assert set(SOURCES.names) == {"perspective", "thesis", "oracle"}
    assert SOURCES["oracle"].needs_frames is False
    assert SOURCES["thesis"].needs_frames and SOURCES["perspective"].needs_frames
    with pytest.raises(BadInput, match="unknown perception method 'magic'; choose one of"):
        SOURCES["magic"]
    with pytest.raises(BadInput, match="colour table"):
        SOURCES["perspective"].build(None, 10)


def test_one_perception_registry_holds_the_fuzzy_variants_too() -> None:
    """The fuzzy perception registers its vision variant into PERCEPTION and shares its
    oracle; SOURCES, the main job's choice, holds only the variants that give a figure."""
    from robotlib.fuzzy.perception import MODES

    assert set(MODES) <= set(PERCEPTION.names)
    assert PERCEPTION["colour-table"].needs_frames and "colour-table" not in SOURCES
    assert PERCEPTION["oracle"] is SOURCES["oracle"]
    with pytest.raises(BadInput, match="unknown perception method 'colour-table'"):
        SOURCES["colour-table"]
    with pytest.raises(ValueError, match="registered twice"):
        SOURCES.register("oracle", SOURCES["oracle"])


def test_the_oracle_registers_then_gives_the_truth() -> None:
    src = SOURCES["oracle"].build(None, 3)
    s = np.array([0.1, 0.2, 0.3, 0.4])
    got = [src.perceive(Observation(i, "", truth=GroundTruth(np.zeros(4), s))) for i in range(5)]
    assert [p.status for p in got] == ["registering"] * 3 + ["oracle"] * 2
    np.testing.assert_array_equal(got[4].stick, s)
    with pytest.raises(BadInput, match="ground truth"):
        src.perceive(Observation(5, ""))


def test_a_gap_is_bridged_over_the_same_time_at_any_camera_rate() -> None:
    """At 30 fps a gap of up to 0.2 s is six frames, and the job bridges six (as three at 15)."""
    from robotlib.pipeline.stick_figure_step import max_gap_frames

    assert max_gap_frames(15.0) == MAX_GAP_FRAMES and max_gap_frames(30.0) == 2 * MAX_GAP_FRAMES
    frames, _ = _frames(12, set(range(3, 9)))
    assert bridge_gaps(frames, max_gap_frames(30.0))[5].status == "interpolated"
    assert bridge_gaps(frames, max_gap_frames(15.0))[5].status == "missing"


def test_a_gap_with_the_elbow_seen_takes_its_upper_arm_from_the_markers() -> None:
    """A fast motion the interpolation misses: where the wrist alone is hidden, the upper
    arm is the branch of the seen shoulder and elbow nearest the interpolation (the other
    branch, its mirror, is far), and only the forearm is interpolated."""
    from vision.markers import Marker, Markers
    from vision.stick_figure import rq_to_direction, stick_directions

    frames, truth = _frames(12, {5, 6}, n_reg=2)
    truth = truth.copy()
    truth[5:7, 0] += 0.6  # the upper arm swings out and back inside the gap
    seen = Markers(Marker((1.0, 1.0), 5.0), Marker((2.0, 1.0), 5.0), None, ("ok", "ok", "missing"))
    frames = [replace(f, markers=seen) if i in (5, 6) else f for i, f in enumerate(frames)]

    answers = iter([rq_to_direction(truth[k, :2]) for k in (5, 6)])  # frames 5, 6 in turn

    def upper(m: Markers) -> np.ndarray:
        assert m is seen
        d = next(answers)
        return np.array([d * [1, 1, -1], d])  # the far branch first

    plain, used = bridge_gaps(frames), bridge_gaps(frames, upper=upper)
    for t in (5, 6):
        assert used[t].status == "interpolated"
        assert stick_error_deg(plain[t].stick, truth[t])[0] > 10.0
        assert stick_error_deg(used[t].stick, truth[t])[0] < 1e-6
        np.testing.assert_allclose(stick_directions(used[t].stick)[1],
                                   stick_directions(plain[t].stick)[1])
    assert bridge_gaps(frames, upper=lambda m: np.zeros((0, 3)))[5].stick.tolist() == \
        plain[5].stick.tolist()


def test_markers_unseen_counts_each_joint_the_camera_lost() -> None:
    """Which marker was lost, by joint: a bridged frame still counts (its marker was not
    seen), an ambiguous marker counts, and frames without markers (the oracle's, a lost
    frame) count for none."""
    from robotlib.pipeline.records import Perception
    from vision.markers import Marker, Markers

    m = Marker((1.0, 1.0), 5.0)
    no_elbow = Markers(m, None, m, ("ok", "missing", "ok"))
    neither = Markers(m, None, None, ("ok", "ambiguous", "missing"))
    seen = Markers(m, m, m, ("ok", "ok", "ok"))
    nan = np.full(4, np.nan)
    frames = (PerceivedFrame(np.zeros(4), "ok", markers=seen),
              PerceivedFrame(nan, "missing", markers=no_elbow),
              PerceivedFrame(np.zeros(4), "interpolated", markers=no_elbow),
              PerceivedFrame(nan, "missing", markers=neither),
              PerceivedFrame(np.zeros(4), "oracle"),
              PerceivedFrame(nan, "lost"))
    assert Perception(frames).markers_unseen == {"shoulder": 0, "elbow": 3, "wrist": 1}
    assert Perception(()).markers_unseen == {"shoulder": 0, "elbow": 0, "wrist": 0}


def _swing(n: int, hidden: set[int]) -> tuple[list[PerceivedFrame], np.ndarray, dict]:
    """A rigid arm (the elbow bent, so the hand stays at one distance from the shoulder)
    swinging about the shoulder, seen by a camera behind it; in the ``hidden`` frames the elbow
    marker is missing and the arm swings further out, which no interpolation sees. Returns
    the frames, the true sticks and the wrist ray of each hidden frame."""
    from vision.estimate import WristRay
    from vision.markers import Marker, Markers
    from vision.stick_figure import direction_to_rq

    lengths = (0.30, 0.27)
    shoulder, camera = np.array([2.0, -0.2, 0.0]), np.array([0.0, -0.5, 0.1])
    truth, rays, frames = np.zeros((n, 4)), {}, []
    for i in range(n):
        a = np.radians(-60 + 12 * i + 40 * (i in hidden))  # out and back while hidden
        u = np.array([np.cos(a), np.sin(a), -0.3])
        u /= np.linalg.norm(u)
        lo = np.array([np.cos(a + 0.9), np.sin(a + 0.9), -0.1])
        lo /= np.linalg.norm(lo)
        truth[i] = np.concatenate([direction_to_rq(u), direction_to_rq(lo)])
        m = Marker((1.0, 1.0), 5.0)
        if i in hidden:
            hand = shoulder + lengths[0] * u + lengths[1] * lo
            ray = (hand - camera) / np.linalg.norm(hand - camera)
            rays[i] = WristRay(shoulder, camera, ray, lengths)
            markers = Markers(m, None, m, ("ok", "missing", "ok"))
            frames.append(PerceivedFrame(np.full(4, np.nan), "missing", markers=markers))
        else:
            frames.append(PerceivedFrame(truth[i], "ok", markers=Markers(m, m, m, ("ok",) * 3)))
    return frames, truth, rays


def _hand(stick: np.ndarray) -> np.ndarray:
    from vision.stick_figure import stick_directions

    d = stick_directions(stick)
    return 0.30 * d[0] + 0.27 * d[1]


def test_a_gap_with_the_wrist_seen_puts_the_hand_on_its_ray() -> None:
    """The elbow hidden for 4 frames (more than the 3 that are ever guessed), the shoulder
    and the wrist seen: the hand goes on the wrist's ray at the interpolated distance from the
    shoulder (here constant, so exactly where it was), where the interpolated hand misses the
    swing out; the elbow is where the two segments reach the hand."""
    hidden = {5, 6, 7, 8}
    frames, truth, rays = _swing(14, hidden)
    assert [f.status for f in bridge_gaps(frames)][5:9] == ["missing"] * 4  # too long to guess
    out = bridge_gaps(frames, wrist=lambda m: rays[next(k for k in hidden
                                                         if frames[k].markers is m)])
    guessed = bridge_gaps(frames, max_gap=4)  # what plain interpolation would have drawn
    for k in sorted(hidden):
        assert out[k].status == "interpolated"
        assert np.linalg.norm(_hand(out[k].stick) - _hand(truth[k])) < 1e-6
        assert np.linalg.norm(_hand(guessed[k].stick) - _hand(truth[k])) > 0.01
    assert out[4] is frames[4] and out[9] is frames[9]


def test_the_wrist_ray_bridges_only_what_it_measures() -> None:
    """More than twice the guessable gap is never bridged, nor a gap whose rays miss the
    hand's reach (then it would all be guessed); a wrist seen without a ray counts as a guess."""
    from vision.estimate import WristRay

    frames, _, rays = _swing(20, set(range(4, 11)))  # 7 frames
    assert all(f.status == "missing" for f in bridge_gaps(
        frames, wrist=lambda m: next(iter(rays.values())))[4:11])
    frames, _, rays = _swing(14, {5, 6, 7, 8})
    away = next(iter(rays.values()))
    away = WristRay(away.shoulder, away.origin, -away.direction, away.lengths)  # behind the camera
    assert all(f.status == "missing" for f in bridge_gaps(frames, wrist=lambda m: away)[5:9])
    assert all(f.status == "missing" for f in bridge_gaps(frames, wrist=lambda m: None)[5:9])


def test_a_gap_longer_than_the_guessable_is_bridged_where_the_upper_arm_is_measured() -> None:
    """The wrist hidden for four frames (one more than `MAX_GAP_FRAMES` guessed), the shoulder
    and the elbow seen: each frame's upper arm is measured, so none is guessed and the gap is
    bridged; the same gap with the elbow hidden too, or seen but not measurable, stays
    missing, and more than twice the guessable is never bridged."""
    from vision.markers import Marker, Markers
    from vision.stick_figure import rq_to_direction

    hidden = {4, 5, 6, 7}
    frames, truth = _frames(12, hidden)
    m = Marker((1.0, 1.0), 5.0)
    seen = Markers(m, m, None, ("ok", "ok", "missing"))
    frames = [replace(f, markers=seen) if i in hidden else f for i, f in enumerate(frames)]
    order = iter(sorted(hidden) * 2)  # asked once a hidden frame, in order, on each call

    def upper(markers: Markers) -> np.ndarray:
        assert markers is seen
        return rq_to_direction(truth[next(order), :2])[None]

    assert [f.status for f in bridge_gaps(frames)][4:8] == ["missing"] * 4
    out = bridge_gaps(frames, upper=upper)
    for k in sorted(hidden):
        assert out[k].status == "interpolated"
        assert stick_error_deg(out[k].stick, truth[k])[0] < 1e-6  # the measured upper arm
    assert [f.status for f in bridge_gaps(frames, upper=lambda _: np.zeros((0, 3)))][4:8] == \
        ["missing"] * 4
    longer, _ = _frames(14, set(range(3, 10)))  # seven frames: more than twice three
    longer = [replace(f, markers=seen) if 3 <= i < 10 else f for i, f in enumerate(longer)]
    assert all(f.status == "missing" for f in bridge_gaps(
        longer, upper=lambda _: np.array([[1.0, 0.0, 0.0]]))[3:10])

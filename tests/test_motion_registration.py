"""The registration prelude: held stretched pose, smooth great-circle transition, then the
motion unchanged."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.motion import FigureSpec, load_motion, make_figure, slerp, with_registration
from vision.stick_figure import angle_between_deg

UTD = Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap" / "utd_mhad"
CLIP = UTD / "a3_s1_t1.trc"


def test_prelude_holds_then_moves_smoothly_then_plays_the_motion():
    base = make_figure(FigureSpec("circle"))
    m = with_registration(base, hold_frames=10, transition_s=1.0)
    n_move = 15  # 1 s at 15 fps
    assert m.n_frames == base.n_frames + 10 + n_move and m.registration_frames == 10
    np.testing.assert_allclose(np.diff(m.times_s), 1 / 15.0)
    np.testing.assert_array_equal(m.upper[:10], [[0.0, -1.0, 0.0]] * 10)
    np.testing.assert_array_equal(m.lower[:10], [[0.0, -1.0, 0.0]] * 10)
    np.testing.assert_array_equal(m.upper[25:], base.upper)
    np.testing.assert_array_equal(m.wrist_board_m[25:], base.wrist_board_m)
    assert np.all(np.isnan(m.wrist_board_m[:25]))  # the hand is off the board meanwhile
    np.testing.assert_allclose(np.degrees(m.stick()[:10]), 0.0, atol=1e-12)  # r = q = 0
    for seg, first in ((m.upper, base.upper[0]), (m.lower, base.lower[0])):
        total = angle_between_deg([0.0, -1.0, 0.0], first)
        steps = angle_between_deg(seg[10:26], seg[9:25])
        # smoothstep peaks at 1.5 x the mean speed; the steps add up to the whole turn
        assert steps.max() <= 1.5 * total / (n_move + 1) + 1e-9
        assert steps.sum() == pytest.approx(total, abs=1e-6)


@pytest.mark.skipif(not CLIP.is_file(), reason=f"reference clip not found: {CLIP}")
def test_prelude_on_a_recording():
    base = load_motion(CLIP)
    m = with_registration(base, hold_frames=12, transition_s=0.0)
    assert m.n_frames == base.n_frames + 12 and m.wrist_board_m is None
    np.testing.assert_array_equal(m.lower[12:], base.lower)


def test_slerp_endpoints_and_opposite_directions():
    a, b = np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    out = slerp(a, b, np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(out[[0, 2]], [a, b], atol=1e-12)
    np.testing.assert_allclose(out[1], [0.0, -np.sqrt(0.5), np.sqrt(0.5)], atol=1e-12)
    half = slerp(a, -a, np.array([0.5]))[0]  # opposite: turns through forward
    np.testing.assert_allclose(half, [1.0, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"hold_frames": 0}, "hold_frames"),
        ({"hold_frames": 2.5}, "hold_frames"),
        ({"transition_s": -1.0}, "transition_s"),
        ({"pose": (0.0, 0.0, 0.0)}, "pose"),
        ({"pose": (np.nan, 1.0, 0.0)}, "pose"),
    ],
)
def test_bad_registration_arguments(kwargs, message):
    with pytest.raises(BadInput, match=message):
        with_registration(make_figure(FigureSpec("hline")), **kwargs)

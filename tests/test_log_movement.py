"""Finding the movement in a log automatically (`robotlib log crop --auto`)."""

import json
from pathlib import Path

import pytest

from robotlib.cli import main
from robotlib.common.errors import BadInput
from robotlib.log.movement import find_movement
from robotlib.log.synthetic import write_log

LOGS = Path(__file__).resolve().parents[1] / "logs"
UTD = Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap" / "utd_mhad"


def test_the_circle_is_found_and_the_registration_left_out():
    a, b = find_movement(LOGS / "circle.mcap")
    m = json.loads((LOGS / "circle.metrics.json").read_text())["frames"]
    first_figure = m["total"] - m["demonstration"]
    assert 7 <= a <= m["registration"]  # the registration (still) is left out, but for padding
    assert b == m["total"] and a < first_figure  # the whole figure is in


@pytest.mark.skipif(not UTD.is_dir(), reason=f"UTD-MHAD clips not found at {UTD}")
def test_a_recorded_gesture_is_found_apart_from_the_turn_out_of_registration(tmp_path):
    log = tmp_path / "a1.mcap"
    # the body frame rests still between the turn and the swipe (0-1 deg/s); the world frame
    # keeps the performer's sway there (10 deg/s), and the two movements merge
    assert main(["record", "--motion", str(UTD / "a1_s1_t1.trc"), "--noise", "0",
                 "--motion-frame", "body", "--out", str(log)]) == 0
    a, b = find_movement(log)
    # 10 registration frames and a 15-frame turn to the clip's first (resting) pose come first
    assert a >= 25 - 3 and b - a >= 10
    out = tmp_path / "crop.mcap"
    assert main(["log", "crop", str(log), str(out), "--auto"]) == 0
    assert out.stat().st_size < log.stat().st_size


def test_logs_without_figures_are_bad_input(tmp_path):
    path = tmp_path / "frames_only.mcap"
    write_log(path, 5, all_topics=False)
    with pytest.raises(BadInput, match="stick figures"):
        find_movement(path)
    assert main(["log", "crop", str(path), str(tmp_path / "o.mcap"), "--auto"]) == 2
    assert main(["log", "crop", str(path), str(tmp_path / "o.mcap"), "--auto", "--frames",
                 "1:3"]) == 2

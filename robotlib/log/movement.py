"""Finding the movement in a perception log automatically (beyond the thesis, which cropped its
logs by hand, 4.6).

The movement is where the perceived arm moves: per camera frame the stick figure of
``/vision/stick_figure`` gives the two segment directions; the angle each turns since the
previous perceived frame, the larger of the two, median-filtered over 3 frames, is the arm's
speed. Runs of frames faster than ``min_speed_deg_s`` that are less than ``merge_frames``
apart are one movement; the longest movement is returned, padded by ``pad_frames`` on each
side. So a recording's gesture is found apart from the turn out of the registration pose when
the arm rests in between. Registration frames (status ``registering``) and frames without a
figure are not speed samples.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from robotlib.common.errors import BadInput
from robotlib.log import topics
from robotlib.log.reader import LogReader
from vision.stick_figure import angle_between_deg, stick_directions

MIN_SPEED_DEG_S = 8.0  # a resting arm jitters by 1-6 deg/s in perception; drawing is >= 10
PAD_FRAMES = 3
MERGE_FRAMES = 4


def find_movement(path: str | Path, min_speed_deg_s: float = MIN_SPEED_DEG_S,
                  pad_frames: int = PAD_FRAMES, merge_frames: int = MERGE_FRAMES,
                  fps: float | None = None) -> tuple[int, int]:
    """Camera frames (A, B) of the movement, A kept and B not (as ``log crop --frames A:B``)."""
    with LogReader(path) as reader:
        frame_times = reader.info.frame_times_ns
        sticks: dict[int, list[float] | None] = {}
        for m in reader.messages([topics.STICK_FIGURE]):
            seq = int(m.data["frame_seq"])
            ok = m.data["stick_rad"] is not None and m.data["status"] != "registering"
            sticks[seq] = m.data["stick_rad"] if ok else None
    if not frame_times:
        raise BadInput(f"{path} has no camera frames")
    if not sticks:
        raise BadInput(f"{path} has no perceived stick figures (/vision/stick_figure): "
                       "the movement is found from them")
    if fps is None:
        fps = (len(frame_times) - 1) / max((frame_times[-1] - frame_times[0]) / 1e9, 1e-9) \
            if len(frame_times) > 1 else 15.0
    seqs = sorted(k for k, v in sticks.items() if v is not None)
    if len(seqs) < 3:
        raise BadInput(f"{path}: fewer than 3 frames have a stick figure; no movement to find")
    d = stick_directions(np.array([sticks[k] for k in seqs], dtype=float))
    gap = np.diff(seqs).astype(float)
    turn = angle_between_deg(d[1:], d[:-1]).max(axis=1) / gap * fps  # deg/s
    padded = np.concatenate([[turn[0]], turn, [turn[-1]]])
    speed = np.median(np.stack([padded[:-2], padded[1:-1], padded[2:]]), axis=0)
    moving = np.flatnonzero(speed > min_speed_deg_s)
    if moving.size == 0:
        raise BadInput(f"{path}: the arm never moves faster than {min_speed_deg_s:g} deg/s")
    # speed sample k is the turn from frame seqs[k] to seqs[k + 1]
    runs: list[list[int]] = []
    for k in moving:
        start, end = seqs[k], seqs[k + 1]
        if runs and start - runs[-1][1] < merge_frames:
            runs[-1][1] = end
        else:
            runs.append([start, end])
    first, last = max(runs, key=lambda r: r[1] - r[0])
    return max(0, first - pad_frames), min(len(frame_times), last + 1 + pad_frames)

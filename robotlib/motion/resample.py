"""Resampling arm directions to the camera's frame rate, across short gaps.

Directions are interpolated by normalised linear interpolation (nlerp) between the two valid
samples around each new time: for the small angles between neighbouring samples it matches
slerp to second order, and it needs no special case at 0°. Samples that are missing (NaN, or a
degenerate body frame) are skipped; a gap longer than ``max_gap_s`` is not bridged but reported,
and a clip with fewer than ``min_valid_fraction`` valid samples is rejected. Leading and trailing
missing samples are trimmed. The output starts at time 0 at the first valid sample, or
``phase_s`` after it: where a camera's frames fall in the recording is a matter of chance, and
what a fast stroke looks like at 15 fps depends on it (`robotlib.gesture.evaluate` sweeps it).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput

DEFAULT_FPS = 15.0  # the thesis's camera rate (Nao top camera, 320x240 YUV422)
DEFAULT_MAX_GAP_S = 0.25  # longest run of missing samples bridged by interpolation
DEFAULT_MIN_VALID_FRACTION = 0.5  # below this the clip is "mostly missing"


def check_fps(fps: float) -> float:
    fps = float(fps)
    if not (np.isfinite(fps) and 0.0 < fps <= 1000.0):
        raise BadInput(f"the frame rate must be in (0, 1000] frames per second, got {fps}")
    return fps


def _nlerp(t_src: NDArray[np.float64], d_src: NDArray[np.float64],
           t_new: NDArray[np.float64]) -> NDArray[np.float64]:
    i = np.clip(np.searchsorted(t_src, t_new, side="right") - 1, 0, len(t_src) - 2)
    t0, t1 = t_src[i], t_src[i + 1]
    a = np.clip((t_new - t0) / (t1 - t0), 0.0, 1.0)[:, None]
    d = (1.0 - a) * d_src[i] + a * d_src[i + 1]
    n = np.linalg.norm(d, axis=1, keepdims=True)
    nearest = np.where(a < 0.5, d_src[i], d_src[i + 1])
    return np.where(n > 1e-6, d / np.maximum(n, 1e-300), nearest)


def resample_directions(
    times_s: NDArray[np.float64],
    upper: NDArray[np.float64],
    lower: NDArray[np.float64],
    fps: float = DEFAULT_FPS,
    *,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    min_valid_fraction: float = DEFAULT_MIN_VALID_FRACTION,
    source: str = "recording",
    phase_s: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """Resample unit directions (N, 3) sampled at ``times_s`` (N,) to ``fps``, the first new
    frame ``phase_s`` (0 <= phase_s < 1 / fps) after the first valid sample.

    Returns
    -------
    times_s, upper, lower : (K,), (K, 3), (K, 3); times start at 0 and step 1/fps.
    gap_filled : (K,) True where a new frame was interpolated across missing samples, so that
        bridged gaps are reported, not hidden.

    Raises
    ------
    BadInput
        Mostly missing clips, gaps longer than ``max_gap_s``, fewer than two valid samples; a
        phase outside [0, 1 / fps), or one later than the last valid sample.
    """
    fps = check_fps(fps)
    phase_s = float(phase_s)
    if not (np.isfinite(phase_s) and 0.0 <= phase_s < 1.0 / fps):
        raise BadInput(f"{source}: the sampling phase must be in [0, {1.0 / fps:.4g}) s (less "
                       f"than one frame at {fps:g} fps), got {phase_s}")
    t = np.asarray(times_s, dtype=float)
    u = np.asarray(upper, dtype=float)
    lo = np.asarray(lower, dtype=float)
    if t.ndim != 1 or u.shape != (t.size, 3) or lo.shape != (t.size, 3):
        raise BadInput(f"{source}: times (N,) and directions (N, 3) expected")
    valid = np.all(np.isfinite(u), axis=1) & np.all(np.isfinite(lo), axis=1)
    n_valid = int(valid.sum())
    if t.size == 0 or n_valid < 2 or n_valid < min_valid_fraction * t.size:
        raise BadInput(
            f"{source}: mostly missing: {n_valid} of {t.size} samples have all five role points "
            f"(at least {min_valid_fraction:.0%} and 2 are needed)"
        )
    tv, uv, lv = t[valid], u[valid], lo[valid]
    src_index = np.flatnonzero(valid)
    steps = np.diff(tv)
    worst = int(np.argmax(steps))
    if steps[worst] > max_gap_s + 1e-9:
        raise BadInput(
            f"{source}: a gap of {steps[worst]:.3f} s without valid samples, from "
            f"{tv[worst]:.3f} s to {tv[worst + 1]:.3f} s, is longer than the {max_gap_s} s limit"
        )
    # 1e-3 frame of slack: files round their time stamps (TRC: 0.03333 s at 30 Hz)
    n_out = int(np.floor((tv[-1] - tv[0] - phase_s) * fps + 1e-3)) + 1
    if n_out < 1:
        raise BadInput(f"{source}: its {tv[-1] - tv[0]:.4g} s of valid samples end before the "
                       f"first frame, {phase_s:.4g} s in")
    t_new = tv[0] + phase_s + np.arange(n_out) / fps
    i = np.clip(np.searchsorted(tv, t_new, side="right") - 1, 0, len(tv) - 2)
    slack_s = 1e-3 / fps  # the same slack for rounded time stamps
    on_sample = (np.abs(t_new - tv[i]) < slack_s) | (np.abs(t_new - tv[i + 1]) < slack_s)
    gap_filled = (src_index[i + 1] - src_index[i] > 1) & ~on_sample
    return t_new - t_new[0], _nlerp(tv, uv, t_new), _nlerp(tv, lv, t_new), gap_filled

"""The robot's ink on its board as an image: what a photograph of the board shows (the thesis's
results are such photographs: "the difference in the figures are mostly the intensity of the
ink", §4.7). The darkness of each stroke follows the pen's force. Used for the board's texture
in the simulated world and for the drawing's picture.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from robotlib.backends.world import PenTrace

PAPER_RGB = (250, 250, 246)
INK_RGB = (20, 30, 110)  # a blue-black ballpoint
KEEP_OUT_RGB = (170, 170, 160)  # a board's keep-out region: covered, or inked before
LINE_WIDTH_M = 0.0015  # a ballpoint's line, metres


def ink_image(trace: PenTrace, px_per_m: float, force_full_n: float,
              threshold_n: float) -> NDArray[np.uint8]:
    """The board (H, W, 3) RGB, row 0 at its top edge, column 0 at its left (as the drawer sees
    it), its keep-out regions grey, with every pen-down segment drawn; its darkness rises from
    30% at the inking threshold to full at ``force_full_n``."""
    w_m, h_m = trace.board.size_m
    w, h = max(2, int(round(w_m * px_per_m))), max(2, int(round(h_m * px_per_m)))
    paper = np.empty((h, w, 3), dtype=float)
    paper[:] = PAPER_RGB
    for u0, v0, u1, v1 in trace.board.keep_out_m:
        c0, c1 = (int(round((u + w_m / 2) * px_per_m)) for u in (u0, u1))
        r0, r1 = (int(round((h_m / 2 - v) * px_per_m)) for v in (v1, v0))
        paper[max(r0, 0):max(r1, 0), max(c0, 0):max(c1, 0)] = KEEP_OUT_RGB
    ink = np.array(INK_RGB, dtype=float)
    darkness = np.zeros((h, w), dtype=np.float32)
    thick = max(1, int(round(LINE_WIDTH_M * px_per_m)))
    for run in trace.strokes():
        uv = trace.uv_m[run]
        px = np.stack([(uv[:, 0] + w_m / 2) * px_per_m, (h_m / 2 - uv[:, 1]) * px_per_m], 1)
        share = np.clip((trace.force_n[run] - threshold_n) / max(force_full_n - threshold_n,
                                                                   1e-9), 0.0, 1.0)
        level = 0.3 + 0.7 * share
        if len(run) == 1:
            cv2.circle(darkness, (int(px[0, 0]), int(px[0, 1])), thick, float(level[0]), -1)
            continue
        for k in range(len(run) - 1):
            a = (int(round(px[k, 0])), int(round(px[k, 1])))
            b = (int(round(px[k + 1, 0])), int(round(px[k + 1, 1])))
            cv2.line(darkness, a, b, float(level[k]), thick, cv2.LINE_AA)
    d = darkness[..., None].astype(float)
    return np.clip(paper * (1 - d) + ink * d, 0, 255).astype(np.uint8)

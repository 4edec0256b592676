"""Colour-table lookups on YUYV frames, compiled: one table read per pixel, no temporaries.

The table index of a pixel is ``(Y >> s) << 2b | (U >> s) << b | (V >> s)`` with ``b`` bits per
channel and ``s = 8 - b`` (`vision.colour_table`); the two pixels of a YUYV pair share U and V.
NumPy needs a dozen full-size temporaries for that and cannot stop at a window or skip rows;
these loops, compiled by numba and cached (`vision.numba_cache`), read each byte once:
`classify_full` (a whole frame; `classify_full_boxes` with each class's bounding box),
`find_in_windows` (the components of one class in tracking windows, and the guard's row scan
of `vision.tracking`) and `component_sizes` (flood fills, counted only up to the size that
matters). Frames are the (H, W, 2) uint8 arrays of `vision.frame.YUV422Frame`.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from vision.numba_cache import CACHE


@njit(cache=CACHE, nogil=True, inline="always")
def _shifts(bits):  # pragma: no cover (compiled)
    """The shift ``s = 8 - bits``, ``bits``, ``2 bits`` and the ``bits``-bit mask, as uint32.

    Inlined into each kernel by numba (``inline="always"``): no call at run time.
    """
    return (np.uint32(8 - bits), np.uint32(bits), np.uint32(2 * bits),
            np.uint32((1 << bits) - 1))


@njit(cache=CACHE, nogil=True)
def _classify_full(words, lut, bits, out):  # pragma: no cover (compiled)
    s, b, b2, m = _shifts(bits)
    h, n = words.shape
    for y in range(h):
        wr = words[y]
        orow = out[y]
        for i in range(n):
            w = wr[i]  # Y0 | U << 8 | Y1 << 16 | V << 24
            chroma = (((w >> (np.uint32(8) + s)) & m) << b) | (w >> (np.uint32(24) + s))
            orow[2 * i] = lut[(((w >> s) & m) << b2) | chroma]
            orow[2 * i + 1] = lut[(((w >> (np.uint32(16) + s)) & m) << b2) | chroma]


@njit(cache=CACHE, nogil=True)
def _classify_full_boxes(words, lut, bits, out, boxes):  # pragma: no cover (compiled)
    _classify_full(words, lut, bits, out)
    h, w = out.shape
    for c in range(boxes.shape[0]):
        boxes[c, 0] = w
        boxes[c, 1] = h
        boxes[c, 2] = -1
        boxes[c, 3] = -1
    n_cls = boxes.shape[0]
    for y in range(h):
        orow = out[y]
        for x in range(w):
            c = orow[x]
            if c < n_cls:
                if x < boxes[c, 0]:
                    boxes[c, 0] = x
                if x > boxes[c, 2]:
                    boxes[c, 2] = x
                if y < boxes[c, 1]:
                    boxes[c, 1] = y
                boxes[c, 3] = y


def classify_full_boxes(data: NDArray[np.uint8], lut: NDArray[np.uint8], bits: int,
                        n_classes: int) -> tuple[NDArray[np.uint8], NDArray[np.int64]]:
    """`classify_full`, and each class's bounding box ``u0, v0, w, h`` of its pixels in the
    class image ((n_classes, 4); ``0, 0, 0, 0`` for a class with no pixel), what
    ``cv2.boundingRect`` of its mask gives."""
    out = np.empty(data.shape[:2], dtype=np.uint8)
    ext = np.empty((n_classes, 4), dtype=np.int64)
    _classify_full_boxes(frame_words(data), lut, bits, out, ext)
    boxes = np.zeros((n_classes, 4), dtype=np.int64)
    seen = ext[:, 2] >= 0
    boxes[seen, 0] = ext[seen, 0]
    boxes[seen, 1] = ext[seen, 1]
    boxes[seen, 2] = ext[seen, 2] - ext[seen, 0] + 1
    boxes[seen, 3] = ext[seen, 3] - ext[seen, 1] + 1
    return out, boxes


def frame_words(data: NDArray[np.uint8]) -> NDArray[np.uint32]:
    """(H, W, 2) YUYV frame data -> (H, W / 2) little-endian words, one per pixel pair (a view)."""
    h = data.shape[0]
    return data.reshape(h, -1).view("<u4")


def classify_full(data: NDArray[np.uint8], lut: NDArray[np.uint8], bits: int,
                  out: NDArray[np.uint8] | None = None) -> NDArray[np.uint8]:
    """(H, W, 2) YUYV frame data -> (H, W) class image through the flat table ``lut``."""
    if out is None:
        out = np.empty(data.shape[:2], dtype=np.uint8)
    _classify_full(frame_words(data), lut, bits, out)
    return out


@njit(cache=CACHE, nogil=True)
def _root(parent, a):  # pragma: no cover (compiled)
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=CACHE, nogil=True)
def _label_window(words, lut, bits, x0, y0, x1, y1, code, touch_x0, touch_y0, touch_x1,
                  touch_y1, k0, comps, n_comps):  # pragma: no cover (compiled)
    """8-connected components of the classes ``c`` with ``code[c] > 0`` in one window, each
    class on its own, appended to comps from n_comps on with ``k0 + code[c] - 1`` in their
    first column.

    Run-based: each row is classified, cut into runs of one class, and each run joins the runs
    of the same class in the row above that touch it (8-connected: overlapping or diagonal);
    union-find on the run labels; areas, boxes and moments summed per run in closed form
    (exact integers). A row without any of the classes is not scanned for runs.
    """
    s, b, b2, m = _shifts(bits)
    ww = x1 - x0
    wh = y1 - y0
    max_runs = wh * (ww // 2 + 1) if code.max() <= 1 else wh * ww  # one class: gaps between
    run_y = np.empty(max_runs, dtype=np.int64)
    run_a = np.empty(max_runs, dtype=np.int64)
    run_b = np.empty(max_runs, dtype=np.int64)
    run_lab = np.empty(max_runs, dtype=np.int64)
    run_c = np.empty(max_runs, dtype=np.uint8)
    parent = np.empty(max_runs + 1, dtype=np.int64)
    row = np.empty(ww + 1, dtype=np.uint8)
    row[ww] = 0  # a sentinel: every run ends inside the row buffer
    n_runs = 0
    n_lab = 0
    prev0 = 0
    prev1 = 0
    i0 = x0 >> 1
    for y in range(wh):
        wr = words[y0 + y]
        seen = np.uint8(0)
        for i in range(ww >> 1):
            w = wr[i0 + i]
            chroma = (((w >> (np.uint32(8) + s)) & m) << b) | (w >> (np.uint32(24) + s))
            c0 = code[lut[(((w >> s) & m) << b2) | chroma]]
            c1 = code[lut[(((w >> (np.uint32(16) + s)) & m) << b2) | chroma]]
            row[2 * i] = c0
            row[2 * i + 1] = c1
            seen |= c0 | c1
        cur0 = n_runs
        x = 0 if seen else ww
        while x < ww:
            v = row[x]
            if not v:
                x += 1
                continue
            a = x
            while row[x] == v:
                x += 1
            e = x - 1
            lbl = 0
            for j in range(prev0, prev1):  # the runs of the row above touching [a - 1, e + 1]
                if run_c[j] == v and run_b[j] >= a - 1 and run_a[j] <= e + 1:
                    r = _root(parent, run_lab[j])
                    if lbl == 0:
                        lbl = r
                    elif r < lbl:  # the smaller (earlier) root wins
                        parent[lbl] = r
                        lbl = r
                    elif r > lbl:
                        parent[r] = lbl
            if lbl == 0:
                n_lab += 1
                parent[n_lab] = n_lab
                lbl = n_lab
            run_y[n_runs] = y
            run_a[n_runs] = a
            run_b[n_runs] = e
            run_lab[n_runs] = lbl
            run_c[n_runs] = v
            n_runs += 1
        prev0 = cur0
        prev1 = n_runs
    if n_runs == 0:
        return n_comps
    # components in the order of their first pixel (runs are in raster order); sums per run
    ident = np.zeros(n_lab + 1, dtype=np.int64)
    first = n_comps
    for j in range(n_runs):
        r = _root(parent, run_lab[j])
        q = ident[r]
        y = run_y[j]
        a = run_a[j]
        e = run_b[j]
        if q == 0:
            if n_comps >= comps.shape[0]:
                return -1
            n_comps += 1
            q = n_comps
            ident[r] = q
            out = comps[q - 1]
            out[0] = k0 + run_c[j] - 1
            out[1] = 0
            out[2] = a
            out[3] = y
            out[4] = e
            out[5] = y
            for col in range(6, 11):
                out[col] = 0
        out = comps[q - 1]
        cnt = e - a + 1
        sx = (a + e) * cnt // 2
        out[1] += cnt
        if a < out[2]:
            out[2] = a
        if e > out[4]:
            out[4] = e
        out[5] = y
        out[6] += sx
        out[7] += y * cnt
        out[8] += (e * (e + 1) * (2 * e + 1) - (a - 1) * a * (2 * a - 1)) // 6
        out[9] += y * sx
        out[10] += y * y * cnt
    # to frame pixels: bbox (u0, v0, w, h); moments about the bbox's corner, as cv2.moments
    # gives them for the component's bbox crop (exact integers)
    for j in range(first, n_comps):
        out = comps[j]
        n = out[1]
        bx, by = out[2], out[3]
        bw, bh = out[4] - bx + 1, out[5] - by + 1
        sx, sy = out[6], out[7]
        out[8] = out[8] - 2 * bx * sx + n * bx * bx
        out[9] = out[9] - bx * sy - by * sx + n * bx * by
        out[10] = out[10] - 2 * by * sy + n * by * by
        out[6] = sx - n * bx
        out[7] = sy - n * by
        out[11] = ((touch_x0 and bx == 0) or (touch_y0 and by == 0)
                   or (touch_x1 and bx + bw == ww) or (touch_y1 and by + bh == wh))
        out[2] = bx + x0
        out[3] = by + y0
        out[4] = bw
        out[5] = bh
    return n_comps


@njit(cache=CACHE, nogil=True)
def _find_in_windows(words, lut, bits, windows, classes, scan_step, scan_row0, chroma_any,
                     hits, comps):  # pragma: no cover (compiled)
    s, b, b2, m = _shifts(bits)
    h, n = words.shape
    width = 2 * n
    n_win = windows.shape[0]
    # 1. the components of each window's class in the window
    n_comps = 0
    code = np.zeros(256, dtype=np.uint8)
    for k in range(n_win):
        x0, y0, x1, y1 = windows[k, 0], windows[k, 1], windows[k, 2], windows[k, 3]
        code[classes[k]] = 1
        n_comps = _label_window(words, lut, bits, x0, y0, x1, y1, code, x0 > 0, y0 > 0,
                                x1 < width, y1 < h, k, comps, n_comps)
        code[classes[k]] = 0
        if n_comps < 0:
            return -1, 0
    # 2. the guard: on every scan_step-th row, the pixels of a window's class outside it
    n_hits = 0
    if scan_step <= 0:
        return n_comps, n_hits
    for y in range(scan_row0, h, scan_step):
        wr = words[y]
        seen = False
        for i in range(n):  # first the chroma alone: most rows hold no marker colour at all
            w = wr[i]
            seen |= chroma_any[(((w >> (np.uint32(8) + s)) & m) << b) | (w >> (np.uint32(24) + s))]
        if not seen:
            continue
        for i in range(n):
            w = wr[i]
            chroma = (((w >> (np.uint32(8) + s)) & m) << b) | (w >> (np.uint32(24) + s))
            if not chroma_any[chroma]:
                continue
            for half in range(2):
                x = 2 * i + half
                cls = lut[(((w >> (s + np.uint32(16 * half))) & m) << b2) | chroma]
                for k in range(n_win):
                    if cls == classes[k] and not (windows[k, 0] <= x < windows[k, 2]
                                                  and windows[k, 1] <= y < windows[k, 3]):
                        if n_hits < hits.shape[0]:
                            hits[n_hits, 0] = x
                            hits[n_hits, 1] = y
                            hits[n_hits, 2] = k
                        n_hits += 1
    return n_comps, n_hits


@njit(cache=CACHE, nogil=True)
def _label_frame(words, lut, bits, classes, comps):  # pragma: no cover (compiled)
    code = np.zeros(256, dtype=np.uint8)
    for k in range(classes.shape[0]):
        code[classes[k]] = k + 1
    h, n = words.shape
    return _label_window(words, lut, bits, 0, 0, 2 * n, h, code, False, False, False, False, 0,
                         comps, 0)


def label_frame(data: NDArray[np.uint8], lut: NDArray[np.uint8], bits: int,
                classes: NDArray[np.uint8], comps: NDArray[np.int64]) -> int:
    """The 8-connected components of each of ``classes`` (distinct) over the whole frame, in
    one pass: each pixel is looked up once. ``comps`` (N, 12) int64 is filled as by
    `find_in_windows`, with the index into ``classes`` as the component's window; returns how
    many there are, or -1 if there were more than N."""
    return int(_label_frame(frame_words(data), lut, bits, classes, comps))


def chroma_any(lut: NDArray[np.uint8], bits: int, classes: NDArray[np.uint8]) -> NDArray[np.bool_]:
    """Per quantised (U, V): whether any Y gives one of ``classes`` (the guard's pre-filter)."""
    n = 1 << bits
    cube = lut.reshape(n, n * n)
    return np.asarray(np.isin(cube, classes).any(axis=0), dtype=bool)


@njit(cache=CACHE, nogil=True)
def _flood(words, lut, bits, hits, n_hits, classes, limits, stamp, mark, sizes
           ):  # pragma: no cover (compiled)
    s, b, b2, m = _shifts(bits)
    h, n = words.shape
    width = 2 * n
    for q in range(n_hits):
        x, y, k = hits[q, 0], hits[q, 1], hits[q, 2]
        if stamp[y, x] == mark:  # in a component already counted
            sizes[q] = 0
            continue
        c = classes[k]
        limit = limits[k]
        stack = np.empty((8 * limit + 16, 2), dtype=np.int64)
        stack[0, 0] = x
        stack[0, 1] = y
        stamp[y, x] = mark
        top = 1
        count = 1
        while top > 0 and count < limit:
            top -= 1
            px, py = stack[top, 0], stack[top, 1]
            for ny in range(max(py - 1, 0), min(py + 2, h)):
                wr = words[ny]
                for nx in range(max(px - 1, 0), min(px + 2, width)):
                    if stamp[ny, nx] == mark:
                        continue
                    w = wr[nx >> 1]
                    chroma = (((w >> (np.uint32(8) + s)) & m) << b) | (w >> (np.uint32(24) + s))
                    y_sh = s + np.uint32(16 * (nx & 1))
                    if lut[(((w >> y_sh) & m) << b2) | chroma] != c:
                        continue
                    stamp[ny, nx] = mark
                    count += 1
                    stack[top, 0] = nx
                    stack[top, 1] = ny
                    top += 1
        sizes[q] = count


def component_sizes(data: NDArray[np.uint8], lut: NDArray[np.uint8], bits: int,
                    hits: NDArray[np.int64], classes: NDArray[np.uint8],
                    limits: NDArray[np.int64], stamp: NDArray[np.int64], mark: int
                    ) -> NDArray[np.int64]:
    """The size of the 8-connected component of class ``classes[k]`` around each hit
    ``(x, y, k)``, counted up to ``limits[k]`` (a size of ``limits[k]`` means at least that); 0
    for a hit in a component already counted.

    ``stamp`` is an (H, W) int64 scratch array holding no ``mark`` yet: the pixels visited get
    ``mark`` (pass a new mark each call and the array never needs clearing).
    """
    sizes = np.zeros(len(hits), dtype=np.int64)
    _flood(frame_words(data), lut, bits, hits, len(hits), classes, limits, stamp, mark, sizes)
    return sizes


#: Columns of `find_in_windows`'s components.
COMP_WINDOW, COMP_AREA, COMP_U0, COMP_V0, COMP_W, COMP_H = range(6)
COMP_M10, COMP_M01, COMP_M20, COMP_M11, COMP_M02, COMP_TOUCHES = range(6, 12)


def find_in_windows(data: NDArray[np.uint8], lut: NDArray[np.uint8], bits: int,
                    windows: NDArray[np.int64], classes: NDArray[np.uint8], scan_step: int,
                    scan_row0: int, any_chroma: NDArray[np.bool_], hits: NDArray[np.int64],
                    comps: NDArray[np.int64]) -> tuple[int, int]:
    """The components of one class in each of a few windows, and the guard's scan.

    Returns ``(n_comps, n_hits)``: ``comps[:n_comps]`` are the components (``n_comps`` is -1
    if there were more than ``len(comps)``), ``n_hits`` the guard hits (of which the first
    ``len(hits)`` are in ``hits``).

    Parameters
    ----------
    data : (H, W, 2) uint8, the YUYV frame.
    lut, bits : the colour table's flat lookup table and bits per channel.
    windows : (K, 4) int64, each window's ``x0, y0, x1, y1`` in pixels (x1, y1 exclusive),
        inside the frame, x0 and x1 even (whole pixel pairs).
    classes : (K,) uint8, the class looked for in each window.
    scan_step, scan_row0 : the guard scans rows ``scan_row0, scan_row0 + scan_step, ...``
        (none if ``scan_step <= 0``).
    any_chroma : `chroma_any` of the table and ``classes``.
    hits : (M, 3) int64, filled with the first M guard hits as ``(x, y, k)``: a pixel of class
        ``classes[k]`` on a scanned row outside window k.
    comps : (N, 12) int64, filled per component (8-connected, in each window in the order of
        its first pixel) with the columns ``COMP_*``: its window, area, bounding box
        ``u0, v0, w, h`` in frame pixels, raw moments m10, m01, m20, m11, m02 about the
        bounding box's top-left pixel (exact integers, as ``cv2.moments`` of the box's crop),
        and whether it touches an edge of its window that is not the frame's.
    """
    n_comps, n_hits = _find_in_windows(frame_words(data), lut, bits, windows, classes,
                                       scan_step, scan_row0, any_chroma, hits, comps)
    return int(n_comps), int(n_hits)

"""Demonstrations of several figures: the program grammar, the scripted program's motion, and
recordings composed one after another.

A program is figures in order, each ``KIND[*N][:key=value,...]`` (`parse_figure_spec`'s
options), joined by commas: ``circle,line-left``, ``circle*3``, ``triangle,cross,wave``. Its
figures are drawn side by side in a row on the demonstrator's board, in reading order
(`row_layout`), the arm resting between them unless told not to (`make_program`).
`compose_motions` joins recordings, each from rest to rest, as a person would do them.

    program = parse_program("circle*3"); motion = make_program(program, fps=15.0)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.motion.figures import (
    FIGURES,
    PEN_UP_M,
    ArmGeometry,
    Board,
    FigureSpec,
    eased_fractions,
    figure_truth,
    make_figure,
    parse_figure_spec,
    rest_frames,
    two_segment_ik,
)
from robotlib.motion.records import ArmMotion
from robotlib.motion.registration import slerp

#: The longest program: a demonstration of a minute or two (the motion files' 120 s bound)
#: holds about a dozen figures from rest (each about 7 s with its rise and fall).
MAX_FIGURES = 12
MAX_REPEAT = MAX_FIGURES
# The row the figures of a program are drawn in on the demonstrator's board (`Board`: u to
# the right of the board origin, 0.25 m right of the shoulder, 0.40 m ahead). The single
# figure's 0.20 m circle at u = 0 is where the arm's margins were checked; a row of figures is
# as wide as ROW_WIDTH_M, centred ROW_CENTRE_U_M left of it, so that its right end (u = 0.12
# m, 0.37 m right of the shoulder) stays 2.5 cm inside the arm's 0.57 m reach and its left
# end right of the shoulder (seen from behind, the hand does not pass behind the torso).
ROW_WIDTH_M = 0.34
ROW_CENTRE_U_M = -0.05
ROW_GAP_FRACTION = 0.3  # free space between two figures of the row, of a figure's size


@dataclass(frozen=True)
class FigureProgram:
    """Scripted figures in the order drawn (``specs``, repetitions written out), and whether
    the arm rests (hangs) between two of them."""

    specs: tuple[FigureSpec, ...]
    rest_between: bool = True

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(s.kind for s in self.specs)

    def truth(self) -> tuple[tuple[str, str | None, int | None], ...]:
        """What each figure should be read as (`figure_truth`), in order."""
        return tuple(figure_truth(s) for s in self.specs)


def parse_program(text: str, *, seed: int = 0, from_rest: bool = False,
                  rest_between: bool = True) -> FigureProgram:
    """Parse a program (see the module doc); a single figure is `parse_figure_spec`'s.

    An item that holds ``=`` and no figure name continues the options of the figure before it
    (``circle:size=0.15,u=0.02,line-left``). A program of several figures is laid out in a row
    (`row_layout`): their size and centre are the layout's, not options.

    >>> [s.kind for s in parse_program("circle*2,line-left").specs]
    ['circle', 'circle', 'line-left']
    """
    if not isinstance(text, str) or not text.strip():
        raise BadInput("a figure program is KIND[*N][:key=value,...] joined by commas, got "
                       f"{text!r}")
    terms: list[list[str]] = []
    for item in (i.strip() for i in text.split(",")):
        if not item:
            raise BadInput(f"figure program {text!r}: an empty item between commas")
        if "=" in item and ":" not in item and terms:
            terms[-1].append(item)
        else:
            terms.append([item])
    specs: list[FigureSpec] = []
    for head, *more in terms:
        name, _, first = head.partition(":")
        kind, star, count = name.strip().partition("*")
        if kind not in FIGURES:
            raise BadInput(f"figure program {text!r}: unknown figure {kind!r}; figures are "
                           f"{', '.join(FIGURES)}")
        if star and not (count.isdigit() and 1 <= int(count) <= MAX_REPEAT):
            raise BadInput(f"figure program {text!r}: {name.strip()!r} repeats a figure "
                           f"1..{MAX_REPEAT} times (KIND*N)")
        options = [o for o in (first.strip(), *more) if o]
        spec = parse_figure_spec(kind + (":" + ",".join(options) if options else ""))
        seeded = any(o.partition("=")[0].strip() == "seed" for o in options)
        spec = replace(spec, seed=spec.seed if seeded else seed,
                       from_rest=spec.from_rest or from_rest)
        specs.extend([spec] * (int(count) if star else 1))
    if len(specs) > MAX_FIGURES:
        raise BadInput(f"figure program {text!r} has {len(specs)} figures, at most "
                       f"{MAX_FIGURES}")
    if len(specs) > 1:
        laid = row_layout(len(specs))
        default = FigureSpec(specs[0].kind)
        for s in specs:
            if s.size_m != default.size_m or s.centre_m != default.centre_m:
                raise BadInput(f"figure program {text!r}: a program's figures are laid out in "
                               "a row; size, u and v are for a single figure")
        specs = [replace(s, size_m=size, centre_m=centre)
                 for s, (centre, size) in zip(specs, laid, strict=True)]
    return FigureProgram(tuple(specs), rest_between)


def row_layout(n: int) -> list[tuple[tuple[float, float], float]]:
    """(centre (u, v), size) of each of ``n`` figures in a row on the demonstrator's board, in
    reading order (left to right), each as large as the row allows up to the single figure's
    size (see `ROW_WIDTH_M`). A person draws the next figure beside the last one, and a figure
    drawn again beside itself (three circles side by side); apart, the figures are told apart
    on the robot's ink as well as in time."""
    size = min(FigureSpec("circle").size_m, ROW_WIDTH_M / (n + ROW_GAP_FRACTION * (n - 1)))
    pitch = size * (1 + ROW_GAP_FRACTION)
    return [((ROW_CENTRE_U_M + (k - (n - 1) / 2) * pitch, 0.0), size) for k in range(n)]


def make_program(program: FigureProgram, fps: float) -> ArmMotion:
    """The arm motion that draws the program's figures in order.

    Each figure is made from rest (`make_figure`); between two of them the arm falls to hang,
    rests, and rises to the next (``rest_between``), or moves from one figure's last point to
    the next one's first in a rise's time, the pen lifted off the board as between a cross's
    strokes (`lifted_move`). The first figure's rise and the last one's fall are kept only
    when its specs are from rest. A single figure is `make_figure`'s.
    """
    specs = program.specs
    if len(specs) == 1:
        return make_figure(specs[0], fps)
    hold, move = rest_frames(fps)
    parts = [make_figure(replace(s, from_rest=True), fps) for s in specs]
    ups: list[NDArray[np.float64]] = []
    lows: list[NDArray[np.float64]] = []
    wrists: list[NDArray[np.float64]] = []
    ends = hold + move  # a figure from rest: this many frames before and after its drawing
    for k, m in enumerate(parts):
        wrist = np.asarray(m.wrist_board_m)
        lo = 0 if (k == 0 and specs[0].from_rest) or (k > 0 and program.rest_between) else ends
        hi = len(m.upper) if (k == len(parts) - 1 and specs[-1].from_rest) or (
            k < len(parts) - 1 and program.rest_between) else len(m.upper) - ends
        if k > 0 and not program.rest_between:  # from the last figure to this one
            up, low = lifted_move(wrists[-1][-1], wrist[lo], move)
            ups.append(up)
            lows.append(low)
            wrists.append(np.full((move, 2), np.nan))
        ups.append(m.upper[lo:hi])
        lows.append(m.lower[lo:hi])
        wrists.append(wrist[lo:hi])
    upper, lower = np.concatenate(ups), np.concatenate(lows)
    source = "program:" + ",".join(specs_text(specs))
    return ArmMotion(np.arange(len(upper)) / fps, upper, lower, source, fps,
                     wrist_board_m=np.concatenate(wrists))


def lifted_move(start_uv: NDArray[np.float64], end_uv: NDArray[np.float64], frames: int
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(upper, lower) segment directions over ``frames`` frames of the wrist's move from one
    board point to another, eased (`eased_fractions`), the pen `PEN_UP_M` off the board halfway
    (a sine's arch): the hand never passes through the board as turning the segments
    straight from pose to pose would (the wrist swings on a sphere about the shoulder). The
    board and the arm are the program's (`make_figure`'s defaults)."""
    s = eased_fractions(frames)
    a, b = Board().to_body(np.stack([start_uv, end_uv]))
    path = a + s[:, None] * (b - a)
    path[:, 0] -= PEN_UP_M * np.sin(np.pi * s)  # the board's normal is the body's x
    return two_segment_ik(path, ArmGeometry())


def specs_text(specs: Sequence[FigureSpec]) -> list[str]:
    """The figures' kinds, repetitions written ``KIND*N``."""
    out: list[str] = []
    counts: list[int] = []
    for s in specs:
        if out and out[-1] == s.kind:
            counts[-1] += 1
        else:
            out.append(s.kind)
            counts.append(1)
    return [k if c == 1 else f"{k}*{c}" for k, c in zip(out, counts, strict=True)]


def compose_motions(motions: Sequence[ArmMotion], fps: float) -> ArmMotion:
    """Recordings one after another, as a person would do them: each starts and ends at rest,
    and between two the arm holds the last one's last pose, then turns to the next one's first
    (each a rest pose, so the turn is short) over a rest's hold (`rest_frames`)."""
    if not motions:
        raise BadInput("no recordings to compose")
    if len(motions) == 1:
        return motions[0]
    hold, _ = rest_frames(fps)
    ups: list[NDArray[np.float64]] = []
    lows: list[NDArray[np.float64]] = []
    gaps: list[NDArray[np.bool_]] = []
    for m in motions:
        if ups:
            s = eased_fractions(hold)
            last_u, last_l = ups[-1][-1], lows[-1][-1]
            ups += [np.repeat(last_u[None], hold, axis=0), slerp(last_u, m.upper[0], s)]
            lows += [np.repeat(last_l[None], hold, axis=0), slerp(last_l, m.lower[0], s)]
            gaps.append(np.zeros(2 * hold, dtype=bool))
        ups.append(np.asarray(m.upper))
        lows.append(np.asarray(m.lower))
        gaps.append(np.zeros(m.n_frames, dtype=bool) if m.gap_filled is None
                    else np.asarray(m.gap_filled))
    upper, lower = np.concatenate(ups), np.concatenate(lows)
    return ArmMotion(np.arange(len(upper)) / fps, upper, lower,
                     " + ".join(m.source for m in motions), fps,
                     gap_filled=np.concatenate(gaps))

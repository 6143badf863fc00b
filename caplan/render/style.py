"""Colours, shared by the figure and the animation so both show a cell the same way.

Routes use the Okabe-Ito palette (distinguishable with every common colour-vision deficiency);
the occupancy time is viridis (perceptually even, readable in greyscale), cut into at most
``MAX_LEVELS`` bands so that a cell's colour is a function of its time a test can recompute.

An ensemble's P(occupied at t) is a ramp of purples (pale for a few members, dark for most,
a full colour for all of them), clear of both viridis and the margin colours drawn over it. A
trajectory coloured by its margin uses a diverging ramp in a few fixed bins: red where it was
hit, warm where the fire was close, cool where it was far or never came.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from caplan.field import NEVER

__all__ = [
    "AGENT_COLOURS",
    "CERTAIN",
    "FREE",
    "GOAL",
    "INK",
    "LATER",
    "MARGIN_BINS",
    "MAX_LEVELS",
    "MAX_PROBABILITY_LEVELS",
    "OKABE_ITO",
    "RGB",
    "SURPRISE",
    "WALL",
    "agent_colour",
    "band_of",
    "field_levels",
    "field_palette",
    "field_rgb",
    "hex_rgb",
    "margin_bin",
    "margin_bins",
    "margin_palette",
    "probability_band",
    "probability_levels",
    "probability_palette",
    "probability_rgb",
    "route_colour",
]

RGB = tuple[int, int, int]
IntArray = npt.NDArray[np.int64]
BoolGrid = npt.NDArray[np.bool_]

OKABE_ITO = {
    "orange": "#E69F00",
    "sky_blue": "#56B4E9",
    "bluish_green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish_purple": "#CC79A7",
}

_PLANNER_COLOURS = {
    "adaptive": OKABE_ITO["vermillion"],
    "exact_time": OKABE_ITO["blue"],
    "exact_length": OKABE_ITO["reddish_purple"],
}
_SPARE = [OKABE_ITO["orange"], OKABE_ITO["sky_blue"], OKABE_ITO["bluish_green"]]

FREE = "#FFFFFF"
WALL = "#1A1A1A"
LATER = "#EBEBEB"  # reached only after the last simulated step
INK = "#000000"
GOAL = OKABE_ITO["yellow"]
SURPRISE = OKABE_ITO["sky_blue"]

MAX_LEVELS = 96


def hex_rgb(colour: str) -> RGB:
    value = colour.lstrip("#")
    return (int(value[0:2], 16), int(value[2:4], 16), int(value[4:6], 16))


def route_colour(planner: str, index: int = 0) -> str:
    """A planner keeps its colour in every figure; unknown planners take the spare colours."""
    return _PLANNER_COLOURS.get(planner, _SPARE[index % len(_SPARE)])


def field_levels(end_time: int) -> int:
    """How many colour bands the occupancy time 0 .. ``end_time`` is cut into."""
    return int(min(end_time + 1, MAX_LEVELS))


def field_palette(end_time: int) -> list[RGB]:
    """The band colours, earliest first (dark: occupied long ago)."""
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    levels = field_levels(end_time)
    # Stop short of viridis' last yellow, which is too close to a free white cell.
    stops = np.linspace(0.0, 0.92, levels)
    rgba = (np.asarray(cmap(stops))[:, :3] * 255.0 + 0.5).astype(np.int64)
    return [(int(r), int(g), int(b)) for r, g, b in rgba]


def band_of(field: IntArray, end_time: int) -> IntArray:
    """The colour band of each cell's occupancy time (clipped into 0 .. levels - 1)."""
    levels = field_levels(end_time)
    clipped = np.clip(field, 0, end_time)
    return np.asarray((clipped * levels) // (end_time + 1), dtype=np.int64)


def field_rgb(
    field: IntArray, walls: BoolGrid, end_time: int, at: int | None = None
) -> npt.NDArray[np.uint8]:
    """An ``(H, W, 3)`` image of the occupancy time: one pixel per cell.

    Cells occupied by ``end_time`` (or by ``at`` when given) take their band colour, walls the
    wall colour; with ``at`` unset, cells reached only after ``end_time`` are pale grey.
    """
    palette = np.array(field_palette(end_time), dtype=np.uint8)
    out = np.empty((*field.shape, 3), dtype=np.uint8)
    out[...] = hex_rgb(FREE)
    cutoff = end_time if at is None else at
    shown = field <= cutoff
    out[shown] = palette[band_of(field, end_time)[shown]]
    if at is None:
        out[(field > end_time) & (field < NEVER)] = hex_rgb(LATER)
    out[walls] = hex_rgb(WALL)
    return out


# -- an ensemble's probability of occupation ---------------------------------------------------

MAX_PROBABILITY_LEVELS = 20
CERTAIN = "#3F007D"  # every member occupies the cell: the darkest purple, a colour of its own


def probability_levels(members: int) -> int:
    """How many bands P = 0 .. 1 is cut into: one per member count, at most 20."""
    return int(min(max(members, 1), MAX_PROBABILITY_LEVELS))


def probability_band(probability: npt.NDArray[np.float64], levels: int) -> IntArray:
    """floor(p * levels) for each cell: 0 free in every member, ``levels`` occupied in all.

    p is a count over K members, so p * levels is a whole number whenever the bands are the
    members (levels = K); the small nudge keeps 0.3 * 10 = 2.9999... in band 3.
    """
    return np.asarray(np.floor(probability * levels + 1e-9), dtype=np.int64)


def probability_palette(levels: int) -> list[RGB]:
    """The colours of bands 1 .. levels (band 0 is free white): a ramp, then CERTAIN."""
    from matplotlib import colormaps

    cmap = colormaps["Purples"]
    # From a lavender that stands out from white to a mid purple; all members: CERTAIN.
    stops = np.linspace(0.3, 0.72, levels - 1) if levels > 2 else np.array([0.45])[: levels - 1]
    rgba = (np.asarray(cmap(stops))[:, :3] * 255.0 + 0.5).astype(np.int64)
    ramp = [(int(r), int(g), int(b)) for r, g, b in rgba]
    return [*ramp, hex_rgb(CERTAIN)]


def probability_rgb(bands: IntArray, walls: BoolGrid, levels: int) -> npt.NDArray[np.uint8]:
    """An ``(H, W, 3)`` image of the probability bands: one pixel per cell."""
    palette = np.array([hex_rgb(FREE), *probability_palette(levels)], dtype=np.uint8)
    out = palette[np.clip(bands, 0, levels)]
    out[walls] = hex_rgb(WALL)
    return np.asarray(out, dtype=np.uint8)


# -- a trajectory's margin ----------------------------------------------------------------------

MARGIN_BINS: tuple[tuple[int, str], ...] = (
    (-(2**62), "< 0 (hit)"),
    (0, "0"),
    (1, "1-2"),
    (3, "3-5"),
    (6, "6-10"),
    (11, "11-20"),
    (21, "> 20 or never"),
)
"""(least margin of the bin, its label), in steps; a step whose cells are never occupied is in
the last bin."""

# RdYlBu read at these points: deep red, orange, yellow-orange, pale yellow, pale blue, blue.
_MARGIN_STOPS = (0.0, 0.2, 0.32, 0.45, 0.68, 0.82, 0.97)


def margin_bins() -> list[int]:
    """The least margin of each bin after the first (the boundaries of a colour bar)."""
    return [low for low, _ in MARGIN_BINS[1:]]


def margin_bin(margin: int | None) -> int:
    """The bin of one step's margin (None: never occupied, the coolest)."""
    if margin is None:
        return len(MARGIN_BINS) - 1
    return int(np.searchsorted(np.array(margin_bins()), margin, side="right"))


def margin_palette() -> list[RGB]:
    """The colour of each margin bin, hit first."""
    from matplotlib import colormaps

    rgba = np.asarray(colormaps["RdYlBu"](np.array(_MARGIN_STOPS)))[:, :3]
    return [(int(r), int(g), int(b)) for r, g, b in (rgba * 255.0 + 0.5).astype(np.int64)]


# -- a fleet's agents ----------------------------------------------------------------------------

AGENT_COLOURS = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#17becf",
)
"""Ten qualitative colours (matplotlib's tab10) that stay apart side by side; agents beyond the
tenth take them again in turn, so a crowd is told apart by position, not colour."""


def agent_colour(i: int) -> str:
    """Agent i's colour, cycling through ``AGENT_COLOURS``."""
    return AGENT_COLOURS[i % len(AGENT_COLOURS)]

"""Colours, shared by the figure and the animation so both show a cell the same way.

Routes use the Okabe-Ito palette (distinguishable with every common colour-vision deficiency);
the occupancy time is viridis (perceptually even, readable in greyscale), cut into at most
``MAX_LEVELS`` bands so that a cell's colour is a function of its time a test can recompute.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from caplan.field import NEVER

__all__ = [
    "FREE",
    "GOAL",
    "INK",
    "LATER",
    "MAX_LEVELS",
    "OKABE_ITO",
    "RGB",
    "SURPRISE",
    "WALL",
    "band_of",
    "field_levels",
    "field_palette",
    "field_rgb",
    "hex_rgb",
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

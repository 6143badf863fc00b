"""The occupancy-time field T: the first time step at which each cell is occupied.

Obstacles only ever grow, so T holds the whole future of the cellular automaton in one integer
array (SPEC section 2): walls have T = 0, an obstacle contributes ``a + ceil(d(c) / r)`` where
``d(c) <= max_extent``, a hazard raster ``floor(arrival / per_step)``, and T is the minimum of all
of them. A cell is free at t exactly when ``t < T(c)``; ``NEVER`` marks cells nothing reaches.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction

import numpy as np
import numpy.typing as npt

from caplan.plugin import NeighborhoodPlugin

__all__ = [
    "NEVER",
    "ObstacleModel",
    "bfs_steps",
    "build_field",
    "hazard_occupancy",
    "obstacle_distance",
    "obstacle_occupancy",
    "occupied_at",
]

NEVER = np.int64(2**62)
"""Occupancy time of a cell that is never occupied (and 'unreached' for distances)."""

IntArray = npt.NDArray[np.int64]
BoolGrid = npt.NDArray[np.bool_]
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ObstacleModel:
    """One obstacle, resolved: seed as an array, exact rate, its neighbourhood plugin built."""

    id: str
    seed: IntArray  # (n, 2) of (x, y)
    rate: Fraction
    neighborhood: NeighborhoodPlugin
    appears_at: int
    max_extent: int | None
    through_walls: bool

    @property
    def offsets(self) -> IntArray:
        return self.neighborhood.offsets()


def bfs_steps(
    sources: BoolGrid,
    offsets: IntArray,
    passable: BoolGrid | None = None,
    limit: int | None = None,
) -> IntArray:
    """Least number of neighbourhood steps from any source to each cell; ``NEVER`` if none.

    A multi-source breadth-first search whose frontier is an index array: each ring costs one
    vectorised pass per offset over the frontier only, so the whole search is O(cells * offsets).
    Steps go from grid cell to grid cell; with ``passable`` they land on passable cells only.
    """
    height, width = sources.shape
    dist = np.full(height * width, NEVER, dtype=np.int64)
    open_flat = None if passable is None else passable.ravel()
    frontier = np.flatnonzero(sources.ravel() if open_flat is None else sources.ravel() & open_flat)
    dist[frontier] = 0
    ring = 0
    while frontier.size and (limit is None or ring < limit):
        ring += 1
        fy, fx = np.divmod(frontier, width)
        reached = []
        for dx, dy in offsets:
            nx, ny = fx + dx, fy + dy
            inside = (nx >= 0) & (nx < width) & (ny >= 0) & (ny < height)
            reached.append(ny[inside] * width + nx[inside])
        cand = np.concatenate(reached)
        cand = cand[dist[cand] == NEVER]
        if open_flat is not None:
            cand = cand[open_flat[cand]]
        frontier = np.unique(cand)
        dist[frontier] = ring
    return dist.reshape(height, width)


def obstacle_distance(obstacle: ObstacleModel, walls: BoolGrid) -> IntArray:
    """d(c) of SPEC section 2, with cells beyond ``max_extent`` set to ``NEVER``."""
    seeds = np.zeros(walls.shape, dtype=np.bool_)
    seeds[obstacle.seed[:, 1], obstacle.seed[:, 0]] = True
    limit = obstacle.max_extent
    dist: IntArray | None = None
    if obstacle.through_walls:
        dist = obstacle.neighborhood.distance_through_walls(seeds)
        if dist is None:
            dist = bfs_steps(seeds, obstacle.offsets, None, limit)
    else:
        # Steps pass through non-wall cells only; a seed on a wall spreads nothing.
        dist = bfs_steps(seeds, obstacle.offsets, ~walls, limit)
    dist = np.asarray(dist, dtype=np.int64)
    if limit is not None:
        dist = np.where(dist > limit, NEVER, dist)
    return dist


def _ceil_steps(dist: IntArray, rate: Fraction) -> IntArray:
    """ceil(d / rate) in exact arithmetic (rate = p / q, so d / rate = d * q / p)."""
    p, q = rate.numerator, rate.denominator
    reached = dist < NEVER
    out = np.full(dist.shape, NEVER, dtype=np.int64)
    if not reached.any():
        return out
    d = dist[reached]
    dmax = int(d.max())
    if q < 2**31 and p < 2**31 and dmax < 2**31:
        out[reached] = (d * q + (p - 1)) // p
    else:  # huge numerators or denominators: one exact Python value per distinct distance
        values = np.unique(d)
        table = np.array([min(-((-int(v) * q) // p), int(NEVER)) for v in values], dtype=np.int64)
        out[reached] = table[np.searchsorted(values, d)]
    return out


def obstacle_occupancy(obstacle: ObstacleModel, walls: BoolGrid) -> IntArray:
    """T of one obstacle alone: ``appears_at + ceil(d / rate)`` where reached, else ``NEVER``."""
    steps = _ceil_steps(obstacle_distance(obstacle, walls), obstacle.rate)
    reached = steps < NEVER
    steps[reached] = np.minimum(steps[reached] + obstacle.appears_at, NEVER)
    return steps


def _exact_floor(values: FloatArray, per_step: float) -> IntArray:
    """floor(value / per_step) with both read as the decimals they print as."""
    approx = np.floor(values / per_step)
    out = approx.astype(np.int64)
    if float(per_step).is_integer() and np.all(np.floor(values) == values) and (
        np.abs(values).max(initial=0.0) < 2**52
    ):
        return np.floor_divide(values.astype(np.int64), int(per_step))
    quotient = values / per_step
    near = np.abs(quotient - np.round(quotient)) <= 1e-9 * np.maximum(1.0, np.abs(quotient))
    if near.any():
        step = Decimal(repr(float(per_step)))
        idx = np.flatnonzero(near)
        flat_vals = values.ravel()
        flat_out = out.ravel()
        for i in idx:
            flat_out[i] = math.floor(Decimal(repr(float(flat_vals[i]))) / step)
        out = flat_out.reshape(values.shape)
    return out


def hazard_occupancy(arrival: FloatArray, per_step: float) -> IntArray:
    """T of a hazard raster: ``floor(arrival / per_step)``, NaN = never, negative times = 0."""
    values = np.asarray(arrival, dtype=np.float64)
    never = np.isnan(values)
    out = np.full(values.shape, NEVER, dtype=np.int64)
    if (~never).any():
        steps = _exact_floor(np.where(never, 0.0, values), per_step)
        out[~never] = np.clip(steps[~never], 0, NEVER)
    return out


def build_field(
    walls: BoolGrid,
    obstacles: Iterable[ObstacleModel] = (),
    hazards: Iterable[IntArray] = (),
) -> IntArray:
    """The occupancy-time field of walls, obstacles and hazard occupancies (already in steps)."""
    field = np.where(walls, np.int64(0), NEVER).astype(np.int64)
    for obstacle in obstacles:
        np.minimum(field, obstacle_occupancy(obstacle, walls), out=field)
    for hazard in hazards:
        np.minimum(field, hazard, out=field)
    return field


def occupied_at(field: IntArray, t: int) -> BoolGrid:
    """The occupancy map at time t: True where occupied (``t >= T``)."""
    return np.asarray(field <= t)

"""The occupancy-time field T: the first time step at which each cell is occupied.

Obstacles only ever grow, so T holds the whole future of the cellular automaton in one integer
array (SPEC section 2): walls have T = 0, an obstacle contributes ``a + ceil(d(c) / r)`` where
``d(c) <= max_extent``, a hazard raster ``floor(arrival / per_step)``, and T is the minimum of all
of them. A cell is free at t exactly when ``t < T(c)``; ``NEVER`` marks cells nothing reaches.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from decimal import Decimal
from fractions import Fraction
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from caplan.kernels import (
    NEVER,
    front_tiles,
    padded_values,
    spread_keys,
    spread_min_into,
    sweep_keys,
)

if TYPE_CHECKING:  # the plugin protocols import the search layer, which reads this module
    from caplan.plugin import NeighborhoodPlugin

__all__ = [
    "NEVER",
    "UNIT_MOORE",
    "ObstacleModel",
    "bfs_steps",
    "build_field",
    "hazard_occupancy",
    "obstacle_distance",
    "obstacle_occupancy",
    "occupied_at",
]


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
    checked_offsets: IntArray | None = field(default=None, compare=False, repr=False)
    """The neighbourhood's offsets as compiled (checked once); None: ask the plugin."""

    @cached_property
    def offsets(self) -> IntArray:
        # Asked for often (grouping, spreading, step policies); a plugin builds it afresh.
        if self.checked_offsets is not None:
            return self.checked_offsets
        return _offsets_of(self.neighborhood)


_PURE_OFFSETS: dict[tuple[type, str], IntArray] = {}


def _offsets_of(hood: NeighborhoodPlugin) -> IntArray:
    """A neighbourhood's offsets, computed once per parameters where the plugin declares
    ``pure_offsets`` (its offsets depend on its parameters alone)."""
    if not getattr(hood, "pure_offsets", False):
        return np.asarray(hood.offsets(), dtype=np.int64).reshape(-1, 2)
    key = (type(hood), repr(hood.params))
    cached = _PURE_OFFSETS.get(key)
    if cached is None:
        if len(_PURE_OFFSETS) > 256:
            _PURE_OFFSETS.clear()
        cached = np.asarray(hood.offsets(), dtype=np.int64).reshape(-1, 2)
        cached.setflags(write=False)
        _PURE_OFFSETS[key] = cached
    return cached


def _reach(offsets: IntArray) -> int:
    return int(np.max(np.abs(offsets))) if len(offsets) else 0


def _flat_steps(offsets: IntArray, pwidth: int) -> IntArray:
    offsets = np.asarray(offsets, dtype=np.int64).reshape(-1, 2)
    return np.ascontiguousarray(offsets[:, 1] * pwidth + offsets[:, 0])


def bfs_steps(
    sources: BoolGrid,
    offsets: IntArray,
    passable: BoolGrid | None = None,
    limit: int | None = None,
) -> IntArray:
    """Least number of neighbourhood steps from any source to each cell; ``NEVER`` if none.

    A multi-source breadth-first search (compiled, on a padded grid), O(cells * offsets).
    Steps go from grid cell to grid cell; with ``passable`` they land on passable cells only,
    and sources that are not passable spread nothing.
    """
    height, width = sources.shape
    pad = max(_reach(offsets), 1)
    pwidth = width + 2 * pad
    value = padded_values(passable, (height, width), pad, -1)
    ys, xs = np.nonzero(sources)
    src = np.ascontiguousarray((ys + pad) * pwidth + (xs + pad), dtype=np.int64)
    spread_keys(
        value,
        _flat_steps(offsets, pwidth),
        src,
        np.zeros(src.size, dtype=np.int64),
        1,
        -1 if limit is None else limit,
    )
    out = value.reshape(height + 2 * pad, pwidth)[pad : pad + height, pad : pad + width]
    return np.where(out < 0, NEVER, out)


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


def _legacy_occupancy(obstacle: ObstacleModel, walls: BoolGrid) -> IntArray:
    """One obstacle through its own distance transform (many offsets, or keys too large)."""
    steps = _ceil_steps(obstacle_distance(obstacle, walls), obstacle.rate)
    reached = steps < NEVER
    steps[reached] = np.minimum(steps[reached] + obstacle.appears_at, NEVER)
    return steps


# Beyond this many offsets (Moore range > 3) a spread costs more than a distance transform.
_SPREAD_MAX_OFFSETS = 48


_SHAPES: dict[int, tuple[IntArray, bytes, frozenset[tuple[int, int]]]] = {}


def _shape(offsets: IntArray) -> tuple[bytes, frozenset[tuple[int, int]]]:
    """The offsets as a key (rows sorted: another order is the same neighbourhood) and as a set.

    Obstacles of one neighbourhood share one offsets array (the world builds each spec once),
    so this is computed once per neighbourhood, not once per obstacle (500 fronts: ~2 ms).
    """
    known = _SHAPES.get(id(offsets))
    if known is not None and known[0] is offsets:
        return known[1], known[2]
    key = offsets[np.lexsort((offsets[:, 1], offsets[:, 0]))].tobytes()
    cells = frozenset((int(dx), int(dy)) for dx, dy in offsets.tolist())
    if len(_SHAPES) > 256:
        _SHAPES.clear()
    _SHAPES[id(offsets)] = (offsets, key, cells)
    return key, cells


def _group_key(obstacle: ObstacleModel) -> tuple[object, ...]:
    shape, _ = _shape(obstacle.offsets)
    # With an extent the hop count must be from the obstacle's own seed: equal keys only.
    when = None if obstacle.max_extent is None else obstacle.appears_at
    return (shape, obstacle.through_walls, obstacle.rate, obstacle.max_extent, when)


UNIT_MOORE = frozenset((dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy)
"""The eight unit offsets: the Moore neighbourhood of range 1 (and the 8-connected robot)."""
_UNIT_VON_NEUMANN = frozenset({(1, 0), (-1, 0), (0, 1), (0, -1)})


def _sweep_buffer(scratch: dict[int, IntArray] | None, size: int) -> IntArray:
    """A flat int64 array of ``size`` filled with NEVER, reused within one field build."""
    if scratch is None:
        return np.full(size, NEVER, dtype=np.int64)
    buf = scratch.get(size)
    if buf is None:
        buf = scratch[size] = np.empty(size, dtype=np.int64)
    buf.fill(NEVER)
    return buf


def _spread_group(
    walls: BoolGrid,
    group: list[ObstacleModel],
    field: IntArray,
    scratch: dict[int, IntArray] | None = None,
) -> bool:
    """field = min(field, T of the group) in one compiled spread; False if it does not apply."""
    first = group[0]
    offsets = np.asarray(first.offsets, dtype=np.int64).reshape(-1, 2)
    if first.through_walls and len(offsets) > _SPREAD_MAX_OFFSETS:
        return False
    p, q = first.rate.numerator, first.rate.denominator
    height, width = walls.shape
    latest = max(o.appears_at for o in group)
    if latest * p + (height * width + 1) * q >= 2**61:
        return False  # keys would overflow int64: exact Python arithmetic instead
    pad = max(_reach(offsets), 1)
    pwidth = width + 2 * pad
    src = np.concatenate([(o.seed[:, 1] + pad) * pwidth + (o.seed[:, 0] + pad) for o in group])
    keys = np.concatenate([np.full(len(o.seed), o.appears_at * p, dtype=np.int64) for o in group])
    shape = frozenset(map(tuple, offsets.tolist()))
    edge = int(q)
    if first.through_walls and shape in (UNIT_MOORE, _UNIT_VON_NEUMANN):
        # Through walls a unit neighbourhood needs no queue: two raster sweeps are exact.
        value = _sweep_buffer(scratch, (height + 2 * pad) * pwidth)
        np.minimum.at(value, src, keys)
        sweep_keys(value, pad, pwidth, height, width, shape == UNIT_MOORE, edge)
    else:
        order = np.argsort(keys, kind="stable")
        value = padded_values(None if first.through_walls else ~walls, (height, width), pad, -1)
        limit = -1 if first.max_extent is None else first.max_extent
        spread_keys(
            value,
            _flat_steps(offsets, pwidth),
            np.ascontiguousarray(src[order], dtype=np.int64),
            np.ascontiguousarray(keys[order]),
            edge,
            limit,
        )
    # With an extent all keys are equal (see _group_key): d <= m is value <= key + m * q.
    # Without one, no value exceeds the overflow bound checked above: a tight vmax lets the
    # kernel divide in floating point (exact below 2**52) instead of integer division.
    bound = latest * p + (height * width + 1) * q
    vmax = bound if first.max_extent is None else int(keys[0]) + first.max_extent * q
    spread_min_into(value, pad, pwidth, height, width, int(p), int(vmax), field.reshape(-1))
    return True


def _front_ready(obstacle: ObstacleModel, height: int, width: int) -> bool:
    """A single-cell, unbounded unit Moore / von Neumann obstacle through walls: its hop count
    is the Chebyshev / Manhattan distance, and its times fit in int64 with room to spare."""
    if not (obstacle.through_walls and obstacle.max_extent is None and len(obstacle.seed) == 1):
        return False
    _, shape = _shape(obstacle.offsets)
    if shape not in (UNIT_MOORE, _UNIT_VON_NEUMANN):
        return False
    p, q = obstacle.rate.numerator, obstacle.rate.denominator
    return bool(obstacle.appears_at + (height + width + 2) * q + p < 2**61)


# Time tables of the fronts (fronts x hops) up to this many entries (2 MB, so they stay in cache:
# a bigger one measured slower than dividing per cell).
_TABLE_MAX_ENTRIES = 2**18


def _front_table(appears: IntArray, p: IntArray, q: IntArray, hops: int) -> IntArray:
    """table[i, d] = appears[i] + ceil(d q_i / p_i) for d = 0 .. hops (no overflow: see
    ``_front_ready``); an empty table when it would be too big."""
    if len(appears) * (hops + 1) > _TABLE_MAX_ENTRIES:
        return np.zeros((len(appears), 0), dtype=np.int64)
    d = np.arange(hops + 1, dtype=np.int64)
    return np.ascontiguousarray(
        appears[:, None] + (d[None, :] * q[:, None] + p[:, None] - 1) // p[:, None]
    )


# Tiles of 16 x 16 measured best for 100 and 1000 fronts on 1000 x 1000 (32 and 64 slower).
_TILE_SIDE = 16


def _add_fronts(
    height: int,
    width: int,
    fronts: list[ObstacleModel],
    field: IntArray,
    tile: int | None = None,
    table: bool = True,
) -> None:
    """field = min(field, T of each front) by closed-form distances, tile by tile
    (``caplan.kernels.front_tiles``); ``tile`` and ``table`` are for the tests."""
    xs = np.array([int(o.seed[0, 0]) for o in fronts], dtype=np.int64)
    ys = np.array([int(o.seed[0, 1]) for o in fronts], dtype=np.int64)
    diagonal = np.array([_shape(o.offsets)[1] == UNIT_MOORE for o in fronts], dtype=np.bool_)
    appears = np.array([o.appears_at for o in fronts], dtype=np.int64)
    p = np.array([o.rate.numerator for o in fronts], dtype=np.int64)
    q = np.array([o.rate.denominator for o in fronts], dtype=np.int64)
    hops = height + width
    times = _front_table(appears, p, q, hops) if table else np.zeros((len(fronts), 0), np.int64)
    flat = field.reshape(-1)  # a view: field is C-contiguous (built here)
    side = tile if tile is not None else _TILE_SIDE
    front_tiles(flat, height, width, xs, ys, diagonal, appears, p, q, times, side)


# From this many groups of single-cell fronts on, tiles beat a sweep per group (1000 x 1000:
# a sweep about 7 ms a group, the tiles 30 ms for 100 fronts, 70 ms for 1000).
_TILED_GROUPS = 4


def _tiled_fronts(
    groups: dict[tuple[object, ...], list[ObstacleModel]], height: int, width: int
) -> list[ObstacleModel]:
    """The obstacles to go tile by tile: every single-cell front (``_front_ready``) when their
    groups are many, else those alone in their group (a whole-grid sweep each otherwise)."""
    ready = [g for g in groups.values() if all(_front_ready(o, height, width) for o in g)]
    if len(ready) >= _TILED_GROUPS:
        return [o for g in ready for o in g]
    return [g[0] for g in ready if len(g) == 1]


def _add_obstacles(walls: BoolGrid, obstacles: Iterable[ObstacleModel], field: IntArray) -> None:
    height, width = walls.shape
    groups: dict[tuple[object, ...], list[ObstacleModel]] = {}
    for obstacle in obstacles:
        groups.setdefault(_group_key(obstacle), []).append(obstacle)
    fronts = _tiled_fronts(groups, height, width)
    if fronts:
        _add_fronts(height, width, fronts, field)
    taken = {id(o) for o in fronts}
    scratch: dict[int, IntArray] = {}
    for group in groups.values():
        if id(group[0]) in taken:
            continue
        if not _spread_group(walls, group, field, scratch):
            for obstacle in group:
                np.minimum(field, _legacy_occupancy(obstacle, walls), out=field)


def obstacle_occupancy(obstacle: ObstacleModel, walls: BoolGrid) -> IntArray:
    """T of one obstacle alone: ``appears_at + ceil(d / rate)`` where reached, else ``NEVER``."""
    field = np.full(walls.shape, NEVER, dtype=np.int64)
    _add_obstacles(walls, [obstacle], field)
    return field


def _exact_floor(values: FloatArray, per_step: float) -> IntArray:
    """floor(value / per_step) with both read as the decimals they print as."""
    approx = np.floor(values / per_step)
    out = approx.astype(np.int64)
    if (
        float(per_step).is_integer()
        and np.all(np.floor(values) == values)
        and (np.abs(values).max(initial=0.0) < 2**52)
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
    """T of a hazard raster: ``floor(arrival / per_step)``, NaN = never (negatives clip to 0)."""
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
    # Obstacles alike in neighbourhood, rate, wall rule and extent share one spread.
    _add_obstacles(walls, obstacles, field)
    for hazard in hazards:
        np.minimum(field, hazard, out=field)
    return field


def occupied_at(field: IntArray, t: int) -> BoolGrid:
    """The occupancy map at time t: True where occupied (``t >= T``)."""
    return np.asarray(field <= t)

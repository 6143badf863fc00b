"""The compiled field kernels against a plain per-obstacle breadth-first search.

The reference reads SPEC section 2 literally: one BFS per obstacle with a deque, then
T = min over obstacles of a + ceil(d / r) in exact fractions. The fast path groups obstacles,
sweeps unit neighbourhoods through walls and spreads the rest with keys; it must agree cell
for cell, on random grids, rates, appearance times, extents and wall rules.
"""

from __future__ import annotations

import math
from collections import deque
from fractions import Fraction

import numpy as np
from caplan.plugins.neighborhoods import Custom, CustomParams, Moore, RangeParams, VonNeumann
from hypothesis import given, settings
from hypothesis import strategies as st

from caplan.field import (
    NEVER,
    ObstacleModel,
    _add_fronts,
    bfs_steps,
    build_field,
    obstacle_occupancy,
)
from caplan.plugin import NeighborhoodPlugin

RATES = ["0.25", "0.5", "1", "2", "0.3", "1.5", "3", "0.333"]


def reference_distance(
    walls: np.ndarray, seed: list[tuple[int, int]], offsets: np.ndarray, through_walls: bool
) -> dict[tuple[int, int], int]:
    height, width = walls.shape
    dist: dict[tuple[int, int], int] = {}
    queue: deque[tuple[int, int]] = deque()
    for x, y in seed:
        if (x, y) not in dist:
            dist[(x, y)] = 0
            if through_walls or not walls[y, x]:
                queue.append((x, y))
    while queue:
        x, y = queue.popleft()
        for dx, dy in offsets:
            nx, ny = x + int(dx), y + int(dy)
            if not (0 <= nx < width and 0 <= ny < height) or (nx, ny) in dist:
                continue
            if not through_walls and walls[ny, nx]:
                continue
            dist[(nx, ny)] = dist[(x, y)] + 1
            queue.append((nx, ny))
    return dist


def reference_field(walls: np.ndarray, obstacles: list[ObstacleModel]) -> np.ndarray:
    out = np.where(walls, 0, int(NEVER)).astype(np.int64)
    for ob in obstacles:
        seed = [(int(x), int(y)) for x, y in ob.seed]
        dist = reference_distance(walls, seed, ob.offsets, ob.through_walls)
        for (x, y), d in dist.items():
            if ob.max_extent is not None and d > ob.max_extent:
                continue
            t = ob.appears_at + math.ceil(Fraction(d) / ob.rate)
            out[y, x] = min(out[y, x], t)
    return out


def _hood(kind: int, rng: int) -> NeighborhoodPlugin:
    if kind == 0:
        return Moore(RangeParams(range=rng))
    if kind == 1:
        return VonNeumann(RangeParams(range=rng))
    return Custom(CustomParams(offsets=[(1, 0), (0, 1), (-1, -1), (2, 1)][: rng + 1]))


@st.composite
def scenes(draw: st.DrawFn) -> tuple[np.ndarray, list[ObstacleModel]]:
    height = draw(st.integers(1, 14))
    width = draw(st.integers(1, 14))
    density = draw(st.sampled_from([0.0, 0.1, 0.3]))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    walls = rng.random((height, width)) < density
    obstacles = []
    # Few shapes and rates, so obstacles often share a group and the merged spread is exercised.
    for i in range(draw(st.integers(0, 6))):
        n_cells = draw(st.integers(1, 3))
        cells = np.stack([rng.integers(0, width, n_cells), rng.integers(0, height, n_cells)], 1)
        obstacles.append(
            ObstacleModel(
                id=str(i),
                seed=cells.astype(np.int64),
                rate=Fraction(draw(st.sampled_from(RATES))),
                neighborhood=_hood(draw(st.integers(0, 2)), draw(st.integers(1, 2))),
                appears_at=draw(st.integers(0, 4)),
                max_extent=draw(st.one_of(st.none(), st.integers(0, 5))),
                through_walls=draw(st.booleans()),
            )
        )
    return walls, obstacles


@settings(max_examples=300, deadline=None)
@given(scenes())
def test_build_field_equals_reference(scene: tuple[np.ndarray, list[ObstacleModel]]) -> None:
    walls, obstacles = scene
    np.testing.assert_array_equal(build_field(walls, obstacles), reference_field(walls, obstacles))


@settings(max_examples=100, deadline=None)
@given(scenes())
def test_one_obstacle_equals_reference(scene: tuple[np.ndarray, list[ObstacleModel]]) -> None:
    walls, obstacles = scene
    for ob in obstacles:
        got = obstacle_occupancy(ob, walls)
        np.testing.assert_array_equal(
            np.minimum(got, np.where(walls, 0, NEVER)), reference_field(walls, [ob])
        )


def _seed_mask(walls: np.ndarray, ob: ObstacleModel) -> np.ndarray:
    mask = np.zeros(walls.shape, dtype=np.bool_)
    mask[ob.seed[:, 1], ob.seed[:, 0]] = True
    return mask


@settings(max_examples=100, deadline=None)
@given(scenes(), st.one_of(st.none(), st.integers(0, 4)))
def test_bfs_steps_equals_reference(
    scene: tuple[np.ndarray, list[ObstacleModel]], limit: int | None
) -> None:
    walls, obstacles = scene
    for ob in obstacles:
        seeds = _seed_mask(walls, ob)
        seed = [(int(x), int(y)) for x, y in ob.seed]
        for passable in (None, ~walls):
            dist = reference_distance(walls, seed, ob.offsets, passable is None)
            expect = np.full(walls.shape, NEVER, dtype=np.int64)
            for (x, y), d in dist.items():
                if passable is not None and walls[y, x]:
                    continue  # a seed on a wall spreads nothing and is not reached
                if limit is None or d <= limit:
                    expect[y, x] = d
            np.testing.assert_array_equal(bfs_steps(seeds, ob.offsets, passable, limit), expect)


def test_large_keys_fall_back_to_exact_arithmetic() -> None:
    walls = np.zeros((5, 6), dtype=np.bool_)
    ob = ObstacleModel(
        "a", np.array([[1, 1]]), Fraction("0.0000000001"), Moore(), 2**40, None, True
    )
    np.testing.assert_array_equal(build_field(walls, [ob]), reference_field(walls, [ob]))


def test_sweep_matches_queue_on_a_big_open_grid() -> None:
    rng = np.random.default_rng(7)
    walls = np.zeros((120, 90), dtype=np.bool_)
    obstacles = [
        ObstacleModel(
            str(i),
            rng.integers(0, 90, (2, 2)) % [90, 120],
            Fraction("0.5"),
            Moore() if i % 2 else VonNeumann(),
            int(rng.integers(0, 30)),
            None,
            True,
        )
        for i in range(12)
    ]
    np.testing.assert_array_equal(build_field(walls, obstacles), reference_field(walls, obstacles))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31), st.integers(1, 40), st.integers(5, 60), st.integers(5, 60))
def test_fronts_of_many_distinct_rates_equal_reference(
    seed: int, k: int, height: int, width: int
) -> None:
    # Single-cell fronts of all different rates go tile by tile, screened where faster ones
    # win; walls are in the field (T = 0) and only lower the bound a front must beat.
    rng = np.random.default_rng(seed)
    walls = rng.random((height, width)) < 0.15
    obstacles = [
        ObstacleModel(
            str(i),
            np.array([[rng.integers(0, width), rng.integers(0, height)]]),
            Fraction(int(rng.integers(1, 40)), int(rng.integers(1, 12))),
            Moore() if rng.random() < 0.5 else VonNeumann(),
            int(rng.integers(0, 6)),
            None,
            True,
        )
        for i in range(k)
    ]
    np.testing.assert_array_equal(build_field(walls, obstacles), reference_field(walls, obstacles))


@settings(max_examples=80, deadline=None)
@given(
    st.integers(0, 2**31),
    st.integers(1, 30),
    st.integers(1, 40),
    st.integers(1, 40),
    st.integers(1, 5),
    st.booleans(),
)
def test_front_tiles_equal_reference_at_any_tile_size(
    seed: int, k: int, height: int, width: int, tile: int, table: bool
) -> None:
    # Small tiles and blocks make the screening of fronts per block and per tile do real work;
    # both ways of timing a hop (table, division) must give the reference's exact times.
    rng = np.random.default_rng(seed)
    walls = rng.random((height, width)) < 0.2
    fronts = [
        ObstacleModel(
            str(i),
            np.array([[rng.integers(0, width), rng.integers(0, height)]]),
            Fraction(int(rng.integers(1, 40)), int(rng.integers(1, 12))),
            Moore() if rng.random() < 0.5 else VonNeumann(),
            int(rng.integers(0, 6)),
            None,
            True,
        )
        for i in range(k)
    ]
    got = np.where(walls, 0, NEVER).astype(np.int64)
    _add_fronts(height, width, fronts, got, tile=tile, table=table)
    np.testing.assert_array_equal(got, reference_field(walls, fronts))

"""``StaticMap`` (the compact kernels of caplan.search.compact) against a plain Dijkstra.

Every method (A*, JPS, the per-map pick) with and without landmarks must return the length of a
textbook Dijkstra over the 8 unit moves (octile costs, the corner rule as SPEC 3), a path that
is valid move by move, and nothing where Dijkstra finds nothing. The landmark tables must hold
Dijkstra's distances, since the differential bounds are admissible only if they are exact.
"""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from caplan.search.compact import distances_from, free_grid, landmark_table
from caplan.static import StaticMap, shortest_path

SQRT2 = math.sqrt(2.0)
Cell = tuple[int, int]


def dijkstra(walls: np.ndarray, source: Cell, corner_cutting: bool) -> dict[Cell, float]:
    """Shortest length from ``source`` to every reachable cell (a heapq, nothing clever)."""
    height, width = walls.shape

    def free(x: int, y: int) -> bool:
        return 0 <= x < width and 0 <= y < height and not walls[y, x]

    dist = {source: 0.0}
    heap = [(0.0, source)]
    done: set[Cell] = set()
    while heap:
        d, (x, y) = heapq.heappop(heap)
        if (x, y) in done:
            continue
        done.add((x, y))
        for dx, dy in itertools.product((-1, 0, 1), repeat=2):
            q = (x + dx, y + dy)
            if (dx, dy) == (0, 0) or not free(*q):
                continue
            if dx and dy and not corner_cutting and not (free(x + dx, y) and free(x, y + dy)):
                continue
            nd = d + (SQRT2 if dx and dy else 1.0)
            if nd < dist.get(q, math.inf) - 1e-12:
                dist[q] = nd
                heapq.heappush(heap, (nd, q))
    return dist


def length_of(cells: np.ndarray) -> float:
    return float(np.hypot(*np.diff(cells.astype(float), axis=0).T).sum())


def assert_valid(cells: np.ndarray, walls: np.ndarray, start: Cell, goal: Cell, cut: bool) -> None:
    assert tuple(cells[0]) == start and tuple(cells[-1]) == goal
    for (px, py), (x, y) in itertools.pairwise(cells.tolist()):
        assert max(abs(x - px), abs(y - py)) == 1, "one unit move per step"
        assert not walls[y, x], "into a wall"
        if x != px and y != py and not cut:
            assert not walls[py, x] and not walls[y, px], "cut a corner"


@st.composite
def maps(draw: st.DrawFn) -> np.ndarray:
    """Scattered walls, or walls in lines (rooms and corridors, where JPS jumps far)."""
    height = draw(st.integers(1, 28))
    width = draw(st.integers(1, 28))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    if draw(st.booleans()):
        density = draw(st.sampled_from([0.0, 0.1, 0.2, 0.3, 0.45]))
        return rng.random((height, width)) < density
    walls = np.zeros((height, width), dtype=np.bool_)
    for _ in range(draw(st.integers(0, 6))):
        if rng.random() < 0.5:
            row = int(rng.integers(height))
            walls[row, :] = True
            walls[row, rng.integers(width, size=2)] = False  # doors
        else:
            col = int(rng.integers(width))
            walls[:, col] = True
            walls[rng.integers(height, size=2), col] = False
    return walls


@settings(max_examples=300, deadline=None)
@given(
    maps(),
    st.booleans(),
    st.sampled_from([0, 1, 2, 4]),
    st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 10**6)), min_size=1, max_size=6),
)
def test_every_method_equals_dijkstra(
    walls: np.ndarray, cut: bool, landmarks: int, picks: list[tuple[int, int]]
) -> None:
    height, width = walls.shape
    m = StaticMap(walls, corner_cutting=cut, landmarks=landmarks)
    for a, b in picks:  # several queries on one map: the buffers' reuse is under test too
        start = (a % width, (a // width) % height)
        goal = (b % width, (b // width) % height)
        reach = {} if walls[start[1], start[0]] else dijkstra(walls, start, cut)
        want = None if walls[goal[1], goal[0]] else reach.get(goal)
        for method in ("auto", "jps", "astar"):
            out = m.path(start, goal, method=method)  # type: ignore[arg-type]
            if want is None:
                assert out.cells is None and out.length == math.inf, method
                continue
            assert out.cells is not None, method
            assert out.length == pytest.approx(want, abs=1e-9), method
            assert length_of(out.cells) == pytest.approx(want, abs=1e-9), method
            assert_valid(out.cells, walls, start, goal, cut)


@settings(max_examples=150, deadline=None)
@given(maps(), st.booleans(), st.integers(0, 10**6))
def test_bucket_dijkstra_equals_dijkstra(walls: np.ndarray, cut: bool, pick: int) -> None:
    height, width = walls.shape
    source = (pick % width, (pick // width) % height)
    walls[source[1], source[0]] = False
    free, pwidth = free_grid(walls)
    out = np.empty(free.size)
    distances_from(
        free,
        pwidth,
        cut,
        (source[1] + 1) * pwidth + source[0] + 1,
        out,
        np.zeros(free.size, np.int32),
        1,
    )
    got = out.reshape(height + 2, width + 2)[1:-1, 1:-1]
    want = np.full((height, width), np.inf)
    for (x, y), d in dijkstra(walls, source, cut).items():
        want[y, x] = d
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_landmarks_sit_in_the_main_component_and_hold_its_distances() -> None:
    walls = np.zeros((20, 30), dtype=np.bool_)
    walls[:, 3] = True  # a pocket of 3 columns on the left, the main part on the right
    free, pwidth = free_grid(walls)
    table, _ = landmark_table(free, pwidth, False, 3, np.zeros(free.size, np.int32), 1)
    table = table.reshape(22, 32, 3)[1:-1, 1:-1]
    assert np.isinf(table[:, :3]).all(), "the pocket is out of every landmark's reach"
    assert np.isfinite(table[:, 4:]).all()
    for i in range(3):  # each column is the distance from the cell where it is 0
        ys, xs = np.nonzero(table[:, :, i] == 0)
        assert len(xs) == 1 and xs[0] >= 4
        ref = dijkstra(walls, (int(xs[0]), int(ys[0])), False)
        for (x, y), d in ref.items():
            assert table[y, x, i] == pytest.approx(d, abs=1e-9)


def test_other_component_is_refused_without_a_search() -> None:
    walls = np.zeros((40, 40), dtype=np.bool_)
    walls[:, 20] = True
    out = StaticMap(walls, landmarks=2).path((0, 0), (39, 39))
    assert out.cells is None and out.expanded == 0


def test_generation_wrap_keeps_queries_right() -> None:
    rng = np.random.default_rng(3)
    walls = rng.random((30, 30)) < 0.3
    walls[0, 0] = walls[29, 29] = False
    m = StaticMap(walls, landmarks=0)
    want = dijkstra(walls, (0, 0), False).get((29, 29))
    m._gen = 2**30 - 3  # the last marks before the wrap
    for _ in range(4):
        out = m.path((0, 0), (29, 29), method="astar")
        assert (out.cells is None) == (want is None)
        if want is not None:
            assert out.length == pytest.approx(want, abs=1e-9)


def test_the_pick_follows_how_walls_lie() -> None:
    rng = np.random.default_rng(1)
    assert not StaticMap(rng.random((60, 60)) < 0.2, landmarks=0).prefers_jps
    rooms = np.zeros((60, 60), dtype=np.bool_)
    rooms[20, :50] = rooms[:, 30] = True
    assert StaticMap(rooms, landmarks=0).prefers_jps
    assert StaticMap(np.zeros((5, 5), dtype=np.bool_), landmarks=0).prefers_jps


def test_landmarks_default_to_a_bounded_table() -> None:
    assert StaticMap(np.zeros((10, 10), dtype=np.bool_)).landmarks == 4
    assert StaticMap(np.zeros((1, 1), dtype=np.bool_)).path((0, 0), (0, 0)).length == 0.0


def test_shortest_path_is_one_query_without_landmarks() -> None:
    walls = np.zeros((8, 8), dtype=np.bool_)
    walls[4, :7] = True
    out = shortest_path(walls, (0, 0), (0, 7))
    assert out.cells is not None
    assert out.length == pytest.approx(dijkstra(walls, (0, 0), False)[(0, 7)], abs=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "query", "message"),
    [
        ({"landmarks": -1}, None, "landmarks must be"),
        ({"landmarks": 99}, None, "landmarks must be"),
        ({}, ((5, 0), (0, 0)), "start [5, 0] is outside the 5x5 map"),
        ({}, ((0, 0), (0, -1)), "goal [0, -1] is outside the 5x5 map"),
    ],
)
def test_bad_arguments_say_which(
    kwargs: dict[str, int], query: tuple[Cell, Cell] | None, message: str
) -> None:
    walls = np.zeros((5, 5), dtype=np.bool_)
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        StaticMap(walls, **kwargs).path(*(query or ((0, 0), (1, 1))))


def test_an_unknown_method_is_refused() -> None:
    with pytest.raises(ValueError, match="method must be"):
        StaticMap(np.zeros((3, 3), dtype=np.bool_)).path((0, 0), (2, 2), method="bfs")  # type: ignore[arg-type]

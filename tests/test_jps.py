"""Jump Point Search and the compiled A* against a textbook heapq A* (tests/reference.py).

JPS must return the same length as A* on every static 8-connected grid, with and without corner
cutting, and a path that is valid move by move (one cell per step, no wall, corner rule kept).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import astar_static

from caplan.search.astar import H_ZERO
from caplan.search import KernelHeuristic, Moves, SearchOutcome, search_cells

SQRT2 = math.sqrt(2.0)


def moore_moves(corner_cutting: bool) -> Moves:
    offs = np.array([(dx, dy) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dx or dy])
    diagonal = (offs[:, 0] != 0) & (offs[:, 1] != 0)
    return Moves(
        dx=np.ascontiguousarray(offs[:, 0]),
        dy=np.ascontiguousarray(offs[:, 1]),
        length=np.hypot(offs[:, 0], offs[:, 1]).astype(np.float64),
        check_corners=diagonal & (not corner_cutting),
    )


def path_length(path: np.ndarray) -> float:
    return float(np.hypot(*np.diff(path.astype(float), axis=0).T).sum())


def assert_valid(
    path: np.ndarray,
    walls: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    corner_cutting: bool,
) -> None:
    assert tuple(path[0]) == start and tuple(path[-1]) == goal
    for (px, py), (x, y) in itertools.pairwise(path):
        assert max(abs(x - px), abs(y - py)) == 1, "one unit move per step"
        assert not walls[y, x]
        if x != px and y != py and not corner_cutting:
            assert not walls[py, x] and not walls[y, px], "cut a corner"


def run(
    walls: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    corner_cutting: bool,
    method: str,
    heuristic: object = None,
) -> SearchOutcome:
    occupancy = np.where(walls, 0, 2**62).astype(np.int64)
    h = KernelHeuristic(1) if heuristic is None else heuristic
    return search_cells(
        occupancy,
        moore_moves(corner_cutting),
        h,
        start,
        goal,  # type: ignore[arg-type]
        flowing=False,
        horizon=0,
        method=method,
    )  # type: ignore[arg-type]


@st.composite
def maps(draw: st.DrawFn) -> tuple[np.ndarray, tuple[int, int], tuple[int, int]]:
    height = draw(st.integers(1, 24))
    width = draw(st.integers(1, 24))
    density = draw(st.sampled_from([0.0, 0.1, 0.25, 0.4]))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    walls = rng.random((height, width)) < density
    start = (draw(st.integers(0, width - 1)), draw(st.integers(0, height - 1)))
    goal = (draw(st.integers(0, width - 1)), draw(st.integers(0, height - 1)))
    walls[start[1], start[0]] = False
    walls[goal[1], goal[0]] = False
    return walls, start, goal


@settings(max_examples=400, deadline=None)
@given(maps(), st.booleans())
def test_jps_and_astar_equal_the_reference(
    case: tuple[np.ndarray, tuple[int, int], tuple[int, int]], corner_cutting: bool
) -> None:
    walls, start, goal = case
    expect = astar_static(walls.tolist(), start, goal, corner_cutting=corner_cutting)
    for method in ("jps", "astar"):
        out = run(walls, start, goal, corner_cutting, method)
        if expect is None:
            assert out.path is None, method
            continue
        assert out.path is not None, method
        assert path_length(out.path) == pytest.approx(expect, abs=1e-9), method
        assert_valid(out.path, walls, start, goal, corner_cutting)


@settings(max_examples=100, deadline=None)
@given(maps(), st.booleans())
def test_array_heuristic_gives_the_same_length(
    case: tuple[np.ndarray, tuple[int, int], tuple[int, int]], corner_cutting: bool
) -> None:
    walls, start, goal = case
    ys, xs = np.indices(walls.shape, dtype=np.float64)
    dx, dy = np.abs(xs - goal[0]), np.abs(ys - goal[1])
    h = (dx + dy + (SQRT2 - 2) * np.minimum(dx, dy)).ravel()
    a = run(walls, start, goal, corner_cutting, "jps", h)
    b = run(walls, start, goal, corner_cutting, "jps")
    assert (a.path is None) == (b.path is None)
    if a.path is not None and b.path is not None:
        assert path_length(a.path) == pytest.approx(path_length(b.path), abs=1e-9)


def test_jps_expands_fewer_cells_on_an_open_grid() -> None:
    walls = np.zeros((200, 200), dtype=np.bool_)
    walls[50:150, 100] = True
    jps = run(walls, (5, 100), (195, 100), False, "jps")
    astar = run(walls, (5, 100), (195, 100), False, "astar")
    assert jps.path is not None and astar.path is not None
    assert path_length(jps.path) == pytest.approx(path_length(astar.path), abs=1e-9)
    assert jps.expanded * 10 < astar.expanded


def test_jps_refuses_moves_it_does_not_fit() -> None:
    moves = Moves(
        np.array([1, -1, 0, 0]), np.array([0, 0, 1, -1]), np.ones(4), np.zeros(4, dtype=np.bool_)
    )
    with pytest.raises(ValueError, match="jump point search"):
        search_cells(
            np.full((3, 3), 2**62, dtype=np.int64),
            moves,
            KernelHeuristic(4),
            (0, 0),
            (2, 2),
            flowing=False,
            method="jps",
        )


def test_frozen_horizon_blocks_cells_occupied_by_then() -> None:
    occupancy = np.full((5, 5), 2**62, dtype=np.int64)
    occupancy[:, 2] = 3  # a column that fills at t = 3
    occupancy[4, 2] = 2**62  # except its last cell
    moves = moore_moves(False)
    early = search_cells(
        occupancy, moves, KernelHeuristic(1), (0, 0), (4, 0), flowing=False, horizon=2
    )
    late = search_cells(
        occupancy, moves, KernelHeuristic(1), (0, 0), (4, 0), flowing=False, horizon=3
    )
    assert early.path is not None and path_length(early.path) == pytest.approx(4.0)
    assert late.path is not None and any(tuple(c) == (2, 4) for c in late.path)


@pytest.mark.parametrize("density", [0.0, 0.03, 0.2])
@pytest.mark.parametrize("corner_cutting", [False, True])
def test_long_runs_on_big_open_maps(density: float, corner_cutting: bool) -> None:
    # Maps wider than a straight run's limit, so runs stop early and go on from the stop.
    rng = np.random.default_rng(int(density * 100) + corner_cutting)
    walls = rng.random((150, 170)) < density
    for _ in range(3):
        start = (int(rng.integers(0, 170)), int(rng.integers(0, 150)))
        goal = (int(rng.integers(0, 170)), int(rng.integers(0, 150)))
        walls[start[1], start[0]] = walls[goal[1], goal[0]] = False
        expect = astar_static(walls.tolist(), start, goal, corner_cutting=corner_cutting)
        out = run(walls, start, goal, corner_cutting, "jps")
        if expect is None:
            assert out.path is None
            continue
        assert out.path is not None
        assert path_length(out.path) == pytest.approx(expect, abs=1e-9)
        assert_valid(out.path, walls, start, goal, corner_cutting)


def test_threads_each_get_their_own_buffers() -> None:
    # The kernels release the GIL; searches running at once must not share per-cell state.
    from concurrent.futures import ThreadPoolExecutor

    rng = np.random.default_rng(11)
    cases = []
    for i in range(8):
        walls = rng.random((60 + 10 * i, 70)) < 0.25
        walls[0, 0] = walls[-1, -1] = False
        cases.append(walls)

    def solve(walls: np.ndarray) -> tuple[float | None, float | None]:
        out = []
        for method in ("jps", "astar"):
            res = run(walls, (0, 0), (69, walls.shape[0] - 1), False, method)
            out.append(None if res.path is None else round(path_length(res.path), 9))
        return out[0], out[1]

    alone = [solve(w) for w in cases]
    with ThreadPoolExecutor(max_workers=4) as pool:
        together = list(pool.map(solve, cases * 3))
    assert together == alone * 3


@pytest.mark.parametrize("method", ["jps", "astar", "flowing", "labels"])
def test_a_passed_deadline_stops_the_search_between_chunks(method: str) -> None:
    import time

    from caplan.errors import PlanningTimeout
    from caplan.search import search_labels

    occupancy = np.full((120, 120), 2**62, dtype=np.int64)
    occupancy[10:110, 60] = 0  # a wall to go round
    moves = moore_moves(False)
    past = time.monotonic() - 1.0
    with pytest.raises(PlanningTimeout):
        if method == "labels":
            search_labels(
                occupancy,
                moves,
                KernelHeuristic(H_ZERO),
                (0, 60),
                (119, 60),
                t0=0,
                max_time=10_000,
                deadline=past,
                budget=4,
            )
        else:
            search_cells(
                occupancy,
                moves,
                KernelHeuristic(H_ZERO),
                (0, 60),
                (119, 60),
                flowing=method == "flowing",
                max_time=10_000,
                deadline=past,
                budget=4,
                method="astar" if method == "flowing" else method,
            )  # type: ignore[arg-type]
    # Without a deadline the same chunked search finishes and finds the way round.
    out = search_cells(
        occupancy, moves, KernelHeuristic(H_ZERO), (0, 60), (119, 60), flowing=False, budget=4
    )
    assert out.path is not None and tuple(out.path[-1]) == (119, 60)


def test_a_free_octile_path_is_taken_without_a_search() -> None:
    walls = np.zeros((30, 40), dtype=np.bool_)
    out = run(walls, (2, 3), (37, 20), False, "jps")
    assert out.path is not None and out.expanded == 0
    assert path_length(out.path) == pytest.approx(17 * SQRT2 + 18)
    assert_valid(out.path, walls, (2, 3), (37, 20), False)
    # Block the diagonal-first way: the straight-first way is as short and still free.
    walls[10, 9] = True
    out = run(walls, (2, 3), (37, 20), False, "jps")
    assert out.path is not None and out.expanded == 0
    assert path_length(out.path) == pytest.approx(17 * SQRT2 + 18)
    assert_valid(out.path, walls, (2, 3), (37, 20), False)
    # Block both: a real search, same length as the reference.
    walls[3:18, 25] = True
    walls[12:28, 13] = True
    out = run(walls, (2, 3), (37, 20), False, "jps")
    expect = astar_static(walls.tolist(), (2, 3), (37, 20))
    assert out.path is not None and out.expanded > 0
    assert path_length(out.path) == pytest.approx(expect)
    # A pure diagonal and a pure straight run, and start == goal.
    for goal in ((12, 13), (2, 29), (2, 3)):
        clear = np.zeros((30, 40), dtype=np.bool_)
        out = run(clear, (2, 3), goal, True, "jps")
        assert out.path is not None and tuple(out.path[-1]) == goal
        assert path_length(out.path) == pytest.approx(
            astar_static(clear.tolist(), (2, 3), goal, corner_cutting=True)
        )

"""Margins (SPEC section 9): the max-margin search against two slow twins, min_margin against a
loop, and the scenario fields.

* ``descending`` - the obvious reading of "largest margin, then earliest arrival": for m from
  the top down, the earliest-arrival search on the shifted array T - m; the first m that finds
  a path is the answer.
* ``brute_best`` - no search at all: layers of (cell, t) with waits, straight from SPEC section 3
  with the rule t + m < T(c), for every m.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from reference import offsets_of
from test_exact_planners import scenarios

import caplan
from caplan.field import NEVER
from caplan.margin import max_margin_search, shift_field
from caplan.search import KernelHeuristic, Moves, search_cells
from caplan.verify import min_margin

PLANNERS = ("adaptive", "exact_time", "exact_length", "max_margin")
IntArray = np.ndarray[Any, np.dtype[np.int64]]
ZERO = KernelHeuristic(5)  # the zero heuristic: admissible for any cost


def cases(n: int) -> settings:
    return settings(
        max_examples=n,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )


def moves_of(spec: Any, corner_cutting: bool) -> Moves:
    offsets = np.asarray(offsets_of(spec), dtype=np.int64)
    diagonal = (np.abs(offsets[:, 0]) == 1) & (np.abs(offsets[:, 1]) == 1)
    return Moves(
        dx=np.ascontiguousarray(offsets[:, 0]),
        dy=np.ascontiguousarray(offsets[:, 1]),
        length=np.hypot(offsets[:, 0], offsets[:, 1]).astype(np.float64),
        check_corners=diagonal & (not corner_cutting),
    )


# -- the slow twins ---------------------------------------------------------------------------


def top_margin(field: IntArray) -> int:
    finite = field[(field > 0) & (field < NEVER)]
    return int(finite.max()) if finite.size else 0


def descending(
    field: IntArray, moves: Moves, start: Any, goal: Any, t0: int, max_time: int, required: int
) -> tuple[int | None, int] | None:
    """(margin or None for unbounded, arrival) by trying every m from the top down."""
    sx, sy = start
    top = max(top_margin(field), required)
    for m in range(top, required - 1, -1):
        if field[sy, sx] - t0 - 1 < m and field[sy, sx] < NEVER:
            continue
        out = search_cells(
            shift_field(field, m), moves, ZERO, start, goal, flowing=True, t0=t0, max_time=max_time
        )
        if out.path is not None:
            unbounded = m == top and min_margin(out.path.tolist(), field, True) is None
            return (None if unbounded else m), t0 + len(out.path) - 1
    return None


def brute_best(
    field: IntArray,
    offsets: list[tuple[int, int]],
    corner_cutting: bool,
    start: tuple[int, int],
    goal: tuple[int, int],
    max_time: int,
    required: int,
) -> tuple[int | None, int] | None:
    top = max(top_margin(field), required)
    for m in range(top, required - 1, -1):
        t = layered(field, offsets, corner_cutting, start, goal, max_time, m)
        if t is not None:
            return (None if m == top else m), t
    return None


def layered(
    field: IntArray,
    offsets: list[tuple[int, int]],
    corner_cutting: bool,
    start: tuple[int, int],
    goal: tuple[int, int],
    max_time: int,
    margin: int,
) -> int | None:
    """Earliest t at which a trajectory keeping ``margin`` (waits allowed) stands on goal."""
    height, width = field.shape

    def free(x: int, y: int, t: int) -> bool:
        return 0 <= x < width and 0 <= y < height and t + margin < field[y, x]

    def ok(p: tuple[int, int], q: tuple[int, int], t: int) -> bool:
        dx, dy = q[0] - p[0], q[1] - p[1]
        if not free(q[0], q[1], t + 1):
            return False
        if not corner_cutting and abs(dx) == 1 and abs(dy) == 1:
            return free(p[0] + dx, p[1], t + 1) and free(p[0], p[1] + dy, t + 1)
        return True

    if not free(start[0], start[1], 0):
        return None
    layer = {start}
    steps = [(0, 0), *offsets]
    for t in range(max_time + 1):
        if goal in layer:
            return t
        layer = {
            (p[0] + dx, p[1] + dy)
            for p in layer
            for dx, dy in steps
            if ok(p, (p[0] + dx, p[1] + dy), t)
        }
        if not layer:
            return None
    return None


# -- strategies -------------------------------------------------------------------------------


@st.composite
def fields(draw: st.DrawFn) -> tuple[IntArray, tuple[int, int], tuple[int, int]]:
    """A random occupancy-time array (walls 0, NEVER, small times) with a start and a goal."""
    width, height = draw(st.integers(1, 7)), draw(st.integers(1, 7))
    value = st.one_of(
        st.just(0), st.just(int(NEVER)), st.integers(1, 25), st.integers(1, 25), st.integers(1, 8)
    )
    cells = draw(st.lists(value, min_size=width * height, max_size=width * height))
    field = np.asarray(cells, dtype=np.int64).reshape(height, width)
    open_cells = [(x, y) for y in range(height) for x in range(width) if field[y, x] > 0]
    assume(open_cells)
    start = draw(st.sampled_from(open_cells))
    goal = draw(st.sampled_from(open_cells))
    return field, start, goal


robots = st.tuples(
    st.sampled_from(["moore", "von_neumann", {"name": "moore", "range": 2}]), st.booleans()
)


# -- the max-margin search --------------------------------------------------------------------


def check_answer(
    field: IntArray, moves: Moves, start: Any, goal: Any, t0: int, max_time: int, required: int
) -> tuple[int | None, int] | None:
    got = max_margin_search(
        field, moves, ZERO, start, goal, t0=t0, max_time=max_time, required=required
    )
    if got.path is None:
        return None
    path = got.path.tolist()
    assert path[0] == list(start) and path[-1] == list(goal)
    steps = {(int(dx), int(dy)) for dx, dy in moves.offsets}
    assert all((q[0] - p[0], q[1] - p[1]) in steps for p, q in itertools.pairwise(path))
    # The margin it claims is the path's own (on times from t0).
    own = min_margin(path, field, not bool(moves.check_corners.any()))
    assert (None if own is None else own - t0) == got.margin
    return got.margin, t0 + len(path) - 1


@cases(1500)
@given(fields(), robots, st.integers(0, 3), st.integers(1, 30), st.integers(0, 4))
def test_max_margin_equals_the_descending_twin(
    case: Any, robot: Any, t0: int, span: int, required: int
) -> None:
    field, start, goal = case
    moves = moves_of(*robot)
    max_time = t0 + span
    want = descending(field, moves, start, goal, t0, max_time, required)
    assert check_answer(field, moves, start, goal, t0, max_time, required) == want


@cases(400)
@given(fields(), robots, st.integers(1, 14), st.integers(0, 2))
def test_max_margin_equals_the_brute_force(case: Any, robot: Any, span: int, required: int) -> None:
    field, start, goal = case
    spec, cut = robot
    want = brute_best(field, offsets_of(spec), cut, start, goal, span, required)
    assert check_answer(field, moves_of(spec, cut), start, goal, 0, span, required) == want


@cases(150)
@given(scenarios(hazard=True), st.integers(0, 2))
def test_max_margin_on_scenario_fields(sc: dict[str, Any], required: int) -> None:
    field = caplan.occupancy_times(sc)
    robot = sc["robot"]
    moves = moves_of(robot.get("neighborhood", "moore"), bool(robot["corner_cutting"]))
    start, goal = tuple(sc["start"]), tuple(sc["goal"])
    max_time = sc["limits"]["max_time"]
    want = descending(field, moves, start, goal, 0, max_time, required)
    assert check_answer(field, moves, start, goal, 0, max_time, required) == want


def test_margin_examples() -> None:
    # A corridor: the fire reaches column x at t = 10 - x, the robot walks right from x = 0.
    field = np.array([[10, 9, 8, 7, 6, 5]], dtype=np.int64)
    moves = moves_of("von_neumann", False)
    got = max_margin_search(field, moves, ZERO, (0, 0), (5, 0))
    # At t the robot is on x = t: margin T - t - 1 = 10 - 2t - 1, least at the goal: -1 -> none.
    assert got.path is None
    field = np.array([[20, 19, 18, 17, 16, 15]], dtype=np.int64)
    got = max_margin_search(field, moves, ZERO, (0, 0), (5, 0))
    assert got.margin == 15 - 5 - 1 and got.path is not None and len(got.path) == 6
    got = max_margin_search(field, moves, ZERO, (0, 0), (5, 0), required=10)
    assert got.path is None
    # Nothing spreads: the margin is unbounded (None) and the path the earliest.
    free = np.full((3, 3), NEVER, dtype=np.int64)
    got = max_margin_search(free, moves_of("moore", False), ZERO, (0, 0), (2, 2))
    assert got.margin is None and got.path is not None and len(got.path) == 3


def test_a_detour_buys_margin() -> None:
    # Straight ahead passes a cell the fire takes at t = 3; around it, the margin is larger.
    field = np.full((3, 5), 100, dtype=np.int64)
    field[1, 2] = 3
    moves = moves_of("von_neumann", False)
    got = max_margin_search(field, moves, ZERO, (0, 1), (4, 1))
    assert got.path is not None
    assert [2, 1] not in got.path.tolist()
    # The earliest arrival (4 steps) passes (2, 1) at t = 2 with margin 0; the detour: 6 steps.
    assert len(got.path) == 7 and got.margin == 100 - 6 - 1


# -- min_margin -------------------------------------------------------------------------------


def loop_margin(traj: list[tuple[int, int]], field: IntArray, corner_cutting: bool) -> int | None:
    height, width = field.shape
    best: int | None = None

    def see(x: int, y: int, t: int) -> None:
        nonlocal best
        value = int(field[y, x]) if 0 <= x < width and 0 <= y < height else 0
        if value < NEVER:
            best = value - t - 1 if best is None else min(best, value - t - 1)

    for t, (x, y) in enumerate(traj):
        see(x, y, t)
        if t and not corner_cutting:
            px, py = traj[t - 1]
            if abs(x - px) == 1 and abs(y - py) == 1:
                see(x, py, t)
                see(px, y, t)
    return best


@cases(300)
@given(fields(), st.booleans(), st.data())
def test_min_margin_equals_the_loop(case: Any, cut: bool, data: st.DataObject) -> None:
    field, start, _ = case
    steps = [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)] + [(2, 1)]
    traj = [start]
    for _ in range(data.draw(st.integers(0, 12))):
        dx, dy = data.draw(st.sampled_from(steps))
        traj.append((traj[-1][0] + dx, traj[-1][1] + dy))
    assert min_margin(traj, field, cut) == loop_margin(traj, field, cut)


# -- the scenario field -----------------------------------------------------------------------


def test_margin_field_validation() -> None:
    base = {"grid": {"walls": ["...."]}, "start": [0, 0], "goal": [3, 0]}
    with pytest.raises(caplan.ScenarioError) as err:
        caplan.load_scenario({**base, "robot": {"margin": -1}})
    assert err.value.field == "robot.margin"
    with pytest.raises(caplan.ScenarioError) as err:
        caplan.load_scenario({**base, "robot": {"margin": 1.5}})
    assert err.value.field == "robot.margin"
    assert caplan.load_scenario(base).robot.margin == 0


def test_every_result_reports_min_margin() -> None:
    sc = {
        "grid": {"walls": ["......"]},
        "start": [0, 0],
        "goal": [5, 0],
        "obstacles": [{"cells": [[5, 0]], "rate": 0.1, "appears_at": 20}],
    }
    for name in PLANNERS:
        res = caplan.plan(sc, planner=name)
        assert res.status == "reached" and res.arrival_time == 5
        assert res.verified.min_margin == 20 - 5 - 1
    res = caplan.plan({**sc, "obstacles": []})
    assert res.verified.min_margin is None


# -- every planner keeps the margin -----------------------------------------------------------


@cases(150)
@given(scenarios(hazard=True), st.integers(0, 3), st.sampled_from(PLANNERS))
def test_every_planner_keeps_the_margin(sc: dict[str, Any], m: int, name: str) -> None:
    field = caplan.occupancy_times(sc)
    sx, sy = sc["start"]
    sc = {**sc, "robot": {**sc["robot"], "margin": m}, "planner": {"name": name}}
    if field[sy, sx] <= m:
        with pytest.raises(caplan.ScenarioError) as err:
            caplan.plan(sc)
        assert err.value.code == "START_OCCUPIED" and "margin" in err.value.message
        return
    res = caplan.plan(sc)
    v = res.verified
    assert v.min_margin == min_margin(res.trajectory, field, bool(sc["robot"]["corner_cutting"]))
    assert v.collision_free == (v.min_margin is None or v.min_margin >= 0)
    if res.status == "reached":
        assert v.min_margin is None or v.min_margin >= m
    robot = sc["robot"]
    moves = moves_of(robot.get("neighborhood", "moore"), bool(robot["corner_cutting"]))
    start, goal = tuple(sc["start"]), tuple(sc["goal"])
    max_time = sc["limits"]["max_time"]
    if name == "exact_time":  # the earliest arrival on T - m
        want = descending(field, moves, start, goal, 0, max_time, m)
        got = search_cells(
            shift_field(field, m), moves, ZERO, start, goal, flowing=True, max_time=max_time
        )
        assert (res.status == "reached") == (got.path is not None)
        if got.path is not None:
            assert res.arrival_time == len(got.path) - 1
        assert (want is None) == (got.path is None)
    if name == "max_margin":
        want = descending(field, moves, start, goal, 0, max_time, m)
        if want is None:
            assert res.status in ("no_path", "time_limit")
        else:
            assert res.status == "reached"
            assert (v.min_margin, res.arrival_time) == want


def test_max_margin_passes_the_planner_contract() -> None:
    from caplan.plugins.planners import MaxMargin

    from caplan.testing import check_planner

    statuses = check_planner(MaxMargin, cases=30, seed=3)  # raises ContractError on a breach
    assert "reached" in statuses and set(statuses) <= {"reached", "no_path", "time_limit"}

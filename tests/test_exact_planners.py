"""The exact planners equal a brute-force sweep over (cell, time); every planner is safe.

On random small scenarios:
* ``exact_time`` arrives exactly when the layered reachability sweep first reaches the goal, and
  gives up (``no_path`` / ``time_limit``) exactly when the sweep never gets there by max_time;
* ``exact_length`` finds the least length of the (cell, time) dynamic programme;
* every planner's trajectory (``adaptive`` with both step policies too) passes the independent
  checker of tests/reference.py and is no shorter / no earlier than the optimum;
* with surprise events, ``verified`` agrees with the checker on the true world, the robot never
  breaks what it was told from the start, and a collision can only happen when a surprise comes.
"""

from __future__ import annotations

import math
from typing import Any

from cases import cases
from hypothesis import assume, event, given
from hypothesis import strategies as st
from reference import (
    Timeline,
    check_trajectory,
    earliest_arrival,
    ever_arrives,
    least_length,
    offsets_of,
    trajectory_length,
)
from test_field import grid_shape, grids, hazards, neighborhoods

import caplan
from caplan.result import Result

PLANNERS = ("adaptive", "exact_time", "exact_length")


# -- strategies ------------------------------------------------------------------------------------


def cells(width: int, height: int) -> st.SearchStrategy[tuple[int, int]]:
    return st.tuples(st.integers(0, width - 1), st.integers(0, height - 1))


@st.composite
def obstacle(draw: st.DrawFn, width: int, height: int) -> dict[str, Any]:
    seed = draw(st.lists(cells(width, height), min_size=1, max_size=2, unique=True))
    # Slower than the field tests' rates, so that most small grids keep a way through.
    rate = draw(
        st.one_of(
            st.integers(5, 120).map(lambda n: n / 100), st.integers(1, 12).map(lambda n: n / 10)
        )
    )
    ob: dict[str, Any] = {"cells": [list(c) for c in seed], "rate": rate}
    if draw(st.booleans()):
        ob["neighborhood"] = draw(neighborhoods())
    if draw(st.integers(0, 3)) == 0:
        ob["appears_at"] = draw(st.integers(0, 6))
    if draw(st.integers(0, 3)) == 0:
        ob["max_extent"] = draw(st.integers(0, 3))
    if draw(st.integers(0, 3)) == 0:
        ob["through_walls"] = False
    return ob


@st.composite
def robots(draw: st.DrawFn) -> dict[str, Any]:
    name = draw(st.sampled_from(["moore", "von_neumann", "moore", "von_neumann", "custom"]))
    rng = draw(st.sampled_from([1, 1, 1, 2]))
    hood: Any = name if rng == 1 else {"name": name, "range": rng}
    if name == "custom":  # any moves, asymmetric ones too (a knight, a one-way robot)
        offsets = draw(
            st.lists(
                st.tuples(st.integers(-2, 2), st.integers(-2, 2)).filter(lambda o: o != (0, 0)),
                min_size=2,
                max_size=8,
                unique=True,
            )
        )
        hood = {"name": "custom", "offsets": [list(o) for o in offsets]}
    return {"neighborhood": hood, "corner_cutting": draw(st.booleans())}


@st.composite
def scenarios(draw: st.DrawFn, *, events: bool = False, hazard: bool = False) -> dict[str, Any]:
    grid = draw(grids(max_side=9, min_side=4))
    width, height = grid_shape(grid)
    sc: dict[str, Any] = {
        "grid": grid,
        "obstacles": draw(st.lists(obstacle(width, height), min_size=0, max_size=3)),
        "robot": draw(robots()),
        "limits": {"max_time": draw(st.integers(4, 40))},
    }
    if hazard and draw(st.booleans()):
        sc["hazards"] = [draw(hazards(width, height))]
    known0 = Timeline(sc, include_events=False).at(0)
    free = [(x, y) for y in range(height) for x in range(width) if not known0[y][x]]
    assume(len(free) >= 2)
    start = draw(st.sampled_from(free))
    goal = draw(st.sampled_from([c for c in free if c != start] or free))
    sc["start"], sc["goal"] = list(start), list(goal)
    if events:
        max_time = sc["limits"]["max_time"]
        evs: list[dict[str, Any]] = []
        for _ in range(draw(st.integers(1, 3))):
            at = draw(st.integers(0, min(12, max_time)))
            if draw(st.integers(0, 3)) > 0:
                evs.append(
                    {"at": at, "type": "add_obstacle", "obstacle": draw(obstacle(width, height))}
                )
            else:
                evs.append(
                    {"at": at, "type": "move_goal", "goal": list(draw(st.sampled_from(free)))}
                )
        for ev in evs:
            ev.get("obstacle", {}).pop("appears_at", None)
        sc["events"] = evs
    return sc


def planner_specs(name: str) -> st.SearchStrategy[dict[str, Any]]:
    heuristics = [None, "zero"] + (["euclidean"] if name != "exact_time" else [])
    base = st.fixed_dictionaries(
        {"name": st.just(name), "heuristic": st.sampled_from(heuristics)}
    ).map(lambda d: {k: v for k, v in d.items() if v is not None})
    if name != "adaptive":
        return base
    policy = st.one_of(
        st.just("paper"),
        st.integers(1, 6).map(lambda k: {"name": "fixed", "steps": k}),
    )
    return st.tuples(base, policy).map(lambda bp: {**bp[0], "step_policy": bp[1]})


# -- helpers ---------------------------------------------------------------------------------------


def robot_of(sc: dict[str, Any]) -> tuple[list[tuple[int, int]], bool]:
    robot = sc.get("robot", {})
    return offsets_of(robot.get("neighborhood", "moore")), bool(robot.get("corner_cutting"))


def plan(sc: dict[str, Any], spec: dict[str, Any]) -> Result:
    res = caplan.plan({**sc, "planner": spec})
    event(f"{spec['name']}: {res.status}")
    return res


def assert_consistent(sc: dict[str, Any], res: Result) -> None:
    """What holds of every result: shape, length, arrival, end at the goal."""
    traj = res.trajectory
    assert traj[0] == tuple(sc["start"])
    assert math.isclose(res.path_length, trajectory_length(traj), rel_tol=1e-9, abs_tol=1e-12)
    assert len(traj) - 1 <= sc["limits"]["max_time"]
    if res.status == "reached":
        assert res.arrival_time == len(traj) - 1
    else:
        assert res.arrival_time is None
    executed = sum(iv.executed for iv in res.intervals)
    assert executed == len(traj) - 1, (executed, len(traj))
    t = 0
    for iv in res.intervals:  # each interval starts where the last one's execution ended
        assert iv.start_time == t
        if iv.plan:
            assert iv.plan[0] == traj[t]
            assert list(traj[t : t + iv.executed + 1]) == list(iv.plan[: iv.executed + 1])
        t += iv.executed


def assert_safe(sc: dict[str, Any], res: Result) -> None:
    bad = check_trajectory(sc, res.trajectory)
    assert bad is None, (bad, res.trajectory)
    assert res.verified.collision_free and res.verified.first_collision is None
    assert res.status != "collision"


def goal_reached_first_time(sc: dict[str, Any], res: Result) -> None:
    if res.status == "reached":
        goal = tuple(sc["goal"])
        assert res.trajectory[-1] == goal
        assert goal not in res.trajectory[:-1]


# -- the properties --------------------------------------------------------------------------------


@cases(500)
@given(scenarios(hazard=True), st.data())
def test_exact_time_is_the_earliest_arrival(sc: dict[str, Any], data: st.DataObject) -> None:
    res = plan(sc, data.draw(planner_specs("exact_time")))
    moves, cut = robot_of(sc)
    tl = Timeline(sc)
    start, goal = tuple(sc["start"]), tuple(sc["goal"])
    max_time = sc["limits"]["max_time"]
    best = earliest_arrival(tl, start, goal, moves, cut, max_time)
    assert_consistent(sc, res)
    if best is None:
        assert res.status in ("no_path", "time_limit"), res
        if res.status == "no_path":  # no path at all, not merely none in time
            assert not ever_arrives(tl, start, goal, moves, cut, max_time)
    else:
        assert res.status == "reached", (res.status, best)
        assert res.arrival_time == best
        assert_safe(sc, res)
        goal_reached_first_time(sc, res)


@cases(500)
@given(scenarios(hazard=True), st.data())
def test_exact_length_is_the_least_length(sc: dict[str, Any], data: st.DataObject) -> None:
    res = plan(sc, data.draw(planner_specs("exact_length")))
    moves, cut = robot_of(sc)
    tl = Timeline(sc)
    start, goal = tuple(sc["start"]), tuple(sc["goal"])
    max_time = sc["limits"]["max_time"]
    best = least_length(tl, start, goal, moves, cut, max_time)
    assert_consistent(sc, res)
    if best is None:
        assert res.status in ("no_path", "time_limit"), res
        if res.status == "no_path":
            assert not ever_arrives(tl, start, goal, moves, cut, max_time)
    else:
        assert res.status == "reached", (res.status, best)
        assert math.isclose(res.path_length, best[0], rel_tol=1e-9, abs_tol=1e-12), (
            res.path_length,
            best,
        )
        assert_safe(sc, res)
        goal_reached_first_time(sc, res)


@cases(400)
@given(scenarios(hazard=True), st.sampled_from(PLANNERS), st.data())
def test_every_planner_is_safe(sc: dict[str, Any], name: str, data: st.DataObject) -> None:
    res = plan(sc, data.draw(planner_specs(name)))
    assert_consistent(sc, res)
    assert_safe(sc, res)
    goal_reached_first_time(sc, res)
    if res.status == "reached":  # no planner beats the optimum
        moves, cut = robot_of(sc)
        tl = Timeline(sc)
        start, goal = tuple(sc["start"]), tuple(sc["goal"])
        max_time = sc["limits"]["max_time"]
        earliest = earliest_arrival(tl, start, goal, moves, cut, max_time)
        least = least_length(tl, start, goal, moves, cut, max_time)
        assert earliest is not None and least is not None
        assert res.arrival_time is not None and res.arrival_time >= earliest
        assert res.path_length >= least[0] - 1e-9


@cases(400)
@given(scenarios(events=True), st.sampled_from(PLANNERS), st.data())
def test_verified_agrees_with_the_checker_under_surprises(
    sc: dict[str, Any], name: str, data: st.DataObject
) -> None:
    res = plan(sc, data.draw(planner_specs(name)))
    assert_consistent(sc, res)
    truth = check_trajectory(sc, res.trajectory)
    assert truth is None or truth.kind in ("occupied", "corner"), truth
    assert res.verified.collision_free == (truth is None), (res.verified, truth)
    if truth is not None:
        hit = res.verified.first_collision
        assert hit is not None
        assert hit.time == truth.time and hit.cell in truth.cells, (hit, truth)
        assert res.status == "collision"
        assert hit.time == len(res.trajectory) - 1  # the run stops at the collision
        # Only a surprise can hit the robot, and only at the moment it is learnt.
        assert hit.time in {ev["at"] for ev in sc["events"] if ev["type"] == "add_obstacle"}
    else:
        assert res.status != "collision"
    # What the planner knew from t = 0 it always respected.
    assert check_trajectory(sc, res.trajectory, include_events=False) is None
    if res.status == "reached":
        moved = sorted(  # stable: moves at the same time keep their order
            ((ev["at"], tuple(ev["goal"])) for ev in sc["events"] if ev["type"] == "move_goal"),
            key=lambda ag: ag[0],
        )
        goals = [(0, tuple(sc["goal"])), *moved]
        t_end = len(res.trajectory) - 1
        current = [g for at, g in goals if at <= t_end][-1]
        assert res.trajectory[-1] == current


@cases(200)
@given(scenarios(), st.sampled_from(PLANNERS), st.data())
def test_a_surprise_landing_on_the_robot_is_a_collision(
    sc: dict[str, Any], name: str, data: st.DataObject
) -> None:
    spec = data.draw(planner_specs(name))
    calm = plan(sc, spec)
    assume(len(calm.trajectory) >= 2)
    at = data.draw(st.integers(1, len(calm.trajectory) - 1))
    where = calm.trajectory[at]
    side = False
    if at >= 1 and not sc["robot"]["corner_cutting"]:
        (px, py), (x, y) = calm.trajectory[at - 1], where
        if abs(x - px) == 1 and abs(y - py) == 1 and data.draw(st.booleans()):
            where, side = (x, py), True  # hit the corner the robot cuts past instead
    surprise = {"at": at, "type": "add_obstacle", "obstacle": {"cells": [list(where)], "rate": 0.5}}
    res = plan({**sc, "events": [surprise]}, spec)
    assert res.status == "collision", (res.status, calm.trajectory, at, side)
    assert res.trajectory == calm.trajectory[: at + 1]
    hit = res.verified.first_collision
    assert not res.verified.collision_free and hit is not None
    assert (hit.time, hit.cell) == (at, where)
    assert res.arrival_time is None


@cases(250)
@given(
    scenarios(events=True, hazard=True), st.sampled_from(["exact_time", "exact_length"]), st.data()
)
def test_exact_planners_replan_optimally_at_events(
    sc: dict[str, Any], name: str, data: st.DataObject
) -> None:
    """The last plan, made at the last event learnt, is optimal for what was known then."""
    res = plan(sc, data.draw(planner_specs(name)))
    assume(res.status != "collision" and res.intervals)  # (no plan: at the goal at t = 0)
    last = res.intervals[-1]
    s = last.start_time
    goal = tuple(sc["goal"])
    for ev in sorted(sc["events"], key=lambda e: e["at"]):
        if ev["type"] == "move_goal" and ev["at"] <= s:
            goal = tuple(ev["goal"])
    here = res.trajectory[s]
    assert last.plan[:1] in ([], [here])
    moves, cut = robot_of(sc)
    known = Timeline(sc, include_events=s)  # what the planner had been told by time s
    max_time = sc["limits"]["max_time"]
    if res.status == "reached":
        assume(res.trajectory[-1] == goal)  # else the goal was moved onto the robot
        if name == "exact_time":
            best = earliest_arrival(known, here, goal, moves, cut, max_time, t0=s)
            assert best == res.arrival_time, (best, res.arrival_time, s)
        else:
            least = least_length(known, here, goal, moves, cut, max_time, t0=s)
            assert least is not None
            rest = trajectory_length(res.trajectory[s:])
            assert math.isclose(rest, least[0], rel_tol=1e-9, abs_tol=1e-12), (rest, least, s)
    elif len(res.trajectory) - 1 < max_time:  # (else time ran out on the way, mid-plan)
        assert last.plan == []
        assert earliest_arrival(known, here, goal, moves, cut, max_time, t0=s) is None

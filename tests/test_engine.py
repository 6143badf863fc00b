"""The replanning loop on hand-made cases: events, outcomes, intervals, the step policies."""

from __future__ import annotations

from typing import Any

import pytest
from reference import check_trajectory, trajectory_length

import caplan
from caplan.result import Interval, Result

PLANNERS = ("adaptive", "exact_time", "exact_length")


def open_grid(width: int, height: int) -> dict[str, Any]:
    return {"walls": ["." * width for _ in range(height)]}


def run(sc: dict[str, Any], planner: str | None = None, **spec: Any) -> Result:
    if spec:
        sc = {**sc, "planner": {"name": planner or "adaptive", **spec}}
        planner = None
    return caplan.plan(sc, planner=planner)


def executed_positions(res: Result) -> list[tuple[int, int]]:
    """The trajectory rebuilt from the intervals alone."""
    out = [res.trajectory[0]]
    for iv in res.intervals:
        out.extend(iv.plan[1 : iv.executed + 1])
    return out


def assert_intervals_add_up(res: Result) -> None:
    assert executed_positions(res) == res.trajectory
    t = 0
    for iv in res.intervals:
        assert iv.start_time == t
        t += iv.executed
    assert res.stats.replans == max(0, len(res.intervals) - 1)
    assert res.stats.expanded == sum(iv.expanded for iv in res.intervals)


# -- outcomes ---------------------------------------------------------------------------------


@pytest.mark.parametrize("planner", PLANNERS)
def test_start_equal_to_goal_arrives_at_zero(planner: str) -> None:
    res = run({"grid": open_grid(3, 3), "start": [1, 1], "goal": [1, 1]}, planner)
    assert res.status == "reached" and res.arrival_time == 0
    assert res.trajectory == [(1, 1)] and res.path_length == 0.0
    assert res.verified.collision_free


@pytest.mark.parametrize("planner", PLANNERS)
def test_open_grid_straight_run(planner: str) -> None:
    res = run({"grid": open_grid(8, 3), "start": [0, 1], "goal": [7, 1]}, planner)
    assert res.status == "reached" and res.arrival_time == 7 and res.path_length == 7.0
    assert res.planner == planner
    assert_intervals_add_up(res)
    dumped = res.model_dump(mode="json")
    assert dumped["trajectory"][0] == [0, 1] and dumped["status"] == "reached"
    assert set(dumped) >= {
        "status",
        "arrival_time",
        "path_length",
        "trajectory",
        "intervals",
        "verified",
        "stats",
    }


WALLED_IN = {
    # The goal sits in a room whose door an obstacle closes at t = 2.
    "grid": {"walls": ["......@...", "......@...", ".........."]},
    "start": [0, 0],
    "goal": [9, 0],
    "obstacles": [{"cells": [[6, 2]], "rate": 1, "appears_at": 2, "max_extent": 0}],
}


@pytest.mark.parametrize("planner", PLANNERS)
def test_no_path_from_the_start(planner: str) -> None:
    res = run(WALLED_IN, planner)
    assert res.status == "no_path" and res.arrival_time is None
    if planner != "adaptive":  # the exact planners see it at once; adaptive only on its way
        assert res.trajectory == [(0, 0)]
    assert res.trajectory[0] == (0, 0) and res.verified.collision_free
    assert_intervals_add_up(res)
    assert res.intervals[-1].plan == [] and res.intervals[-1].executed == 0
    assert res.message and "no safe path" in res.message


@pytest.mark.parametrize("planner", PLANNERS)
def test_no_path_keeps_the_trajectory_so_far(planner: str) -> None:
    # The door is open; at t = 3 a surprise closes it for good while the robot is on its way.
    sc = {
        "grid": {"walls": ["...........@...", "...........@...", "..............."]},
        "start": [0, 2],
        "goal": [14, 0],
        "events": [
            {
                "at": 3,
                "type": "add_obstacle",
                "obstacle": {"cells": [[11, 2]], "rate": 1, "max_extent": 0},
            }
        ],
    }
    res = run(sc, planner)
    assert res.status == "no_path", res
    assert len(res.trajectory) == 4  # positions at t = 0..3, where it learnt it is shut out
    assert res.trajectory[0] == (0, 2) and res.trajectory[-1] != (0, 2)
    last = res.intervals[-1]
    assert last.start_time == 3 and last.plan == [] and last.executed == 0
    assert res.verified.collision_free
    assert_intervals_add_up(res)


@pytest.mark.parametrize("planner", PLANNERS)
def test_time_limit(planner: str) -> None:
    sc = {"grid": open_grid(12, 1), "start": [0, 0], "goal": [11, 0], "limits": {"max_time": 5}}
    res = run(sc, planner)
    assert res.status == "time_limit" and res.arrival_time is None
    assert len(res.trajectory) - 1 <= 5
    assert res.verified.collision_free
    sc["limits"]["max_time"] = 11
    assert run(sc, planner).arrival_time == 11


@pytest.mark.parametrize("planner", PLANNERS)
def test_surprise_on_the_robot_is_a_collision(planner: str) -> None:
    sc = {
        "grid": open_grid(8, 1),
        "start": [0, 0],
        "goal": [7, 0],
        "events": [
            {
                "at": 3,
                "type": "add_obstacle",
                "obstacle": {"id": "gas", "cells": [[3, 0]], "rate": 0.5},
            }
        ],
    }
    res = run(sc, planner)
    assert res.status == "collision" and res.arrival_time is None
    assert res.trajectory == [(0, 0), (1, 0), (2, 0), (3, 0)]
    assert not res.verified.collision_free
    hit = res.verified.first_collision
    assert hit is not None and (hit.time, hit.cell) == (3, (3, 0))
    assert res.message and "surprise" in res.message


@pytest.mark.parametrize("planner", PLANNERS)
def test_surprise_at_t0_on_the_start_is_a_collision(planner: str) -> None:
    sc = {
        "grid": open_grid(5, 1),
        "start": [0, 0],
        "goal": [4, 0],
        "events": [{"at": 0, "type": "add_obstacle", "obstacle": {"cells": [[0, 0]], "rate": 0.1}}],
    }
    res = run(sc, planner)
    assert res.status == "collision" and res.trajectory == [(0, 0)]
    hit = res.verified.first_collision
    assert hit is not None and (hit.time, hit.cell) == (0, (0, 0))
    sc["goal"] = [0, 0]  # even when it is already at the goal
    assert run(sc, planner).status == "collision"


def test_surprise_on_a_cut_corner_is_a_collision() -> None:
    sc = {
        "grid": open_grid(4, 4),
        "start": [0, 0],
        "goal": [3, 3],
        "events": [{"at": 1, "type": "add_obstacle", "obstacle": {"cells": [[1, 0]], "rate": 0.1}}],
    }
    res = run(sc, "exact_time")
    assert res.trajectory[:2] == [(0, 0), (1, 1)]
    assert res.status == "collision"
    hit = res.verified.first_collision
    assert hit is not None and (hit.time, hit.cell) == (1, (1, 0))
    sc["robot"] = {"corner_cutting": True}
    assert run(sc, "exact_time").status == "reached"


# -- events -----------------------------------------------------------------------------------


@pytest.mark.parametrize("planner", PLANNERS)
def test_added_obstacle_is_learnt_at_its_time(planner: str) -> None:
    # Without the surprise the robot runs straight along row 1; the wall it learns of at t = 2
    # stands ahead on that row, so from t = 2 it has to go round.
    sc = {"grid": open_grid(12, 3), "start": [0, 1], "goal": [11, 1]}
    calm = run(sc, planner)
    assert calm.trajectory == [(x, 1) for x in range(12)]
    sc["events"] = [
        {
            "at": 2,
            "type": "add_obstacle",
            "obstacle": {"id": "wall", "cells": [[6, 1]], "rate": 1, "max_extent": 0},
        }
    ]
    res = run(sc, planner)
    assert res.status == "reached" and res.verified.collision_free
    assert res.trajectory[:3] == calm.trajectory[:3]  # nothing known of it before t = 2
    assert (6, 1) not in res.trajectory
    starts = [iv.start_time for iv in res.intervals]
    assert 2 in starts  # a replan exactly when it is learnt
    learnt = next(iv for iv in res.intervals if iv.start_time == 2)
    assert (6, 1) not in learnt.plan
    before = [iv for iv in res.intervals if iv.start_time < 2]
    assert all(iv.start_time + iv.executed <= 2 for iv in before)
    if planner != "adaptive":
        assert "wall" in learnt.obstacles_considered
        assert all("wall" not in iv.obstacles_considered for iv in before)
    assert_intervals_add_up(res)


@pytest.mark.parametrize("planner", PLANNERS)
def test_move_goal(planner: str) -> None:
    sc = {
        "grid": open_grid(10, 10),
        "start": [0, 0],
        "goal": [9, 0],
        "events": [{"at": 3, "type": "move_goal", "goal": [3, 9]}],
    }
    res = run(sc, planner)
    assert res.status == "reached"
    assert res.trajectory[3] == (3, 0)
    assert res.trajectory[-1] == (3, 9) and res.arrival_time == 12
    assert 3 in [iv.start_time for iv in res.intervals]
    assert_intervals_add_up(res)


def test_goal_moved_onto_the_robot_is_reached_at_once() -> None:
    sc = {
        "grid": open_grid(10, 1),
        "start": [0, 0],
        "goal": [9, 0],
        "events": [{"at": 4, "type": "move_goal", "goal": [4, 0]}],
    }
    for planner in PLANNERS:
        res = run(sc, planner)
        assert res.status == "reached" and res.arrival_time == 4 and res.trajectory[-1] == (4, 0)


def test_passing_a_later_goal_early_does_not_count() -> None:
    # The robot crosses (2, 0) at t = 2; that cell becomes the goal at t = 5, so it turns back.
    sc = {
        "grid": open_grid(10, 1),
        "start": [0, 0],
        "goal": [9, 0],
        "events": [{"at": 5, "type": "move_goal", "goal": [2, 0]}],
    }
    res = run(sc, "exact_time")
    assert res.status == "reached" and res.arrival_time == 8 and res.trajectory[-1] == (2, 0)


def test_known_obstacle_appearing_later_is_avoided_in_advance() -> None:
    sc = {
        "grid": open_grid(9, 3),
        "start": [0, 1],
        "goal": [8, 1],
        "obstacles": [{"cells": [[5, 0], [5, 1], [5, 2]], "rate": 0.5, "appears_at": 4}],
    }
    for planner in ("exact_time", "exact_length"):
        res = run(sc, planner)
        # Row x = 5 closes at t = 4 for good: the robot must pass it by t = 3. It cannot
        # (x = 5 is 5 moves away), so there is no way through.
        assert res.status == "no_path"
    sc["obstacles"][0]["appears_at"] = 6
    for planner in PLANNERS:
        res = run(sc, planner)
        assert res.status == "reached" and res.verified.collision_free
        assert check_trajectory(sc, res.trajectory) is None


# -- intervals and step policies ------------------------------------------------------------


def test_fixed_step_policy_replans_every_k_steps() -> None:
    sc = {
        "grid": open_grid(20, 9),
        "start": [0, 8],
        "goal": [19, 8],
        "obstacles": [{"cells": [[10, 0]], "rate": 0.2}],
    }
    res = run(sc, "adaptive", step_policy={"name": "fixed", "steps": 4})
    assert res.status == "reached"
    for iv in res.intervals:
        assert iv.step == 4 and iv.horizon == iv.start_time + 4
    assert [iv.start_time for iv in res.intervals] == list(range(0, res.arrival_time or 0, 4))
    assert all(iv.executed == 4 for iv in res.intervals[:-1])
    assert_intervals_add_up(res)
    assert trajectory_length(res.trajectory) == pytest.approx(res.path_length)


def test_fixed_step_policy_is_cut_by_max_time_and_events() -> None:
    sc = {
        "grid": open_grid(30, 1),
        "start": [0, 0],
        "goal": [29, 0],
        "limits": {"max_time": 10},
        "events": [{"at": 3, "type": "move_goal", "goal": [29, 0]}],
    }
    res = run(sc, "adaptive", step_policy={"name": "fixed", "steps": 7})
    assert res.status == "time_limit"
    assert [iv.start_time for iv in res.intervals] == [0, 3]
    assert [iv.executed for iv in res.intervals] == [3, 7]
    assert res.intervals[1].horizon <= 10


def test_adaptive_predicts_at_the_horizon() -> None:
    # Every planned cell is free at the interval's horizon (the map predicted at t + Ts).
    sc = {
        "grid": open_grid(25, 12),
        "start": [0, 6],
        "goal": [24, 6],
        "obstacles": [{"cells": [[8, 3]], "rate": 0.15}, {"cells": [[16, 9]], "rate": 0.1}],
    }
    res = run(sc, "adaptive")
    assert res.status == "reached"
    for iv in res.intervals:
        occupied = caplan.predict(sc, iv.horizon)
        assert all(not occupied[y, x] for x, y in iv.plan[1:]), iv
        assert iv.step >= 1 and iv.horizon == iv.start_time + iv.step
    assert_intervals_add_up(res)


def first(res: Result) -> Interval:
    return res.intervals[0]


def test_paper_policy_ignores_pairs_whose_segment_misses_the_path() -> None:
    # The robot's path is row 4 from x = 0 to x = 10. B (below) and C (above) are joined by a
    # segment through the path; A lies beyond the goal and its segments to B and C miss it.
    sc = {
        "grid": open_grid(20, 9),
        "start": [0, 4],
        "goal": [10, 4],
        "obstacles": [
            {"id": "A", "cells": [[15, 2]], "rate": 0.1},
            {"id": "B", "cells": [[5, 8]], "rate": 0.1},
            {"id": "C", "cells": [[5, 0]], "rate": 0.1},
        ],
    }
    drop = {"name": "paper", "reduction1": "obstacles"}
    res = run(sc, "adaptive", step_policy=drop)
    assert res.status == "reached"
    assert sorted(first(res).obstacles_considered) == ["B", "C"]
    # The default reading keeps Vr for every obstacle: A counts through it.
    assert sorted(first(run(sc, "adaptive")).obstacles_considered) == ["A", "B", "C"]
    # Moved so that A-B crosses the path too, A counts in both readings.
    sc["obstacles"][0]["cells"] = [[8, 0]]
    res = run(sc, "adaptive", step_policy=drop)
    assert sorted(first(res).obstacles_considered) == ["A", "B", "C"]


def test_paper_policy_drops_a_swallowed_obstacle() -> None:
    # "big" is a 5x5 block at rate 0.1; "small", slower, sits inside it and is dropped. "far",
    # across the robot's path (row 10), makes the pairs with it cross that path.
    block = [[x, y] for x in range(22, 27) for y in range(2, 7)]
    sc = {
        "grid": open_grid(30, 16),
        "start": [0, 10],
        "goal": [29, 10],
        "obstacles": [
            {"id": "big", "cells": block, "rate": 0.1},
            {"id": "small", "cells": [[24, 4]], "rate": 0.05},
            {"id": "far", "cells": [[24, 15]], "rate": 0.05},
        ],
    }
    res = run(sc, "adaptive")
    assert res.status == "reached"
    assert first(res).plan == [(x, 10) for x in range(30)]
    assert sorted(first(res).obstacles_considered) == ["big", "far"]
    # Faster than the block, the small one is not swallowed.
    sc["obstacles"][1]["rate"] = 0.2
    assert sorted(first(run(sc, "adaptive")).obstacles_considered) == ["big", "far", "small"]


def test_paper_policy_step_is_half_the_gap_over_the_front_speed() -> None:
    # One obstacle 10 cells from the robot at rate 0.5, von Neumann (a step reaches 1 cell):
    # Vr = (10 / 2) / 0.5 = 10, less than the 20 steps the goal is away, so Ts = 10
    # (distance / speed, not distance * rate).
    sc = {
        "grid": open_grid(41, 21),
        "start": [0, 10],
        "goal": [20, 10],
        "obstacles": [{"id": "o", "cells": [[0, 0]], "rate": 0.5, "neighborhood": "von_neumann"}],
    }
    res = run(sc, "adaptive")
    assert first(res).step == 10 and first(res).obstacles_considered == ["o"]
    # Moore: a step reaches sqrt(2) cells, the front moves 0.5 * sqrt(2) a step: Ts = 7.
    sc["obstacles"][0]["neighborhood"] = "moore"
    assert first(run(sc, "adaptive")).step == 7
    # Nothing near: Ts is bounded by the moves to the goal.
    sc["obstacles"][0]["cells"] = [[40, 0]]
    assert first(run(sc, "adaptive")).step == 20

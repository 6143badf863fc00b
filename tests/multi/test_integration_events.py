"""Fleets at surprises, at their limits, and refused with the field named."""

from __future__ import annotations

from typing import Any

import pytest

import caplan
from caplan.errors import LimitExceeded, ScenarioError
from caplan.limits import InputLimits
from caplan.result import Interval

ROOM = ["........", "........", "........", "........", "........"]


def fleet(**extra: Any) -> dict[str, Any]:
    scenario: dict[str, Any] = {
        "grid": {"walls": ROOM},
        "agents": [
            {"id": "a", "start": [0, 0], "goal": [7, 0]},
            {"id": "b", "start": [0, 4], "goal": [7, 4]},
            {"id": "c", "start": [0, 2], "goal": [1, 2]},
        ],
    }
    scenario.update(extra)
    return scenario


SURPRISE = {
    "at": 3,
    "type": "add_obstacle",
    "obstacle": {"id": "fire", "cells": [[5, 0]], "rate": 0.5, "neighborhood": "von_neumann"},
}


@pytest.mark.parametrize("planner", ["prioritized", "cbs"])
@pytest.mark.parametrize("at_goal", ["leave", "stay"])
def test_a_surprise_replans_every_moving_agent_from_where_it_stands(
    planner: str, at_goal: str
) -> None:
    seen: list[Interval] = []
    scenario = fleet(events=[SURPRISE], planner={"name": planner}, multi={"at_goal": at_goal})
    result = caplan.plan(scenario, on_interval=seen.append)
    assert [i.start_time for i in result.intervals] == [0, 3]
    assert seen == result.intervals
    first, second = result.intervals
    assert first.executed == 3 and first.plan == [] and first.plans is not None
    assert second.plans is not None
    # c arrived at t = 1: not planned again; a and b planned from their cells at t = 3.
    assert set(first.plans) == {"a", "b", "c"} and set(second.plans) == {"a", "b"}
    by_id = {a.id: a for a in result.agents or []}
    for name in ("a", "b"):
        trajectory = by_id[name].trajectory
        assert trajectory[:4] == first.plans[name][:4]  # what was executed is kept
        assert second.plans[name][0] == trajectory[3]
    assert by_id["c"].arrival_time == 1 and by_id["c"].goal == (1, 2)
    assert "fire" in second.obstacles_considered and "fire" not in first.obstacles_considered
    # The fire (T = 3 + 2 d) closes a's way to its goal [7, 0] before a can arrive: a ends
    # with no path (or is reached by the fire); b goes on below it.
    assert by_id["b"].status == "reached"
    assert by_id["a"].status in {"no_path", "collision"}
    assert result.status == by_id["a"].status
    assert result.verified.agent_conflicts == []
    assert result.sum_of_costs == sum(
        a.arrival_time for a in result.agents or [] if a.arrival_time is not None
    )


def test_with_stay_an_arrived_agent_is_kept_clear_of_after_a_replan() -> None:
    # A corridor: c parks on [3, 0] early; a must pass it and cannot.
    scenario = {
        "grid": {"walls": ["......", "@@@@@."]},
        "agents": [
            {"id": "c", "start": [2, 0], "goal": [3, 0]},
            {"id": "a", "start": [0, 0], "goal": [5, 1]},
        ],
        "multi": {"at_goal": "stay"},
        "events": [{"at": 2, "type": "add_obstacle", "obstacle": {"cells": [[0, 1]], "rate": 1}}],
    }
    result = caplan.plan(scenario)
    by_id = {a.id: a for a in result.agents or []}
    assert by_id["c"].status == "reached" and by_id["c"].arrival_time == 1
    assert by_id["a"].status == "no_path"  # the parked agent blocks the only way
    assert result.verified.agent_conflicts == []
    scenario["multi"] = {"at_goal": "leave"}
    result = caplan.plan(scenario)
    assert result.status == "reached"  # with leave, c went through its exit


def test_the_top_level_fields_of_a_fleet_result() -> None:
    result = caplan.plan(fleet())
    agents = result.agents or []
    assert result.status == "reached" and result.trajectory == []
    assert result.makespan == max(a.arrival_time or 0 for a in agents) == result.arrival_time
    assert result.path_length == pytest.approx(sum(a.path_length for a in agents))
    assert result.planner == "prioritized"  # the default with agents
    assert result.verified.agent_conflicts == [] and result.verified.collision_free
    assert all(a.verified is not None and a.verified.collision_free for a in agents)
    dumped = result.model_dump(mode="json")
    assert dumped["agents"][0]["trajectory"][0] == [0, 0]
    single = caplan.plan({"grid": {"walls": ROOM}, "start": [0, 0], "goal": [3, 0]})
    assert single.agents is None and single.verified.agent_conflicts is None


def test_a_cut_search_is_time_limit() -> None:
    swap = {
        "grid": {"walls": ["....", "@.@@"]},
        "agents": [
            {"id": "a", "start": [0, 0], "goal": [3, 0]},
            {"id": "b", "start": [3, 0], "goal": [0, 0]},
        ],
        "planner": {"name": "cbs"},
        "limits": {"max_expansions": 3},
    }
    result = caplan.plan(swap)
    assert result.status == "time_limit"
    assert result.message is not None and "max_expansions" in result.message
    swap["limits"] = {}
    solved = caplan.plan(swap)
    assert solved.status == "reached" and solved.verified.agent_conflicts == []


def _refused(scenario: dict[str, Any], **kwargs: Any) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        caplan.plan(scenario, **kwargs)
    return info.value


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"start": [0, 0]}, "agents"),
        ({"agents": None}, "start"),
        ({"planner": {"name": "adaptive"}}, "planner.name"),
        ({"planner": {"name": "exact_time"}}, "planner.name"),
        ({"events": [{"at": 1, "type": "move_goal", "goal": [1, 1]}]}, "events[0]"),
        ({"limits": {"max_expansions": 0}}, "limits.max_expansions"),
        ({"multi": {"at_goal": "park"}}, "multi.at_goal"),
        ({"multi": {"order": "random"}}, "multi.order"),
    ],
)
def test_bad_fleets_are_refused_naming_the_field(change: dict[str, Any], field: str) -> None:
    scenario = fleet()
    scenario.update(change)
    if scenario.get("agents") is None:
        scenario.pop("agents")
    assert _refused(scenario).field == field


@pytest.mark.parametrize(
    ("agents", "field", "code"),
    [
        ([{"start": [9, 0], "goal": [1, 1]}], "agents[0].start", "OUTSIDE_GRID"),
        ([{"start": [0, 0], "goal": [[1, 1], [1, 9]]}], "agents[0].goal[1]", "OUTSIDE_GRID"),
        ([{"start": [2, 1], "goal": [1, 1]}], "agents[0].start", "START_OCCUPIED"),
        ([{"start": [0, 0], "goal": [1, 1]}, {"start": [0, 0], "goal": [3, 3]}],
         "agents[1].start", None),
        ([{"id": "x", "start": [0, 0], "goal": [1, 1]}, {"id": "x", "start": [0, 1], "goal": [3, 3]}
          ], "agents[1].id", None),
    ],
)  # fmt: skip
def test_agents_cells_are_checked(agents: list[Any], field: str, code: str | None) -> None:
    scenario = {"grid": {"walls": ["....", "..@.", "....", "...."]}, "agents": agents}
    error = _refused(scenario)
    assert error.field == field
    if code is not None:
        assert error.code == code


def test_a_start_within_the_margin_of_a_hazard_is_start_occupied() -> None:
    scenario = fleet(obstacles=[{"cells": [[3, 0]], "rate": 1}], robot={"margin": 2})
    scenario["agents"][0]["start"] = [2, 0]
    error = _refused(scenario)
    assert error.code == "START_OCCUPIED" and error.field == "agents[0].start"
    assert "margin" in str(error)


def test_stay_refuses_two_agents_with_one_goal() -> None:
    scenario = fleet(multi={"at_goal": "stay"})
    scenario["agents"][1]["goal"] = [7, 0]
    assert _refused(scenario).field == "agents[1].goal"
    scenario["multi"] = {"at_goal": "leave"}  # one exit for both is fine when they leave
    assert caplan.plan(scenario).status == "reached"


def test_a_multi_planner_without_agents_is_refused() -> None:
    scenario = {
        "grid": {"walls": ROOM},
        "start": [0, 0],
        "goal": [3, 0],
        "planner": {"name": "cbs"},
    }
    assert _refused(scenario).field == "planner.name"


def test_too_many_agents_is_over_the_limit() -> None:
    with pytest.raises(LimitExceeded) as info:
        caplan.plan(fleet(), limits=InputLimits(max_agents=2))
    assert info.value.field == "agents" and "3 agents" in str(info.value)

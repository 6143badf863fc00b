"""Fleets through the public path (``caplan.plan``), held to the independent reference.

Random small scenarios with agents, hazards, surprises, both goal rules and both planners: every
result is checked by ``tests/reference.py`` alone (moves, hazards per agent, vertex and swap
conflicts), CBS's sum of costs is held equal to a brute-force joint search, and the verdict
caplan reports must be the reference's.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, given, note, settings
from hypothesis import strategies as st

import caplan
from caplan.errors import ScenarioError
from caplan.verify import agent_conflicts

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import reference as ref

SETTINGS = settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


@st.composite
def fleets(
    draw: st.DrawFn,
    max_side: int = 5,
    max_agents: int = 4,
    events: bool = True,
    margin: bool = True,
) -> dict[str, Any]:
    w = draw(st.integers(2, max_side))
    h = draw(st.integers(2, max_side))
    cells = [(x, y) for y in range(h) for x in range(w)]
    walls = set(draw(st.lists(st.sampled_from(cells), max_size=(w * h) // 4)))
    open_cells = [c for c in cells if c not in walls]
    obstacles = []
    for _ in range(draw(st.integers(0, 2))):
        seed = draw(st.sampled_from(cells))
        obstacles.append(
            {
                "cells": [list(seed)],
                "rate": draw(st.sampled_from([0.2, 0.25, 0.5, 1])),
                "appears_at": draw(st.integers(0, 4)),
                "neighborhood": draw(st.sampled_from(["moore", "von_neumann"])),
            }
        )
    seeds = {tuple(o["cells"][0]) for o in obstacles if o["appears_at"] == 0}
    free = [c for c in open_cells if c not in seeds]
    assume(len(free) >= 2)
    k = draw(st.integers(1, min(max_agents, len(free) - 1)))
    starts = draw(st.lists(st.sampled_from(free), min_size=k, max_size=k, unique=True))
    at_goal = draw(st.sampled_from(["leave", "stay"]))
    agents = []
    taken: set[tuple[int, int]] = set()
    for i, s in enumerate(starts):
        n_goals = draw(st.integers(1, 2))
        goals = draw(
            st.lists(st.sampled_from(free), min_size=n_goals, max_size=n_goals, unique=True)
        )
        if at_goal == "stay" and len(goals) == 1:
            assume(goals[0] not in taken)
            taken.add(goals[0])
        goal: Any = list(goals[0]) if len(goals) == 1 else [list(g) for g in goals]
        agents.append({"id": f"r{i}", "start": list(s), "goal": goal})
    scenario: dict[str, Any] = {
        "grid": {"width": w, "height": h, "blocked": [list(c) for c in sorted(walls)]},
        "agents": agents,
        "obstacles": obstacles,
        "multi": {"at_goal": at_goal, "order": draw(st.sampled_from(["given", "far_first"]))},
        "robot": {
            "neighborhood": draw(st.sampled_from(["moore", "von_neumann"])),
            "corner_cutting": draw(st.booleans()),
            "margin": draw(st.integers(0, 1)) if margin else 0,
        },
        "limits": {"max_time": 30},
    }
    if events and draw(st.booleans()):
        at = draw(st.integers(1, 4))
        seed = draw(st.sampled_from(cells))
        scenario["events"] = [
            {
                "at": at,
                "type": "add_obstacle",
                "obstacle": {"cells": [list(seed)], "rate": draw(st.sampled_from([0.5, 1]))},
            }
        ]
    return scenario


def plan_or_reject(scenario: dict[str, Any], planner: str) -> dict[str, Any]:
    """The result as JSON; a scenario caplan rightly refuses (a start within the margin of a
    hazard, a goal on a seed) is not a case."""
    scenario = {**scenario, "planner": {"name": planner}}
    note(repr(scenario))
    try:
        result = caplan.plan(scenario)
    except ScenarioError as exc:
        assume(exc.code not in {"START_OCCUPIED", "GOAL_OCCUPIED"})
        raise
    return result.model_dump(mode="json")


def stays_of(scenario: dict[str, Any], result: dict[str, Any]) -> list[bool]:
    stay = scenario["multi"]["at_goal"] == "stay"
    return [stay or a["status"] != "reached" for a in result["agents"]]


def conflicts_as_reported(result: dict[str, Any]) -> list[tuple[int, int, int, str]]:
    index = {a["id"]: i for i, a in enumerate(result["agents"])}
    return [
        (c["time"], index[c["agents"][0]], index[c["agents"][1]], "vertex" if c["cell"] else "edge")
        for c in result["verified"]["agent_conflicts"]
    ]


def check_against_reference(scenario: dict[str, Any], result: dict[str, Any]) -> None:
    tl = ref.Timeline(scenario)
    agents = ref.agents_of(scenario)
    trajectories = [[tuple(c) for c in a["trajectory"]] for a in result["agents"]]
    assert [a["id"] for a in result["agents"]] == [a[0] for a in agents]
    for (_, start, goals), out, traj in zip(agents, result["agents"], trajectories, strict=True):
        violation = ref.check_agent(scenario, tl, start, traj)
        assert violation is None or violation.kind in {"occupied", "corner"}, violation
        assert (violation is None) == out["verified"]["collision_free"], (violation, out)
        if not scenario.get("events"):
            assert violation is None, (violation, out)  # everything was known: always safe
        if out["status"] == "reached":
            assert traj[-1] in goals and tuple(out["goal"]) == traj[-1]
            assert out["arrival_time"] == len(traj) - 1
            if scenario["multi"]["at_goal"] == "leave":
                assert not any(c in goals for c in traj[:-1]), "leave: the first goal is the exit"
        else:
            assert out["arrival_time"] is None and out["goal"] is None
        assert out["path_length"] == pytest.approx(ref.trajectory_length(traj))
    conflicts = ref.fleet_conflicts(trajectories, stays_of(scenario, result))
    assert conflicts_as_reported(result) == conflicts
    arrivals = [a["arrival_time"] for a in result["agents"] if a["arrival_time"] is not None]
    assert result["sum_of_costs"] == sum(arrivals)
    assert result["makespan"] == (max(arrivals) if arrivals else None)
    statuses = {a["status"] for a in result["agents"]}
    assert (result["status"] == "reached") == (statuses == {"reached"})
    hazards_ok = all(a["verified"]["collision_free"] for a in result["agents"])
    assert result["verified"]["collision_free"] == (hazards_ok and not conflicts)


@SETTINGS
@given(fleets())
def test_prioritized_plans_pass_the_reference(scenario: dict[str, Any]) -> None:
    result = plan_or_reject(scenario, "prioritized")
    check_against_reference(scenario, result)
    # Only an agent left without a path may be in a conflict (SPEC 11); after a surprise it
    # may find one again, so this holds of runs without events.
    if scenario.get("events"):
        return
    for _, a, b, _ in conflicts_as_reported(result):
        pair = {result["agents"][a]["status"], result["agents"][b]["status"]}
        assert pair != {"reached"}, result["verified"]["agent_conflicts"]


@SETTINGS
@given(fleets())
def test_cbs_plans_pass_the_reference(scenario: dict[str, Any]) -> None:
    scenario["limits"]["max_expansions"] = 20_000
    result = plan_or_reject(scenario, "cbs")
    check_against_reference(scenario, result)
    if result["status"] == "reached":
        assert result["verified"]["agent_conflicts"] == []


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fleets(max_side=4, max_agents=3, events=False, margin=False))
def test_cbs_sum_of_costs_is_the_joint_optimum(scenario: dict[str, Any]) -> None:
    scenario["limits"] = {"max_time": 10, "max_expansions": 50_000}
    result = plan_or_reject(scenario, "cbs")
    best = ref.joint_least_cost(scenario, horizon=10)
    if result["status"] == "reached":
        assert result["sum_of_costs"] == best
    elif result["status"] != "time_limit":
        assert best is None


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fleets(events=False, margin=False))
def test_the_first_agent_of_prioritized_arrives_earliest(scenario: dict[str, Any]) -> None:
    scenario["multi"]["order"] = "given"
    result = plan_or_reject(scenario, "prioritized")
    tl = ref.Timeline(scenario)
    _, start, goals = ref.agents_of(scenario)[0]
    moves = ref.offsets_of(scenario["robot"]["neighborhood"])
    cc = scenario["robot"]["corner_cutting"]
    times = [ref.earliest_arrival(tl, start, g, moves, cc, 30) for g in goals]
    known = [t for t in times if t is not None]
    assert result["agents"][0]["arrival_time"] == (min(known) if known else None)


@st.composite
def wanderers(draw: st.DrawFn) -> tuple[list[list[tuple[int, int]]], list[bool]]:
    """Random walks (waits included) of a few agents on a tiny grid: conflicts galore."""
    side = draw(st.integers(1, 4))
    n = draw(st.integers(1, 5))
    walks, stays = [], []
    for _ in range(n):
        x, y = draw(st.integers(0, side - 1)), draw(st.integers(0, side - 1))
        walk = [(x, y)]
        for _ in range(draw(st.integers(0, 8))):
            dx, dy = draw(st.sampled_from([(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1)]))
            x, y = min(max(x + dx, 0), side - 1), min(max(y + dy, 0), side - 1)
            walk.append((x, y))
        walks.append(walk)
        stays.append(draw(st.booleans()))
    return walks, stays


@settings(max_examples=500, deadline=None)
@given(wanderers())
def test_the_verdicts_conflicts_are_the_references(
    case: tuple[list[list[tuple[int, int]]], list[bool]],
) -> None:
    walks, stays = case
    ids = [f"a{i}" for i in range(len(walks))]
    found = agent_conflicts(walks, stays, ids)
    index = {name: i for i, name in enumerate(ids)}
    got = [
        (c.time, index[c.agents[0]], index[c.agents[1]], "vertex" if c.cell else "edge")
        for c in found
    ]
    assert got == ref.fleet_conflicts(walks, stays)
    for c in found:
        a, b = index[c.agents[0]], index[c.agents[1]]
        if c.cell is not None:
            assert ref.standing(walks[a], stays[a], c.time) == c.cell
            assert ref.standing(walks[b], stays[b], c.time) == c.cell
        else:
            assert c.edge is not None
            assert ref.standing(walks[a], stays[a], c.time) == c.edge[0]
            assert ref.standing(walks[a], stays[a], c.time + 1) == c.edge[1]

"""Prioritized planning: each agent's arrival is the earliest given the agents before it."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from multi_brute import Booked, bfs_arrival, valid_single_path
from multi_worlds import World, moves_named, worlds

from caplan.errors import ScenarioError
from caplan.field import NEVER
from caplan.multi.prioritized import planning_order, prioritized
from caplan.multi.problem import MultiProblem, make_problem


def _book(booked: Booked, path: list[int], t0: int, stays: bool) -> None:
    for i, c in enumerate(path):
        booked.vertices.add((c, t0 + i))
        if i + 1 < len(path) and path[i + 1] != c:
            booked.edges.add((c, path[i + 1], t0 + i))
    if stays:
        booked.stays[path[-1]] = min(booked.stays.get(path[-1], 10**18), t0 + len(path) - 1)


@st.composite
def problems(draw: st.DrawFn, max_agents: int = 4, max_side: int = 6) -> MultiProblem:
    world: World = draw(worlds(max_side=max_side, reservations=False))
    cells = world.cells()
    n = draw(st.integers(1, min(max_agents, len(cells))))
    starts = draw(st.lists(st.sampled_from(cells), min_size=n, max_size=n, unique=True))
    goals = [draw(st.lists(st.sampled_from(cells), min_size=1, max_size=2)) for _ in starts]
    stay = draw(st.booleans())
    if stay:  # a single goal per agent must be its own
        singles = [g[0] for g in goals if len(g) == 1]
        if len(set(singles)) != len(singles):
            goals = [g if len(g) > 1 else [*g, cells[0]] for g in goals]
    return MultiProblem(
        world.space,
        starts,
        goals,
        "stay" if stay else "leave",
        t0=draw(st.integers(0, 2)),
        max_time=draw(st.integers(6, 16)),
    )


@settings(max_examples=600, deadline=None)
@given(problem=problems(), far=st.booleans())
def test_each_agent_earliest_given_those_before(problem: MultiProblem, far: bool) -> None:
    order = "far_first" if far else "given"
    out = prioritized(problem, order=order)
    booked = Booked()
    planned: list[int] = []
    for i in planning_order(problem, order):
        plan = out.plans[i]
        want = bfs_arrival(
            problem.space,
            problem.starts[i],
            problem.goals[i],
            booked,
            stay=problem.stay,
            t0=problem.t0,
            max_time=problem.max_time,
        )
        assert plan.arrival == want
        if want is None:
            assert plan.status == "no_path" and plan.path == [problem.starts[i]]
            _book(booked, plan.path, problem.t0, True)
        else:
            assert plan.status == "reached" and plan.goal in problem.goals[i]
            assert valid_single_path(
                problem.space,
                plan.path,
                problem.goals[i],
                booked,
                stay=problem.stay,
                t0=problem.t0,
            )
            _book(booked, plan.path, problem.t0, problem.stay)
        planned.append(i)
    rank = {a: r for r, a in enumerate(planned)}
    for k in out.conflicts:  # only an agent left on its start conflicts, with one planned earlier
        a, b = k.agents
        later = a if rank[a] > rank[b] else b
        assert out.plans[later].status == "no_path"
    assert out.status == ("reached" if all(p.arrival is not None for p in out.plans) else "no_path")
    assert out.sum_of_costs == sum(p.arrival or 0 for p in out.plans)


def test_far_first_orders_by_distance() -> None:
    field = np.full((1, 6), NEVER, dtype=np.int64)
    problem = make_problem(field, moves_named("4"), [(0, 0), (4, 0)], [[(1, 0)], [(5, 0)]])
    assert planning_order(problem, "given") == [0, 1]
    near = make_problem(field, moves_named("4"), [(0, 0), (4, 0)], [[(1, 0)], [(0, 0)]])
    assert planning_order(near, "far_first") == [1, 0]


def test_head_on_in_a_corridor_with_a_bay() -> None:
    """Two agents swap ends of a corridor; one steps into the bay to let the other pass."""
    field = np.full((2, 5), NEVER, dtype=np.int64)
    field[1, [0, 1, 2, 4]] = 0  # the bay is (3, 1)
    problem = make_problem(
        field, moves_named("4"), [(0, 0), (4, 0)], [[(4, 0)], [(0, 0)]], at_goal="stay"
    )
    out = prioritized(problem)
    assert out.status == "reached" and out.conflicts == []
    assert [p.arrival for p in out.plans] == [4, 7]


def test_bad_agents_name_the_field() -> None:
    field = np.full((3, 3), NEVER, dtype=np.int64)
    moves = moves_named("4")
    for starts, goals, at_goal, where in [
        ([(0, 0), (5, 0)], [[(1, 1)], [(2, 2)]], "leave", "agents[1].start"),
        ([(0, 0), (0, 0)], [[(1, 1)], [(2, 2)]], "leave", "agents[1].start"),
        ([(0, 0), (1, 0)], [[(1, 1)], [(1, 1)]], "stay", "agents[1].goal"),
        ([(0, 0), (1, 0)], [[(1, 1)], [(2, 9)]], "leave", "agents[1].goal[0]"),
    ]:
        try:
            make_problem(field, moves, starts, goals, at_goal=at_goal)  # type: ignore[arg-type]
        except ScenarioError as exc:
            assert exc.field == where
        else:
            raise AssertionError(f"{where} was accepted")

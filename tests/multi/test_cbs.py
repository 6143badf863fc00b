"""CBS: conflict-free, hazard-safe and optimal against a joint search of all agents at once."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from multi_brute import Booked, bfs_arrival, joint_optimum, valid_single_path
from multi_worlds import World, moves_named, worlds

from caplan.field import NEVER
from caplan.multi.cbs import CbsOptions, cbs
from caplan.multi.prioritized import prioritized
from caplan.multi.problem import MultiProblem, make_problem

OPTIONS = [CbsOptions(), CbsOptions(prioritize=False, bypass=False), CbsOptions(bypass=False)]


@st.composite
def tiny_problems(draw: st.DrawFn) -> MultiProblem:
    n = draw(st.integers(2, 3))
    side = 5 if n == 2 else 3
    world: World = draw(worlds(max_side=side, max_t=10, reservations=False))
    cells = world.cells()
    if len(cells) < n:
        n = len(cells)
    starts = draw(st.lists(st.sampled_from(cells), min_size=n, max_size=n, unique=True))
    stay = draw(st.booleans())
    if stay:
        goals = [
            [g] for g in draw(st.lists(st.sampled_from(cells), min_size=n, max_size=n, unique=True))
        ]
    else:
        goals = [draw(st.lists(st.sampled_from(cells), min_size=1, max_size=2)) for _ in starts]
    return MultiProblem(
        world.space, starts, goals, "stay" if stay else "leave", max_time=draw(st.integers(4, 9))
    )


def _stuck(problem: MultiProblem) -> Booked:
    """The agents with no path even alone, found again with the (cell, time) BFS."""
    booked = Booked()
    while True:
        new = [
            i
            for i, s in enumerate(problem.starts)
            if s not in booked.stays
            and bfs_arrival(
                problem.space,
                s,
                problem.goals[i],
                booked,
                stay=problem.stay,
                t0=0,
                max_time=problem.max_time,
            )
            is None
        ]
        if not new:
            return booked
        for i in new:
            booked.stays[problem.starts[i]] = 0


@settings(max_examples=300, deadline=None)
@given(problem=tiny_problems(), which=st.integers(0, len(OPTIONS) - 1))
def test_cbs_is_optimal_against_joint_search(problem: MultiProblem, which: int) -> None:
    stuck = _stuck(problem)
    rest = [i for i, s in enumerate(problem.starts) if s not in stuck.stays]
    want = joint_optimum(
        problem.space,
        [problem.starts[i] for i in rest],
        [problem.goals[i] for i in rest],
        stuck,
        stay=problem.stay,
        max_time=problem.max_time,
    )
    out = cbs(problem, max_expansions=200_000, options=OPTIONS[which])
    if want is None:
        assert out.status in ("no_path", "time_limit")
        assert all(p.arrival is None for i, p in enumerate(out.plans) if i in rest)
        return
    assert out.status != "time_limit"
    assert out.sum_of_costs == want
    assert out.conflicts == []
    for i in rest:
        plan = out.plans[i]
        assert plan.status == "reached"
        assert valid_single_path(
            problem.space, plan.path, problem.goals[i], stuck, stay=problem.stay, t0=0
        )
    for i, s in enumerate(problem.starts):
        if s in stuck.stays:
            assert out.plans[i].status == "no_path" and out.plans[i].path == [s]


def test_corridor_swap_needs_cbs() -> None:
    """The bay is too far for the agent planned second; CBS lets the first one wait."""
    field = np.full((2, 5), NEVER, dtype=np.int64)
    field[1, [0, 1, 3, 4]] = 0  # the bay is (2, 1)
    problem = make_problem(
        field, moves_named("4"), [(0, 0), (4, 0)], [[(4, 0)], [(0, 0)]], at_goal="stay"
    )
    assert prioritized(problem).status == "no_path"
    for options in OPTIONS:
        out = cbs(problem, options=options)
        assert out.status == "reached" and out.conflicts == []
        assert out.sum_of_costs == 6 + 5  # one detours through the bay, the other waits


def test_cut_by_the_expansion_budget() -> None:
    field = np.full((1, 3), NEVER, dtype=np.int64)  # two agents swap in a corridor: impossible
    problem = make_problem(field, moves_named("4"), [(0, 0), (2, 0)], [[(2, 0)], [(0, 0)]])
    out = cbs(problem, max_expansions=500)
    assert out.status == "time_limit"
    assert [p.status for p in out.plans] == ["time_limit", "time_limit"]


def _map(rows: list[str]) -> np.ndarray:
    return np.array([[0 if ch == "@" else NEVER for ch in row] for row in rows], dtype=np.int64)


def test_every_pair_of_placements_on_narrow_maps() -> None:
    """Corridors with a bay make swaps, which only a constraint on the right move resolves."""
    import itertools

    from caplan.multi.space import make_space

    for rows in (["....", "@.@@"],):
        field = _map(rows)
        space = make_space(field, moves_named("4"))
        cells = [space.flat((x, y)) for y in range(len(rows)) for x in range(len(rows[0]))]
        cells = [c for c in cells if space.free_at(c, 0)]
        for s0, s1, g0, g1 in itertools.product(cells, repeat=4):
            if s0 == s1 or g0 == g1:
                continue
            problem = MultiProblem(space, [s0, s1], [[g0], [g1]], "stay", max_time=10)
            want = joint_optimum(space, [s0, s1], [[g0], [g1]], Booked(), stay=True, max_time=10)
            out = cbs(problem, max_expansions=2_000)
            if want is None:  # no joint plan: CBS may search until its budget is spent
                assert out.status != "reached"
                continue
            assert out.status == "reached" and out.sum_of_costs == want, (
                rows,
                space.xy(s0),
                space.xy(s1),
                space.xy(g0),
                space.xy(g1),
            )

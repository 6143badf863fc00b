"""Prioritized planning: agents one at a time, each keeping out of the way of those before.

Each agent gets its earliest safe arrival (``caplan.multi.sipp``) given the hazards and the
trajectories of the agents planned before it, which are then reserved. An agent with no path
stays on its start for ever: that is reserved too, so later agents go round it, and any conflict
it leaves with an agent planned earlier is reported in the outcome's ``conflicts``.
"""

from __future__ import annotations

import time
from typing import Literal

from caplan.multi.problem import AgentPlan, MultiOutcome, MultiProblem, outcome_of
from caplan.multi.reservations import INF
from caplan.multi.sipp import Workspace, sipp

__all__ = ["Order", "planning_order", "prioritized"]

Order = Literal["given", "far_first"]


def planning_order(problem: MultiProblem, order: Order) -> list[int]:
    """``given``: as listed; ``far_first``: the longest way to a goal first (ties as listed)."""
    agents = list(range(len(problem.starts)))
    if order == "given":
        return agents
    far = [int(problem.heuristic_array(i)[problem.starts[i]]) for i in agents]
    return sorted(agents, key=lambda i: (-min(far[i], INF), i))


def prioritized(
    problem: MultiProblem,
    *,
    order: Order = "given",
    deadline: float | None = None,
    max_expansions: int | None = None,
) -> MultiOutcome:
    began = time.perf_counter()
    table = problem.reserved.copy()
    plans: list[AgentPlan | None] = [None] * len(problem.starts)
    expanded = 0
    cut = False
    workspace = Workspace()
    for i in planning_order(problem, order):
        start = problem.starts[i]
        if cut:
            plans[i] = AgentPlan("time_limit", [start], None)
            continue
        budget = None if max_expansions is None else max(0, max_expansions - expanded)
        found = sipp(
            problem.space,
            start,
            problem.goals[i],
            table,
            stay=problem.stay,
            t0=problem.t0,
            max_time=problem.max_time,
            heuristic=problem.heuristic_array(i),
            deadline=deadline,
            max_expansions=budget,
            workspace=workspace,
        )
        expanded += found.expanded
        if found.cut:
            cut = True
            plans[i] = AgentPlan("time_limit", [start], None)
            table.reserve_stay(start, problem.t0)
        elif found.path is None:
            plans[i] = AgentPlan("no_path", [start], None)
            table.reserve_stay(start, problem.t0)
        else:
            plans[i] = AgentPlan("reached", found.path, found.arrival)
            table.reserve_track(found.path, problem.t0, problem.stay)
    done = [p for p in plans if p is not None]
    stats = {"planning_ms": (time.perf_counter() - began) * 1000.0}
    return outcome_of(problem, done, expanded, stats, cut=cut)

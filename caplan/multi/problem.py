"""A many-agent planning problem on plain arrays, and what a planner answers.

The problem is the known occupancy-time field T (already shifted by the margin: planning with
margin m is planning on T - m, SPEC section 9), the moves every agent shares, each agent's start
(where it stands at ``t0``) and goals (any one of them will do: exits), and the goal rule:
``leave`` (the agent is gone from the step after its arrival) or ``stay`` (it stays on its goal
for ever). ``reserved`` holds anything else to keep out of the way of, such as agents that
already arrived when planning again after an event.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from caplan.errors import ScenarioError
from caplan.multi.conflicts import Conflict, Track, find_conflicts
from caplan.multi.reservations import Reservations
from caplan.multi.space import Cell, Space, make_space
from caplan.scenario import check_own_goals
from caplan.search import Moves

__all__ = [
    "AgentPlan",
    "AgentStatus",
    "AtGoal",
    "MultiOutcome",
    "MultiProblem",
    "make_problem",
    "outcome_of",
    "tracks_of",
]

AtGoal = Literal["leave", "stay"]
AgentStatus = Literal["reached", "no_path", "time_limit"]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class MultiProblem:
    space: Space
    starts: list[int]  # flat cells
    goals: list[list[int]]
    at_goal: AtGoal
    t0: int = 0
    max_time: int = 10_000
    reserved: Reservations = field(default_factory=Reservations)

    @property
    def stay(self) -> bool:
        return self.at_goal == "stay"

    def heuristic(self, agent: int) -> list[int]:
        return self.space.distances(self.goals[agent], self.t0)

    def heuristic_array(self, agent: int) -> IntArray:
        """``heuristic`` as a read-only numpy array (the compiled searches' form)."""
        return self.space.distance_array(self.goals[agent], self.t0)


@dataclass(frozen=True)
class AgentPlan:
    """One agent's cells from ``t0`` on; an agent without a path stays on its start."""

    status: AgentStatus
    path: list[int]
    arrival: int | None

    @property
    def goal(self) -> int | None:
        return self.path[-1] if self.status == "reached" else None


@dataclass(frozen=True)
class MultiOutcome:
    status: AgentStatus  # reached only when every agent arrived
    plans: list[AgentPlan]  # in the agents' order
    conflicts: list[Conflict[int]]
    expanded: int
    stats: dict[str, float]

    @property
    def sum_of_costs(self) -> int:
        return sum(p.arrival for p in self.plans if p.arrival is not None)

    @property
    def makespan(self) -> int:
        return max((p.arrival for p in self.plans if p.arrival is not None), default=0)


def tracks_of(problem: MultiProblem, plans: Sequence[AgentPlan]) -> list[Track[int]]:
    """Agents without a path stay on their starts for ever, whatever the goal rule."""
    return [Track(p.path, problem.t0, problem.stay or p.status != "reached") for p in plans]


def outcome_of(
    problem: MultiProblem,
    plans: list[AgentPlan],
    expanded: int,
    stats: dict[str, float],
    *,
    cut: bool = False,
) -> MultiOutcome:
    status: AgentStatus = "time_limit" if cut else "reached"
    if not cut and any(p.status != "reached" for p in plans):
        status = "no_path"
    conflicts = find_conflicts(tracks_of(problem, plans))
    return MultiOutcome(status, plans, conflicts, expanded, stats)


def make_problem(
    field: IntArray,
    moves: Moves,
    starts: Sequence[Cell],
    goals: Sequence[Sequence[Cell]],
    *,
    at_goal: AtGoal = "leave",
    t0: int = 0,
    max_time: int = 10_000,
    reserved: Reservations | None = None,
) -> MultiProblem:
    """Check the agents against the grid and build the problem (cells as ``(x, y)``).

    Errors name the field as the scenario does: ``agents[3].start``, ``agents[1].goal[0]``.
    """
    space = make_space(np.asarray(field, dtype=np.int64), moves)
    if len(goals) != len(starts):
        raise ScenarioError(
            f"{len(starts)} starts but {len(goals)} goal lists; one per agent", field="agents"
        )
    flat_starts = [_cell(space, s, f"agents[{i}].start") for i, s in enumerate(starts)]
    seen: dict[int, int] = {}
    for i, s in enumerate(flat_starts):
        if s in seen:
            raise ScenarioError(
                f"start {list(starts[i])} is also agents[{seen[s]}]'s start; starts are distinct",
                field=f"agents[{i}].start",
            )
        seen[s] = i
    flat_goals = []
    for i, gs in enumerate(goals):
        if not gs:
            raise ScenarioError("an agent needs at least one goal", field=f"agents[{i}].goal")
        flat_goals.append([_cell(space, g, f"agents[{i}].goal[{j}]") for j, g in enumerate(gs)])
    if at_goal == "stay":
        check_own_goals(goals)
    return MultiProblem(
        space, flat_starts, flat_goals, at_goal, t0, max_time, reserved or Reservations()
    )


def _cell(space: Space, cell: Cell, where: str) -> int:
    x, y = int(cell[0]), int(cell[1])
    if not space.inside((x, y)):
        raise ScenarioError(
            f"[{x}, {y}] is outside the {space.width}x{space.height} grid",
            field=where,
            code="OUTSIDE_GRID",
        )
    return space.flat((x, y))

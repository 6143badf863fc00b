"""The result: the output contract of SPEC section 6, with the fleet fields of section 11.

A result for agents (``Result.agents`` not null) keeps every single-robot field with a fleet
reading: ``status`` is ``reached`` only when every agent arrived; ``arrival_time`` is the makespan
when every agent arrived (else null); ``path_length`` is the sum of the agents' path lengths;
``trajectory`` is empty (each agent's is in ``agents``); each interval's ``plan`` is empty and its
``plans`` holds every moving agent's plan by id. ``verified`` covers the whole fleet: agent
conflicts and every agent's hazards; each agent's own hazard verdict is in ``agents[i].verified``.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

from caplan.scenario import Cell

__all__ = [
    "AgentConflict",
    "AgentResult",
    "Collision",
    "Interval",
    "Result",
    "Stats",
    "Status",
    "Verified",
]

Status = Literal["reached", "no_path", "collision", "time_limit"]


class Interval(BaseModel):
    """One planning interval: what was planned at ``start_time`` and how much of it was executed."""

    start_time: int
    step: int = Field(
        description="Ts used: the policy's choice after the clip to max_time and any halving"
    )
    policy_step: int | None = Field(
        default=None, description="Ts as the step policy chose it (null for planners without one)"
    )
    horizon: int = Field(description="the time whose predicted map the search treated as frozen")
    plan: list[Cell] = Field(description="planned positions, one per time step from start_time")
    executed: int = Field(description="moves of the plan carried out before the next replan")
    obstacles_considered: list[str]
    expanded: int
    plans: dict[str, list[Cell]] | None = Field(
        default=None,
        description="agents only: each agent still moving at start_time, by id, with its planned "
        "positions one per time step from start_time (plan is then empty)",
    )
    margin: int | None = Field(
        default=None,
        description="least margin T - t - 1 of the executed moves against the field the planner "
        "knew (T_q for an ensemble); null when none of their cells is ever occupied (SPEC 9)",
    )


class Collision(BaseModel):
    time: int
    cell: Cell
    member: int | None = Field(
        default=None, description="the ensemble member whose world it happens in (0 alone)"
    )
    agent: str | None = Field(
        default=None, description="agents only: the id of the agent the hazard reaches"
    )


class AgentConflict(BaseModel):
    """Two agents in one cell at one time (``cell``), or swapping cells between ``time`` and
    ``time + 1`` (``edge``: where the first agent goes from and to)."""

    time: int
    agents: tuple[str, str] = Field(description="the two agents' ids, in the agents' order")
    cell: Cell | None = Field(default=None, description="a vertex conflict: the shared cell")
    edge: tuple[Cell, Cell] | None = Field(
        default=None, description="a swap: the first agent's cell at time and at time + 1"
    )


class Verified(BaseModel):
    collision_free: bool
    first_collision: Collision | None = None
    min_margin: int | None = Field(
        default=None,
        description="least T_true(c) - t - 1 over the cells checked along the trajectory, on "
        "the earliest member at each cell; null when none of them is ever occupied (SPEC 9)",
    )
    members_safe: int | None = Field(
        default=None,
        description="how many members' true worlds the trajectory survives (with agents: "
        "the members in which every agent survives)",
    )
    survival: float | None = Field(default=None, description="members_safe / K (SPEC 10)")
    agent_conflicts: list[AgentConflict] | None = Field(
        default=None,
        description="agents only: every vertex and swap conflict between two agents, by time "
        "([] when none); null for a single robot (SPEC 11)",
    )


class AgentResult(BaseModel):
    """One agent of a fleet: its run and its own hazard verdict."""

    id: str
    status: Status
    arrival_time: int | None = Field(
        description="when it arrived (with stay: when its final stay on the goal begins)"
    )
    path_length: float
    trajectory: list[Cell] = Field(
        description="its position at t = 0, 1, ... up to its arrival (or the end of the run)"
    )
    goal: Cell | None = Field(description="the goal it reached (one of its exits); null if none")
    verified: Verified | None = Field(
        default=None,
        description="its hazards alone, until it arrives (agent_conflicts is in the fleet's)",
    )


class Stats(BaseModel):
    planning_ms: float
    expanded: int
    replans: int


class Result(BaseModel):
    status: Status = Field(description="with agents: reached only when every agent arrived")
    arrival_time: int | None = Field(
        description="with agents: the makespan when every agent arrived, else null"
    )
    path_length: float = Field(description="with agents: the sum of the agents' path lengths")
    trajectory: list[Cell] = Field(description="with agents: empty (see agents[].trajectory)")
    intervals: list[Interval]
    verified: Verified
    stats: Stats
    planner: str = Field(default="adaptive", description="the planner that produced this result")
    message: str | None = Field(default=None, description="why the run ended, in words")
    agents: list[AgentResult] | None = Field(
        default=None, description="agents only: one entry per agent, in the scenario's order"
    )
    sum_of_costs: int | None = Field(
        default=None, description="agents only: the sum of the arrival times of those that arrived"
    )
    makespan: int | None = Field(
        default=None,
        description="agents only: the latest arrival time of those that arrived (null if none)",
    )

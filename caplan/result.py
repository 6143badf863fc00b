"""The result: the output contract of SPEC section 6."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

from caplan.scenario import Cell

__all__ = ["Collision", "Interval", "Result", "Stats", "Status", "Verified"]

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


class Verified(BaseModel):
    collision_free: bool
    first_collision: Collision | None = None
    min_margin: int | None = Field(
        default=None,
        description="least T_true(c) - t - 1 over the cells checked along the trajectory, on "
        "the earliest member at each cell; null when none of them is ever occupied (SPEC 9)",
    )
    members_safe: int | None = Field(
        default=None, description="how many members' true worlds the trajectory survives"
    )
    survival: float | None = Field(default=None, description="members_safe / K (SPEC 10)")


class Stats(BaseModel):
    planning_ms: float
    expanded: int
    replans: int


class Result(BaseModel):
    status: Status
    arrival_time: int | None
    path_length: float
    trajectory: list[Cell]
    intervals: list[Interval]
    verified: Verified
    stats: Stats
    planner: str = Field(default="adaptive", description="the planner that produced this result")
    message: str | None = Field(default=None, description="why the run ended, in words")

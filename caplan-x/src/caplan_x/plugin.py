"""The `x` planner: proposes the robot's next moves; caplan's engine runs and verifies it."""

from __future__ import annotations

from caplan.plugin import PlannerPlugin, Proposal, Situation
from pydantic import BaseModel, ConfigDict, Field


class XParams(BaseModel):
    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [{"every": 3}]})
    every: int = Field(default=5, ge=1, le=100_000, description="moves executed between replans")


class X(PlannerPlugin):
    name = "x"
    description = "The earliest safe arrival, replanned every `every` moves."
    Params = XParams
    cost = "steps"  # what it minimises: caplan picks a default heuristic admissible for it
    api_version = 1  # the caplan plugin API this was written against

    def propose(self, situation: Situation) -> Proposal:
        # caplan's own compiled searches on what is known now: search_frozen(horizon),
        # search_earliest(), search_shortest().
        found = situation.search_earliest()
        every = self.params.every
        return Proposal(
            found.path,
            every,
            situation.time + every,
            expanded=found.expanded,
            time_cut=found.time_cut,
        )

"""Built-in planners for many agents (SPEC section 11): prioritized planning and CBS.

Both plan on the safe-interval search of ``caplan.multi``; the engine runs them through its
fleet loop (``caplan.multi.run``) because they are ``MultiPlannerPlugin`` s, never by name.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from caplan.multi.cbs import CbsOptions, cbs
from caplan.multi.prioritized import prioritized
from caplan.multi.problem import MultiOutcome
from caplan.plugin import MultiPlannerPlugin, MultiSituation

__all__ = ["Cbs", "Prioritized"]


class Prioritized(MultiPlannerPlugin):
    name = "prioritized"
    description = (
        "Agents one by one in multi.order, each with its earliest safe arrival given the "
        "hazards and the agents before it (safe-interval search); fast, not optimal."
    )

    def propose_all(self, situation: MultiSituation) -> MultiOutcome:
        return prioritized(
            situation.problem,
            order=situation.order,
            deadline=situation.deadline,
            max_expansions=situation.max_expansions,
        )


class CbsParams(BaseModel):
    model_config = ConfigDict(extra="forbid")

    prioritize: bool = Field(
        default=True, description="split on cardinal, then semi-cardinal conflicts first"
    )
    bypass: bool = Field(
        default=True,
        description="adopt a child's paths when it costs the same with fewer conflicts",
    )


class Cbs(MultiPlannerPlugin):
    name = "cbs"
    description = (
        "Conflict-based search: the least sum of arrival times over all agents, exact; "
        "bounded by the deadline and limits.max_expansions (time_limit when cut)."
    )
    Params = CbsParams

    def propose_all(self, situation: MultiSituation) -> MultiOutcome:
        options = CbsOptions(prioritize=self.params.prioritize, bypass=self.params.bypass)
        return cbs(
            situation.problem,
            deadline=situation.deadline,
            max_expansions=situation.max_expansions,
            options=options,
        )

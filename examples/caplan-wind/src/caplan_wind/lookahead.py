"""The ``lookahead`` planner: the paper's loop with a fixed look-ahead, built on caplan's searches.

At each replanning time it runs caplan's own A* on the map predicted ``ahead`` steps later
(``Situation.search_frozen``), executes that many moves and replans; where that map leaves no
path it looks half as far ahead. It shows what a planner plugin needs: a cost, ``propose``, and
the searches a ``Situation`` offers.
"""

from __future__ import annotations

from caplan.plugin import PlannerPlugin, Proposal, Situation
from pydantic import BaseModel, ConfigDict, Field

__all__ = ["LookAhead", "LookAheadParams"]


class LookAheadParams(BaseModel):
    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [{"ahead": 4}]})
    ahead: int = Field(default=8, ge=1, le=100_000, description="steps predicted and executed")


class LookAhead(PlannerPlugin):
    name = "lookahead"
    description = "A* on the map predicted a fixed number of steps ahead, replanned that often."
    Params = LookAheadParams
    cost = "length"

    def propose(self, situation: Situation) -> Proposal:
        ahead = max(1, min(self.params.ahead, situation.max_time - situation.time))
        expanded = 0
        while True:
            found = situation.search_frozen(situation.time + ahead)
            expanded += found.expanded
            if found.path is not None or ahead == 1:
                break
            ahead //= 2
        return Proposal(
            found.path, ahead, situation.time + ahead, expanded=expanded, time_cut=found.time_cut
        )

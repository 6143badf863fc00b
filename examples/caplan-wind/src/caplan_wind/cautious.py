"""The ``cautious`` step policy: a fraction of the paper policy's Ts (at least 1).

It does not import caplan's built-in policy module. It asks caplan's registry for the plugin
registered as ``paper`` - the name is part of caplan's documented contract, the module path
behind it is not - so it keeps working however caplan arranges its own code, and it gets
exactly the policy a scenario would get by writing ``"step_policy": "paper"``.
"""

from __future__ import annotations

import math
from typing import Any

from caplan.plugin import StepContext, StepDecision, StepPolicyPlugin
from caplan.registry import default_registry
from pydantic import BaseModel, ConfigDict, Field

__all__ = ["Cautious", "CautiousParams"]


class CautiousParams(BaseModel):
    model_config = ConfigDict(
        extra="forbid", json_schema_extra={"examples": [{"fraction": 0.5}, {"fraction": 0.1}]}
    )
    fraction: float = Field(
        default=0.5, gt=0.0, le=1.0, description="Ts = max(1, floor(fraction * paper Ts))"
    )


class Cautious(StepPolicyPlugin):
    name = "cautious"
    description = "A fraction of the paper's Ts (at least 1): replans more often than `paper`."
    Params = CautiousParams
    api_version = 1

    def __init__(self, params: BaseModel | None = None) -> None:
        super().__init__(params)
        paper: Any = default_registry().build(
            "caplan.step_policies", "paper", {}, field="planner.step_policy"
        )
        self._paper: StepPolicyPlugin = paper

    def choose(self, ctx: StepContext) -> StepDecision:
        full = self._paper.choose(ctx)
        steps = max(1, math.floor(self.params.fraction * full.steps))
        return StepDecision(steps, full.considered)

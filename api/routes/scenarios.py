"""``GET /v1/scenarios``: the bundled examples (the paper's figures and the quickstart).

They are the very files the OpenAPI request examples come from (``api/scenarios/*.json``), so
the playground and ``/docs`` always offer the same scenarios.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from pydantic import BaseModel, Field

from ..errors import error_response
from ..examples import scenarios

__all__ = ["ScenarioRow", "get_scenario", "list_scenarios", "router"]

router = APIRouter(prefix="/v1", tags=["examples"])


class ScenarioRow(BaseModel):
    name: str = Field(description="the example's name, e.g. paper-fig4-four-plus-two")
    title: str
    description: str
    scenario: dict[str, Any] = Field(description="the scenario, ready for POST /v1/plan")


def _row(name: str, scenario: dict[str, Any]) -> dict[str, Any]:
    return {
        "name": name,
        "title": str(scenario.get("name", name)),
        "description": str(scenario.get("description", "")),
        "scenario": scenario,
    }


@router.get("/scenarios", response_model=list[ScenarioRow], summary="List the bundled examples")
async def list_scenarios() -> list[dict[str, Any]]:
    return [_row(name, scenario) for name, scenario in scenarios().items()]


@router.get(
    "/scenarios/{name}",
    response_model=ScenarioRow,
    responses={404: {"description": "NOT_FOUND: no example of that name"}},
    summary="One bundled example",
)
async def get_scenario(name: str) -> Any:
    found = scenarios().get(name)
    if found is None:
        known = ", ".join(scenarios())
        return error_response(
            404, "NOT_FOUND", f"no example named {name!r}; expected one of {known}", "name"
        )
    return _row(name, found)

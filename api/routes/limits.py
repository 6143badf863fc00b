"""``GET /v1/limits``: the limits this service enforces, so a client can stay inside them.

The playground caps its grid size and obstacle count with these instead of learning them
from a 413.
"""

from __future__ import annotations

from fastapi import APIRouter
from pydantic import BaseModel

from ..deps import ServiceDep

__all__ = ["Limits", "get_limits", "router"]

router = APIRouter(prefix="/v1", tags=["plugins"])


class Limits(BaseModel):
    max_cells: int
    max_obstacles: int
    max_events: int
    max_hazards: int
    max_time: int
    max_body_bytes: int
    plan_timeout_s: float


@router.get("/limits", response_model=Limits, summary="The limits this service enforces")
async def get_limits(service: ServiceDep) -> Limits:
    s = service.settings
    return Limits(
        max_cells=s.max_cells,
        max_obstacles=s.max_obstacles,
        max_events=s.max_events,
        max_hazards=s.max_hazards,
        max_time=s.max_time,
        max_body_bytes=s.max_body_bytes,
        plan_timeout_s=s.plan_timeout_s,
    )

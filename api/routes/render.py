"""``POST /v1/render``: the figure of a scenario's run, as ``image/png``.

Body: a scenario, as for ``/v1/plan``. Query: ``planner`` (like ``caplan plan --planner``),
``compare`` (several planners on one figure), ``at`` (the state at that time step) and
``width`` in pixels. Without the ``viz`` extra the service answers 501 VIZ_MISSING.

An ensemble (``ensemble: K``) with ``at`` is shaded by P(occupied at that step) over its
members, and a single run of an ensemble or with a margin draws its trajectory in the colours
of the margin it kept; a fleet (``agents``) is drawn as its agents, where each is at ``at``.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query, Request
from fastapi.responses import Response

from caplan.errors import ScenarioError
from caplan.render import INSTALL_HINT, VizUnavailable, parse_planners, render_png, require_viz
from caplan.scenario import MAX_STEPS

from ..body import parse_json, read_body
from ..deps import ServiceDep
from ..errors import ERROR_RESPONSES, ErrorBody, error_response
from ..examples import openapi_examples
from ..jobs import time_left
from ..openapi import json_body
from ..service import Service

__all__ = ["render_route", "router"]

router = APIRouter(prefix="/v1", tags=["pictures"])

_PNG = "image/png"


def _render_job(
    raw: bytes,
    service: Service,
    deadline: float,
    planner: str | None,
    compare: tuple[str, ...] | None,
    at: int | None,
    width: int,
) -> bytes:
    # Whether it is a JSON object is the library's check (load_scenario), not repeated here.
    data: Any = parse_json(raw, service.settings.max_json_depth)
    left = time_left(deadline)
    image = render_png(
        data,
        planner=planner,
        compare=compare,
        at=at,
        registry=service.registry,
        limits=service.settings.limits(),
        timeout=left,
        width_px=width,
    )
    return image.data


@router.post(
    "/render",
    response_class=Response,
    responses={
        **ERROR_RESPONSES,
        200: {"content": {_PNG: {}}, "description": "the figure, a _PNG"},
        501: {
            "model": ErrorBody,
            "description": f"VIZ_MISSING: the service was installed without {INSTALL_HINT}",
        },
    },
    summary="Draw a scenario's run as a _PNG figure",
    openapi_extra=json_body("Scenario", openapi_examples()),
)
async def render_route(
    request: Request,
    service: ServiceDep,
    planner: Annotated[
        str | None,
        Query(
            min_length=1,
            max_length=200,
            description="override scenario.planner.name (a caplan.planners plugin)",
        ),
    ] = None,
    compare: Annotated[
        str | None,
        Query(
            description="comma-separated planners drawn on one figure, e.g. "
            "adaptive,exact_time,exact_length"
        ),
    ] = None,
    # Bounded: the figure's colour bands are int64 arithmetic on the time (10**30 was a 500).
    at: Annotated[
        int | None,
        Query(
            ge=0,
            le=MAX_STEPS,
            description="draw the state at this time step (an ensemble: P(occupied) then)",
        ),
    ] = None,
    width: Annotated[int, Query(ge=200, le=2000, description="image width, pixels")] = 800,
) -> Response:
    """The figure ``caplan render`` draws: grid, obstacles by occupancy time, routes, plans."""
    try:
        require_viz()
    except VizUnavailable as exc:
        return error_response(501, exc.code, exc.message, None)
    if planner is not None and compare is not None:
        raise ScenarioError("give either planner or compare, not both", field="compare")
    chosen = parse_planners(compare, service.registry) if compare is not None else None
    raw = await read_body(request, service.settings.max_body_bytes)
    pool = service.pool
    png = await pool.run(
        lambda deadline: _render_job(raw, service, deadline, planner, chosen, at, width),
        pool.deadline(),
    )
    return Response(content=png, media_type=_PNG)

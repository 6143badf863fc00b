"""``POST /v1/field``: the true occupancy-time field T of a scenario, packed for a viewer.

The playground shades any time t from T alone (cell occupied at t exactly when ``t >= T``), so
one request replaces a request per frame. T travels as int32 little-endian in base64, row 0
first, ``width * height`` values; ``never`` is the value of cells nothing reaches (and of any
time too large for int32, which is far past every simulated time the service accepts).
"""

from __future__ import annotations

import base64
from typing import Any

import numpy as np
import numpy.typing as npt
from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse
from pydantic import BaseModel, Field

from caplan import occupancy_times
from caplan.errors import ScenarioError

from ..body import parse_json, read_body
from ..deps import ServiceDep
from ..errors import ERROR_RESPONSES
from ..examples import openapi_examples
from ..openapi import json_body
from ..service import Service

__all__ = ["NEVER_INT32", "FieldAnswer", "field_route", "pack_field", "router"]

router = APIRouter(prefix="/v1", tags=["planning"])

# The largest int32: no time the service simulates comes near it (max_time is a setting far below).
NEVER_INT32 = int(np.iinfo(np.int32).max)


class FieldAnswer(BaseModel):
    width: int
    height: int
    dtype: str = Field(description='always "int32"')
    byteorder: str = Field(description='always "little"')
    never: int = Field(description="the value of a cell that is never occupied")
    data: str = Field(description="base64 of width*height int32 values, row 0 first")


def pack_field(field: npt.NDArray[np.int64]) -> dict[str, Any]:
    """T as the JSON answer: int32 little-endian, times at or past ``NEVER_INT32`` clipped to it."""
    height, width = field.shape
    clipped = np.minimum(field, NEVER_INT32).astype("<i4")
    return {
        "width": int(width),
        "height": int(height),
        "dtype": "int32",
        "byteorder": "little",
        "never": NEVER_INT32,
        "data": base64.b64encode(clipped.tobytes()).decode("ascii"),
    }


def _field_job(raw: bytes, service: Service) -> dict[str, Any]:
    data = parse_json(raw, service.settings.max_json_depth)
    if not isinstance(data, dict):
        raise ScenarioError(f"a scenario is a JSON object, got {type(data).__name__}")
    field = occupancy_times(data, registry=service.registry, limits=service.settings.limits())
    return pack_field(field)


@router.post(
    "/field",
    response_model=FieldAnswer,
    responses=ERROR_RESPONSES,
    summary="The occupancy-time field T of the true world, int32 base64",
    openapi_extra=json_body("Scenario", openapi_examples()),
)
async def field_route(request: Request, service: ServiceDep) -> JSONResponse:
    """Body: a scenario, as for ``/v1/plan``. Cell c is occupied at t exactly when t >= T[c]."""
    raw = await read_body(request, service.settings.max_body_bytes)
    pool = service.pool
    answer = await pool.run(lambda _deadline: _field_job(raw, service), pool.deadline())
    return JSONResponse(answer)

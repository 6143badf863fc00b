"""``POST /v1/predict``: the occupancy map at a time, as ``caplan predict`` prints it."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse

from ..body import read_body
from ..deps import ServiceDep
from ..errors import ERROR_RESPONSES
from ..examples import openapi_examples
from ..jobs import predict_job
from ..models import PredictAnswer
from ..openapi import json_body

__all__ = ["predict_route", "router"]

router = APIRouter(prefix="/v1", tags=["planning"])


@router.post(
    "/predict",
    response_model=PredictAnswer,
    responses=ERROR_RESPONSES,
    summary="Predict the occupancy map at a time",
    openapi_extra=json_body("PredictRequest", openapi_examples(wrap="scenario", at=20)),
)
async def predict_route(request: Request, service: ServiceDep) -> JSONResponse:
    """Body ``{"scenario": ..., "at": T}``; answer ``{"time": T, "occupied": ["..@@..", ...]}``."""
    raw = await read_body(request, service.settings.max_body_bytes)
    pool = service.pool
    answer = await pool.run(lambda _deadline: predict_job(raw, service), pool.deadline())
    return JSONResponse(answer)

"""Every error the service answers, mapped to HTTP in one place.

The body is always ``{"error": {"code": ..., "message": ..., "field": ...}}`` (plus ``details``
when pydantic found several problems). Status codes:

    413 TOO_LARGE                       body size, JSON depth, cells, obstacles, events over a limit
    422 INVALID_SCENARIO, START_OCCUPIED, GOAL_OCCUPIED, OUTSIDE_GRID, UNKNOWN_PLUGIN,
        PLUGIN_BROKEN, PLUGIN_ERROR, MALFORMED_JSON, INVALID_REQUEST (a bad query parameter)
    503 TIMEOUT                         the plan did not finish within CAPLAN_PLAN_TIMEOUT_S
    404 NOT_FOUND, 405 METHOD_NOT_ALLOWED, other 4xx HTTP_<status>
    500 INTERNAL                        a bug of ours, logged; never caused by what a client sends

"No path" is not an error: it is a 200 result with ``status: no_path``.
"""

from __future__ import annotations

import logging
import math
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel, Field
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.requests import ClientDisconnect

from caplan.errors import (
    CaplanError,
    LimitExceeded,
    PlanningTimeout,
    PluginError,
    ScenarioError,
    format_loc,
)

__all__ = [
    "ERROR_RESPONSES",
    "ErrorBody",
    "ErrorDetail",
    "caplan_error_body",
    "caplan_error_response",
    "error_body",
    "error_response",
    "install_error_handlers",
    "internal_error_body",
    "status_of",
]

_log = logging.getLogger("caplan.api")

_TIMEOUT_RETRY_AFTER_S = "1"


class ErrorDetail(BaseModel):
    code: str = Field(description="stable machine-readable code, e.g. START_OCCUPIED")
    message: str = Field(description="what is wrong, for a person")
    field: str | None = Field(description="dotted path of the field, e.g. obstacles[2].rate")
    details: list[dict[str, Any]] | None = Field(
        default=None, description="every problem pydantic found, when there were several"
    )


class ErrorBody(BaseModel):
    error: ErrorDetail


def _doc(text: str) -> dict[str, Any]:
    return {"model": ErrorBody, "description": text}


ERROR_RESPONSES: dict[int | str, dict[str, Any]] = {
    413: _doc("TOO_LARGE: the body, its nesting or the scenario is over a configured limit"),
    422: _doc("the scenario or request is invalid; `code` and `field` say how and where"),
    503: _doc("TIMEOUT: planning did not finish within the deadline"),
}

_HTTP_CODES = {
    400: "BAD_REQUEST",
    404: "NOT_FOUND",
    405: "METHOD_NOT_ALLOWED",
    406: "NOT_ACCEPTABLE",
    413: "TOO_LARGE",
    415: "UNSUPPORTED_MEDIA_TYPE",
}


def status_of(exc: CaplanError) -> int:
    """The HTTP status of a caplan error (checked subclass first)."""
    if isinstance(exc, LimitExceeded):
        return 413
    if isinstance(exc, PlanningTimeout):
        return 503
    if isinstance(exc, ScenarioError | PluginError):
        return 422
    return 422


def error_body(
    code: str,
    message: str,
    field: str | None = None,
    details: list[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """The one shape of an error, in a response or a stream's last line (``ErrorDetail``)."""
    body: dict[str, Any] = {"code": code, "message": message, "field": field}
    if details:
        body["details"] = _json_safe(details)
    return body


def caplan_error_body(exc: CaplanError) -> dict[str, Any]:
    return error_body(exc.code, exc.message, exc.field, exc.details or None)


def internal_error_body() -> dict[str, Any]:
    """What a client learns of a bug of ours (the traceback goes to the log only)."""
    return error_body("INTERNAL", "internal error; it has been logged")


def error_response(
    status: int,
    code: str,
    message: str,
    field: str | None = None,
    *,
    details: list[dict[str, Any]] | None = None,
    headers: dict[str, str] | None = None,
) -> JSONResponse:
    return _json_response(status, error_body(code, message, field, details), headers)


def _json_response(
    status: int, body: dict[str, Any], headers: dict[str, str] | None
) -> JSONResponse:
    return JSONResponse({"error": body}, status_code=status, headers=headers)


def _json_safe(value: Any) -> Any:
    """``value`` with what strict JSON cannot carry (NaN, inf, objects) as text.

    A rejected ``NaN`` rate comes back in ``details[].value``; sent as is it would be a 500.
    """
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if value is None or isinstance(value, str | int | float | bool):
        return value
    return repr(value)


def caplan_error_response(exc: CaplanError) -> JSONResponse:
    status = status_of(exc)
    headers = {"Retry-After": _TIMEOUT_RETRY_AFTER_S} if status == 503 else None
    return _json_response(status, caplan_error_body(exc), headers)


def _validation_response(exc: RequestValidationError) -> JSONResponse:
    errors = list(exc.errors())
    details = []
    for err in errors:
        loc = tuple(err.get("loc", ()))
        where = loc[0] if loc else "body"
        row: dict[str, Any] = {
            "field": format_loc(loc[1:]) or None,
            "in": where,
            "message": str(err.get("msg", "invalid")),
            "type": str(err.get("type", "")),
        }
        details.append(row)
    first = details[0] if details else {"field": None, "in": "body", "message": "invalid request"}
    code = "INVALID_SCENARIO" if first["in"] == "body" else "INVALID_REQUEST"
    message = str(first["message"])
    if first["in"] != "body" and first["field"]:
        message = f"{first['in']} parameter {first['field']}: {message}"
    if len(details) > 1:
        message += f" (and {len(details) - 1} more problem(s))"
    return error_response(422, code, message, first["field"], details=details)


async def _on_caplan_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, CaplanError)
    return caplan_error_response(exc)


async def _on_validation_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    return _validation_response(exc)


async def _on_http_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, StarletteHTTPException)
    code = _HTTP_CODES.get(exc.status_code, f"HTTP_{exc.status_code}")
    message = exc.detail if isinstance(exc.detail, str) else str(exc.detail)
    if exc.status_code == 404:
        message = f"no such endpoint: {request.method} {request.url.path}"
    elif exc.status_code == 405:
        message = f"{request.method} is not allowed on {request.url.path}"
    headers = dict(exc.headers) if exc.headers else None
    return error_response(exc.status_code, code, message, None, headers=headers)


async def _on_bug(request: Request, exc: Exception) -> JSONResponse:
    _log.exception("internal error on %s %s", request.method, request.url.path, exc_info=exc)
    return _json_response(500, internal_error_body(), None)


async def _on_client_gone(request: Request, exc: Exception) -> JSONResponse:
    # The client hung up while sending its body: nobody will read this answer, and it is
    # not a bug of ours (it was logged as an internal error with a traceback).
    _log.info("client left during the body of %s %s", request.method, request.url.path)
    return error_response(
        400, "CLIENT_DISCONNECTED", "the connection closed before the whole body arrived", None
    )


def install_error_handlers(app: FastAPI) -> None:
    app.add_exception_handler(ClientDisconnect, _on_client_gone)
    app.add_exception_handler(CaplanError, _on_caplan_error)
    app.add_exception_handler(RequestValidationError, _on_validation_error)
    app.add_exception_handler(StarletteHTTPException, _on_http_error)
    app.add_exception_handler(Exception, _on_bug)

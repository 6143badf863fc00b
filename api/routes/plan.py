"""``POST /v1/plan`` (the whole result) and ``POST /v1/plan/stream`` (one line per interval).

The stream is newline-delimited JSON (``application/x-ndjson``), one object per line:

    {"type": "interval", "index": 0, "interval": {...}}   as soon as each interval is planned
    {"type": "result", "result": {...}}                   last line: what /v1/plan answers
    {"type": "error", "error": {"code", "message", "field"}}  last line instead, if planning
                                                          failed after the stream began (TIMEOUT)

With agents (SPEC section 11) each interval line is one (re)planning time of the fleet: its
``interval.plans`` maps every agent planned then to its positions from ``start_time`` (``plan``
is empty), so a fleet manager gets every robot's new plan in one line.

Bad input is found before the first line, so it is an ordinary 4xx, not a stream.
"""

from __future__ import annotations

import asyncio
import json
import logging
import threading
from collections.abc import AsyncIterator
from typing import Annotated, Any

from fastapi import APIRouter, Query, Request
from fastapi.responses import Response, StreamingResponse

from caplan.errors import CaplanError
from caplan.result import Interval

from .. import formats
from ..body import read_body
from ..deps import ServiceDep
from ..errors import ERROR_RESPONSES, caplan_error_body, internal_error_body
from ..examples import openapi_examples
from ..jobs import plan_job, prepare_job, run_job
from ..openapi import json_body

__all__ = ["plan_route", "plan_stream_route", "router"]

_log = logging.getLogger("caplan.api")

router = APIRouter(prefix="/v1", tags=["planning"])

_NDJSON = "application/x-ndjson"


def _plan_answers() -> dict[int | str, dict[str, Any]]:
    """The 200 answer in each format ``caplan.io.exports`` offers (JSON alone without it)."""
    result = {"$ref": "#/components/schemas/Result"}
    content: dict[str, Any] = {"application/json": {"schema": result}}
    for name, media in formats.available().items():
        if name == formats.JSON:
            continue
        if media == "application/json":  # e.g. ros-path: JSON, but not the result
            content[media] = {"schema": {"anyOf": [result, {"type": "object"}]}}
        elif media.endswith("+json"):  # e.g. GeoJSON: a JSON document, not a string
            content.setdefault(media, {"schema": {"type": "object"}})
        else:
            content.setdefault(media, {"schema": {"type": "string"}})
    text = "the result (SPEC section 6); other formats with ?format= or Accept"
    return {200: {"description": text, "content": content}, **ERROR_RESPONSES}


@router.post(
    "/plan",
    response_class=Response,
    responses=_plan_answers(),
    summary="Plan and simulate a scenario",
    openapi_extra=json_body("Scenario", openapi_examples()),
)
async def plan_route(
    request: Request,
    service: ServiceDep,
    fmt: Annotated[
        str | None,
        Query(
            alias="format",
            description="answer format; default json (or from Accept)",
            json_schema_extra={"enum": list(formats.available())},
        ),
    ] = None,
) -> Response:
    """The result of SPEC section 6. "No path" is a 200 with ``status: no_path``."""
    chosen = formats.choose(fmt, request.headers.get("accept"))
    raw = await read_body(request, service.settings.max_body_bytes)

    def job(deadline: float) -> tuple[bytes, str]:
        scenario, result = plan_job(raw, service, deadline)
        # Serialised in the thread too, straight to bytes: answers can be megabytes.
        return formats.render(result, chosen, scenario.grid)

    body, media = await service.pool.run(job, service.pool.deadline())
    return Response(content=body, media_type=media)


class _ClientGone(Exception):
    """Raised inside the planning thread to stop a run nobody is reading any more."""


def _line(payload: dict[str, Any]) -> bytes:
    return json.dumps(payload, separators=(",", ":")).encode() + b"\n"


@router.post(
    "/plan/stream",
    response_class=StreamingResponse,
    responses={
        **ERROR_RESPONSES,
        200: {
            "description": "_NDJSON: interval lines, then one result (or error) line",
            "content": {
                _NDJSON: {
                    "schema": {
                        "oneOf": [
                            {"$ref": "#/components/schemas/IntervalLine"},
                            {"$ref": "#/components/schemas/ResultLine"},
                            {"$ref": "#/components/schemas/StreamErrorLine"},
                        ]
                    }
                }
            },
        },
    },
    summary="Plan a scenario, streaming each interval as it is planned",
    openapi_extra=json_body("Scenario", openapi_examples()),
)
async def plan_stream_route(request: Request, service: ServiceDep) -> StreamingResponse:
    raw = await read_body(request, service.settings.max_body_bytes)
    deadline = service.pool.deadline()
    world = await service.pool.run(lambda _d: prepare_job(raw, service), deadline)

    loop = asyncio.get_running_loop()
    queue: asyncio.Queue[bytes | None] = asyncio.Queue()
    gone = threading.Event()
    count = 0

    def on_interval(interval: Interval) -> None:  # runs in the planning thread
        nonlocal count
        if gone.is_set():
            raise _ClientGone
        # Serialised here, in the thread: a long plan takes a while, the event loop must not wait.
        line = b'{"type":"interval","index":%d,"interval":%s}\n' % (
            count,
            formats.result_json(interval),
        )
        count += 1
        loop.call_soon_threadsafe(queue.put_nowait, line)

    def job(deadline: float) -> bytes:
        result = run_job(world, deadline, on_interval)
        return b'{"type":"result","result":%s}\n' % formats.result_json(result)

    async def produce() -> None:
        try:
            last = await service.pool.run(job, deadline)
        except CaplanError as exc:
            last = _line({"type": "error", "error": caplan_error_body(exc)})
        except _ClientGone:  # pragma: no cover - nobody reads this any more
            last = b""
        except Exception:  # a bug of ours: logged, and the client still gets a last line
            _log.exception("internal error while streaming a plan")
            last = _line({"type": "error", "error": internal_error_body()})
        queue.put_nowait(last)
        queue.put_nowait(None)

    async def lines() -> AsyncIterator[bytes]:
        task = asyncio.create_task(produce())
        try:
            while (item := await queue.get()) is not None:
                yield item
            await task
        finally:
            gone.set()
            task.cancel()

    return StreamingResponse(lines(), media_type=_NDJSON, headers={"X-Accel-Buffering": "no"})

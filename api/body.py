"""Reading a request body safely: size first (before any parsing), then JSON, then depth.

The bytes are read on the event loop (it only waits on the socket); ``parse_json`` is CPU work
and runs in the planning thread with the rest of the request.
"""

from __future__ import annotations

import json
import re
from typing import Any

import numpy as np
from starlette.requests import Request

from caplan.errors import LimitExceeded, ScenarioError

__all__ = ["json_depth", "parse_json", "read_body"]

# A JSON string, written so the regex runs in linear time on long strings (walls rows).
_STRING = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_OPEN = np.frombuffer(b"[{", dtype=np.uint8)
_CLOSE = np.frombuffer(b"]}", dtype=np.uint8)


async def read_body(request: Request, max_bytes: int) -> bytes:
    """The whole body, or ``LimitExceeded`` as soon as it is known to be over ``max_bytes``."""
    declared = request.headers.get("content-length")
    if declared is not None and declared.strip().isdigit() and int(declared) > max_bytes:
        raise LimitExceeded(
            f"request body of {int(declared)} bytes is over the limit of {max_bytes} bytes "
            "(CAPLAN_MAX_BODY_BYTES)"
        )
    chunks: list[bytes] = []
    size = 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > max_bytes:  # chunked or lying Content-Length: stop reading at once
            raise LimitExceeded(
                f"request body is over the limit of {max_bytes} bytes (CAPLAN_MAX_BODY_BYTES)"
            )
        chunks.append(chunk)
    return b"".join(chunks)


def json_depth(raw: bytes) -> int:
    """The deepest nesting of arrays/objects in valid JSON ``raw`` (0 for a scalar)."""
    bare = np.frombuffer(_STRING.sub(b'""', raw), dtype=np.uint8)
    step = np.isin(bare, _OPEN).astype(np.int32) - np.isin(bare, _CLOSE).astype(np.int32)
    return int(np.cumsum(step).max()) if step.size else 0


def parse_json(raw: bytes, max_depth: int) -> Any:
    """Decode ``raw``; malformed JSON is ``ScenarioError(code=MALFORMED_JSON)``."""
    if not raw.strip():
        raise ScenarioError("the request body is empty; send a JSON object", code="MALFORMED_JSON")
    try:
        data = json.loads(raw)
    except RecursionError:
        raise LimitExceeded(
            f"JSON nested deeper than the limit of {max_depth} levels (CAPLAN_MAX_JSON_DEPTH)"
        ) from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"the body is not UTF-8 text: {exc.reason} at byte {exc.start}", code="MALFORMED_JSON"
        ) from None
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            f"the body is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}",
            code="MALFORMED_JSON",
        ) from None
    except ValueError as exc:  # e.g. an integer literal of more than 4300 digits
        raise ScenarioError(f"the body is not usable JSON: {exc}", code="MALFORMED_JSON") from None
    depth = json_depth(raw)
    if depth > max_depth:
        raise LimitExceeded(
            f"JSON nested {depth} levels deep, over the limit of {max_depth} "
            "(CAPLAN_MAX_JSON_DEPTH)"
        )
    return data

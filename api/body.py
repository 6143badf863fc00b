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

# What is left of valid JSON once its strings' escaped backslashes and quotes are gone: keeping
# only quotes and brackets (C-speed ``translate``), a string is a pair of quotes with brackets at
# most between them, and removing those pairs leaves the structure's brackets alone.
_ESCAPED_BACKSLASH, _ESCAPED_QUOTE = b"\\\\", b'\\"'
_NOT_STRUCTURE = bytes(c for c in range(256) if c not in b'"[]{}')
_STRING = re.compile(rb'"[^"]*"')
_STEP = np.zeros(256, dtype=np.int32)
_STEP[list(b"[{")] = 1
_STEP[list(b"]}")] = -1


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
    # In valid JSON a backslash only appears in a string and always starts an escape pair.
    unescaped = raw.replace(_ESCAPED_BACKSLASH, b"").replace(_ESCAPED_QUOTE, b"")
    brackets = _STRING.sub(b"", unescaped.translate(None, _NOT_STRUCTURE))
    if not brackets:
        return 0
    return int(np.cumsum(_STEP[np.frombuffer(brackets, dtype=np.uint8)]).max())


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

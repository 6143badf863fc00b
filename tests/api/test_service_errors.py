"""Every error has the body {"error": {"code", "message", "field"}} and the documented status."""

from __future__ import annotations

import json
from typing import Any

import httpx
import pytest
from service_helpers import ClientFactory, example

pytestmark = pytest.mark.anyio

OPEN = {"grid": {"walls": ["....", "....", "...."]}, "start": [0, 0], "goal": [3, 2]}


def with_(**changes: Any) -> dict[str, Any]:
    return {**json.loads(json.dumps(OPEN)), **changes}


CASES: list[tuple[str, str, Any, int, str, str | None]] = [
    # (id, path, body (bytes are sent as is), status, code, field)
    ("malformed", "/v1/plan", b'{"grid": ', 422, "MALFORMED_JSON", None),
    ("empty body", "/v1/plan", b"", 422, "MALFORMED_JSON", None),
    ("not utf-8", "/v1/plan", b'{"a": "\xff\xfe"}', 422, "MALFORMED_JSON", None),
    (
        "huge int literal",
        "/v1/plan",
        b'{"start": ' + b"9" * 5000 + b"}",
        422,
        "MALFORMED_JSON",
        None,
    ),
    ("array body", "/v1/plan", [1, 2], 422, "INVALID_SCENARIO", None),
    (
        "wrong type",
        "/v1/plan",
        with_(obstacles=[{"cells": [[1, 1]], "rate": "fast"}]),
        422,
        "INVALID_SCENARIO",
        "obstacles[0].rate",
    ),
    (
        "rate zero",
        "/v1/plan",
        with_(obstacles=[{"cells": [[1, 1]], "rate": 0}]),
        422,
        "INVALID_SCENARIO",
        "obstacles[0].rate",
    ),
    (
        "rate NaN",
        "/v1/plan",
        b'{"grid": {"walls": ["...."]}, "start": [0, 0], "goal": [3, 0], '
        b'"obstacles": [{"cells": [[1, 0]], "rate": NaN}]}',
        422,
        "INVALID_SCENARIO",
        "obstacles[0].rate",
    ),
    (
        "missing goal",
        "/v1/plan",
        {"grid": OPEN["grid"], "start": [0, 0]},
        422,
        "INVALID_SCENARIO",
        "goal",
    ),
    (
        "start on a wall",
        "/v1/plan",
        with_(grid={"walls": ["@...", "....", "...."]}),
        422,
        "START_OCCUPIED",
        "start",
    ),
    (
        "goal in an obstacle",
        "/v1/plan",
        with_(obstacles=[{"cells": [[3, 2]], "rate": 1}]),
        422,
        "GOAL_OCCUPIED",
        "goal",
    ),
    ("goal outside", "/v1/plan", with_(goal=[9, 9]), 422, "OUTSIDE_GRID", "goal"),
    (
        "unknown heuristic",
        "/v1/plan",
        with_(planner={"heuristic": "psychic"}),
        422,
        "UNKNOWN_PLUGIN",
        "planner.heuristic.name",
    ),
    (
        "too many cells",
        "/v1/plan",
        with_(grid={"width": 3000, "height": 3000}),
        413,
        "TOO_LARGE",
        "grid",
    ),
    ("too deep", "/v1/plan", b'{"name": ' + b"[" * 40 + b"]" * 40 + b"}", 413, "TOO_LARGE", None),
    (
        "predict negative at",
        "/v1/predict",
        {"scenario": OPEN, "at": -1},
        422,
        "INVALID_SCENARIO",
        "at",
    ),
    (
        "predict bad scenario",
        "/v1/predict",
        {"scenario": with_(goal=[9, 9]), "at": 1},
        422,
        "OUTSIDE_GRID",
        "scenario.goal",
    ),
    (
        "predict unknown key",
        "/v1/predict",
        {"scenario": OPEN, "at": 1, "when": 2},
        422,
        "INVALID_SCENARIO",
        "when",
    ),
    ("stream malformed", "/v1/plan/stream", b"[", 422, "MALFORMED_JSON", None),
]


@pytest.mark.parametrize(
    ("path", "body", "status", "code", "field"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
async def test_bad_input(
    make_client: ClientFactory, path: str, body: Any, status: int, code: str, field: str | None
) -> None:
    content = body if isinstance(body, bytes) else json.dumps(body).encode()
    async with make_client(max_cells=1_000_000) as client:
        r = await client.post(path, content=content, headers={"Content-Type": "application/json"})
    assert r.status_code == status, r.text
    error = r.json()["error"]
    assert error["code"] == code
    assert error["field"] == field
    assert isinstance(error["message"], str) and len(error["message"]) > 10


async def test_body_over_the_limit_by_content_length(make_client: ClientFactory) -> None:
    body = json.dumps(with_(name="x" * 5000)).encode()
    async with make_client(max_body_bytes=1000) as client:
        r = await client.post("/v1/plan", content=body)
    assert r.status_code == 413
    assert r.json()["error"]["code"] == "TOO_LARGE"
    assert "1000 bytes" in r.json()["error"]["message"]


async def test_body_over_the_limit_when_chunked(make_client: ClientFactory) -> None:
    async def chunks() -> Any:  # no Content-Length: the size is only known while reading
        for _ in range(50):
            yield b" " * 100

    async with make_client(max_body_bytes=1000) as client:
        r = await client.post("/v1/plan", content=chunks())
    assert r.status_code == 413
    assert r.json()["error"]["code"] == "TOO_LARGE"


async def test_timeout_is_503_with_code_timeout(make_client: ClientFactory) -> None:
    # A deadline already past when the planning thread starts: TIMEOUT, deterministically.
    async with make_client(plan_timeout_s=1e-9) as client:
        r = await client.post("/v1/plan", json=example("quickstart"))
    assert r.status_code == 503
    assert r.headers["retry-after"] == "1"
    assert r.json()["error"]["code"] == "TIMEOUT"


@pytest.mark.parametrize(
    ("method", "path", "status", "code"),
    [
        ("GET", "/nowhere", 404, "NOT_FOUND"),
        ("GET", "/v1/plan", 405, "METHOD_NOT_ALLOWED"),
        ("DELETE", "/healthz", 405, "METHOD_NOT_ALLOWED"),
    ],
)
async def test_http_errors_share_the_shape(
    make_client: ClientFactory, method: str, path: str, status: int, code: str
) -> None:
    async with make_client() as client:
        r = await client.request(method, path)
    assert r.status_code == status
    assert set(r.json()["error"]) == {"code", "message", "field"}
    assert r.json()["error"]["code"] == code


async def test_unknown_format_names_the_known_ones(make_client: ClientFactory) -> None:
    async with make_client() as client:
        r = await client.post("/v1/plan", params={"format": "pdf"}, json=OPEN)
    assert r.status_code == 422
    assert r.json()["error"]["code"] == "INVALID_REQUEST"
    assert r.json()["error"]["field"] == "format"
    assert "json" in r.json()["error"]["message"]


async def test_a_bug_is_a_generic_500(
    make_client: ClientFactory, monkeypatch: pytest.MonkeyPatch
) -> None:
    from caplan.api.routes import plan as plan_routes

    def broken(*args: Any) -> Any:
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(plan_routes, "plan_job", broken)
    settings = {"warm_up": False}
    from caplan.api.app import create_app
    from caplan.api.settings import Settings

    app = create_app(Settings(**settings))
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app, raise_app_exceptions=False)
        async with httpx.AsyncClient(transport=transport, base_url="http://t") as client:
            r = await client.post("/v1/plan", json=OPEN)
    assert r.status_code == 500
    assert r.json() == {
        "error": {
            "code": "INTERNAL",
            "message": "internal error; it has been logged",
            "field": None,
        }
    }

"""The routes through httpx against the app: answers equal ``caplan.plan`` for the same input."""

from __future__ import annotations

import json
from typing import Any

import pytest
from service_helpers import EXAMPLES_DIR, ClientFactory, example

import caplan
from caplan.grid import walls_rows
from caplan.registry import discover

pytestmark = pytest.mark.anyio

EXAMPLE_NAMES = sorted(p.stem for p in EXAMPLES_DIR.glob("*.json"))


def without_timing(result: dict[str, Any]) -> dict[str, Any]:
    out = json.loads(json.dumps(result))
    out["stats"].pop("planning_ms")
    return out


async def test_healthz(make_client: ClientFactory) -> None:
    async with make_client() as client:
        r = await client.get("/healthz")
    assert r.status_code == 200
    body = r.json()
    assert body["status"] == "ok"
    assert body["version"] == caplan.__version__
    assert body["plugins"]["ok"] >= 10


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
async def test_plan_equals_library(make_client: ClientFactory, name: str) -> None:
    scenario = example(name)
    expected = caplan.plan(scenario).model_dump(mode="json")
    async with make_client() as client:
        r = await client.post("/v1/plan", json=scenario)
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "application/json"
    assert without_timing(r.json()) == without_timing(expected)


async def test_stream_lines_are_the_intervals_then_the_result(make_client: ClientFactory) -> None:
    scenario = example("paper-fig2-four-obstacles-one-added")
    expected = caplan.plan(scenario).model_dump(mode="json")
    async with (
        make_client() as client,
        client.stream("POST", "/v1/plan/stream", json=scenario) as r,
    ):
        assert r.status_code == 200
        assert r.headers["content-type"].startswith("application/x-ndjson")
        lines = [json.loads(line) async for line in r.aiter_lines() if line]
    *intervals, last = lines
    assert [line["type"] for line in intervals] == ["interval"] * len(expected["intervals"])
    assert [line["index"] for line in intervals] == list(range(len(intervals)))
    assert [line["interval"] for line in intervals] == expected["intervals"]
    assert last["type"] == "result"
    assert without_timing(last["result"]) == without_timing(expected)


async def test_stream_bad_input_is_a_plain_4xx(make_client: ClientFactory) -> None:
    scenario = {"grid": {"walls": ["...", ".@."]}, "start": [1, 1], "goal": [0, 0]}
    async with make_client() as client:
        r = await client.post("/v1/plan/stream", json=scenario)
    assert r.status_code == 422
    assert r.json()["error"] == {
        "code": "START_OCCUPIED",
        "message": r.json()["error"]["message"],
        "field": "start",
    }


async def test_stream_failure_after_start_is_an_error_line(
    make_client: ClientFactory, monkeypatch: pytest.MonkeyPatch
) -> None:
    from caplan.api.routes import plan as plan_routes

    from caplan.engine import run
    from caplan.errors import PlanningTimeout

    def first_interval_then_timeout(world: Any, deadline: float, on_interval: Any) -> Any:
        def once(interval: Any) -> None:
            on_interval(interval)
            raise PlanningTimeout("planning did not finish within the deadline")

        return run(world, on_interval=once)

    monkeypatch.setattr(plan_routes, "run_job", first_interval_then_timeout)
    async with make_client() as client:
        r = await client.post("/v1/plan/stream", json=example("quickstart"))
    lines = [json.loads(line) for line in r.text.splitlines()]
    assert r.status_code == 200
    assert [line["type"] for line in lines] == ["interval", "error"]
    assert lines[1]["error"]["code"] == "TIMEOUT"


async def test_predict_equals_library(make_client: ClientFactory) -> None:
    scenario = example("paper-fig4-four-plus-two")
    expected = walls_rows(caplan.predict(scenario, 30))
    async with make_client() as client:
        r = await client.post("/v1/predict", json={"scenario": scenario, "at": 30})
    assert r.status_code == 200
    assert r.json() == {"time": 30, "occupied": expected}


async def test_plugins_lists_the_registry(make_client: ClientFactory) -> None:
    async with make_client() as client:
        r = await client.get("/v1/plugins")
    assert r.status_code == 200
    assert r.json() == json.loads(json.dumps(discover().describe()))


async def test_no_path_is_a_200_result(make_client: ClientFactory) -> None:
    scenario = {"grid": {"walls": ["..@..", "..@..", "..@.."]}, "start": [0, 0], "goal": [4, 0]}
    async with make_client() as client:
        r = await client.post("/v1/plan", json=scenario)
    assert r.status_code == 200
    assert r.json()["status"] == "no_path"
    assert r.json()["arrival_time"] is None


async def test_format_csv_through_query_and_accept(make_client: ClientFactory) -> None:
    pytest.importorskip("caplan.io.exports")
    from caplan.io.exports import Georef, export_result

    scenario = example("quickstart")
    model = caplan.load_scenario(scenario)
    expected = export_result(caplan.plan(model), "csv", georef=Georef.from_grid(model.grid))
    async with make_client() as client:
        by_query = await client.post("/v1/plan", params={"format": "csv"}, json=scenario)
        by_accept = await client.post("/v1/plan", headers={"Accept": "text/csv"}, json=scenario)
        fallback = await client.post("/v1/plan", headers={"Accept": "image/avif"}, json=scenario)
    for r in (by_query, by_accept):
        assert r.status_code == 200
        assert r.headers["content-type"].startswith("text/csv")
        assert r.text == expected
    assert fallback.headers["content-type"] == "application/json"


async def test_cors_is_off_by_default_and_on_when_configured(make_client: ClientFactory) -> None:
    preflight = {
        "Origin": "https://fleet.example",
        "Access-Control-Request-Method": "POST",
        "Access-Control-Request-Headers": "content-type",
    }
    async with make_client() as client:
        off = await client.options("/v1/plan", headers=preflight)
    async with make_client(cors_origins="https://fleet.example") as client:
        on = await client.options("/v1/plan", headers=preflight)
    assert "access-control-allow-origin" not in off.headers
    assert on.headers["access-control-allow-origin"] == "https://fleet.example"

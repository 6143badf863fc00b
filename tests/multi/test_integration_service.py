"""Fleets through the HTTP service: /v1/plan, the stream, 413 and 422 with the field named."""

from __future__ import annotations

import asyncio
import concurrent.futures
import functools
import json
import sys
from collections.abc import Callable, Coroutine
from pathlib import Path
from typing import Any

import pytest

import caplan

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "api"))
from service_helpers import app_client, example


def own_loop(test: Callable[..., Coroutine[Any, Any, None]]) -> Callable[..., None]:
    """Run an async test in a thread of its own, so in an event loop of its own: the browser
    tests' Playwright keeps a loop running in the main thread for the rest of the session."""

    @functools.wraps(test)
    def run(*args: Any, **kwargs: Any) -> None:
        with concurrent.futures.ThreadPoolExecutor(1) as pool:
            pool.submit(lambda: asyncio.run(test(*args, **kwargs))).result()

    return run


def without_timing(result: dict[str, Any]) -> dict[str, Any]:
    out = json.loads(json.dumps(result))
    out["stats"].pop("planning_ms")
    return out


SURPRISED = {
    **example("fleet-warehouse-fire"),
    "events": [{"at": 4, "type": "add_obstacle", "obstacle": {"cells": [[12, 6]], "rate": 0.2}}],
}


@own_loop
async def test_plan_answers_what_the_library_does() -> None:
    scenario = example("fleet-warehouse-fire")
    expected = caplan.plan(scenario).model_dump(mode="json")
    async with app_client() as client:
        r = await client.post("/v1/plan", json=scenario)
    assert r.status_code == 200, r.text
    assert without_timing(r.json()) == without_timing(expected)
    assert len(r.json()["agents"]) == 6


@own_loop
async def test_the_stream_has_one_line_per_interval_with_every_agents_plan() -> None:
    expected = caplan.plan(SURPRISED).model_dump(mode="json")
    assert len(expected["intervals"]) == 2
    async with (
        app_client() as client,
        client.stream("POST", "/v1/plan/stream", json=SURPRISED) as r,
    ):
        assert r.status_code == 200
        lines = [json.loads(line) async for line in r.aiter_lines() if line]
    *intervals, last = lines
    assert [line["interval"] for line in intervals] == expected["intervals"]
    assert set(intervals[0]["interval"]["plans"]) == {f"robot{i}" for i in range(6)}
    assert last["type"] == "result"
    assert without_timing(last["result"]) == without_timing(expected)


@own_loop
async def test_too_many_agents_is_413() -> None:
    async with app_client(max_agents=5) as client:
        r = await client.post("/v1/plan", json=example("fleet-warehouse-fire"))
    assert r.status_code == 413
    assert r.json()["error"]["field"] == "agents"


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"planner": {"name": "adaptive"}}, "planner.name"),
        ({"start": [0, 0]}, "agents"),
        ({"multi": {"at_goal": "stay", "order": "sideways"}}, "multi.order"),
    ],
)
@own_loop
async def test_bad_fleets_are_422_naming_the_field(change: dict[str, Any], field: str) -> None:
    scenario = {**example("fleet-warehouse-fire"), **change}
    async with app_client() as client:
        r = await client.post("/v1/plan", json=scenario)
    assert r.status_code == 422, r.text
    assert r.json()["error"]["field"] == field


@own_loop
async def test_a_bad_agent_cell_is_422_naming_the_agent() -> None:
    scenario = example("fleet-warehouse-fire")
    scenario["agents"][2]["goal"] = [1, 1]  # a shelf
    async with app_client() as client:
        r = await client.post("/v1/plan", json=scenario)
    assert r.status_code == 422
    assert r.json()["error"]["field"] == "agents[2].goal"

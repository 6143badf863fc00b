"""A plan runs in a planning thread: /healthz and other plans are answered while it runs.

The slow plan is held on a gate that the test opens only after the other answers arrived, so
the order is certain, not a race. (tests/api/test_deadlines.py does it with a real 4-million-cell
maze against a real server.)
"""

from __future__ import annotations

import asyncio
import threading
from typing import Any

import pytest
from service_helpers import ClientFactory, example

pytestmark = pytest.mark.anyio


def _hold_plans_named_held(
    monkeypatch: pytest.MonkeyPatch,
) -> tuple[threading.Event, threading.Event]:
    """Plans of a scenario named "held" wait in their planning thread until ``gate`` is set;
    ``entered`` says one has started waiting. Other plans run as usual."""
    from caplan.api.routes import plan as plan_routes

    gate = threading.Event()
    entered = threading.Event()
    real_plan_job = plan_routes.plan_job

    def held(raw: bytes, service: Any, deadline: float) -> Any:
        if b'"held"' in raw:
            entered.set()
            assert gate.wait(timeout=30), "the test never opened the gate"
        return real_plan_job(raw, service, deadline)

    monkeypatch.setattr(plan_routes, "plan_job", held)
    return gate, entered


async def test_healthz_and_small_plans_answer_while_a_plan_runs(
    make_client: ClientFactory, monkeypatch: pytest.MonkeyPatch
) -> None:
    gate, entered = _hold_plans_named_held(monkeypatch)
    slow_body = {**example("quickstart"), "name": "held"}
    order: list[str] = []
    async with make_client(plan_timeout_s=60, plan_concurrency=2) as client:

        async def slow() -> Any:
            r = await client.post("/v1/plan", json=slow_body)
            order.append("slow")
            return r

        task = asyncio.create_task(slow())
        while not entered.is_set():  # the slow request holds a planning thread now
            await asyncio.sleep(0.01)
        health = await client.get("/healthz")
        order.append("healthz")
        small = await client.post("/v1/plan", json=example("quickstart"))
        order.append("small")
        gate.set()
        held_answer = await task
    assert order == ["healthz", "small", "slow"]
    assert health.status_code == 200
    assert small.status_code == 200 and small.json()["status"] == "reached"
    assert held_answer.status_code == 200 and held_answer.json()["status"] == "reached"


async def test_a_queued_request_times_out_instead_of_waiting_forever(
    make_client: ClientFactory, monkeypatch: pytest.MonkeyPatch
) -> None:
    gate, entered = _hold_plans_named_held(monkeypatch)
    # One planning thread, held; a second request waits for it and must get TIMEOUT.
    async with make_client(plan_timeout_s=0.3, plan_concurrency=1) as client:
        task = asyncio.create_task(
            client.post("/v1/plan", json={**example("quickstart"), "name": "held"})
        )
        while not entered.is_set():
            await asyncio.sleep(0.01)
        queued = await client.post("/v1/plan", json=example("quickstart"))
        gate.set()
        await task
    assert queued.status_code == 503
    assert queued.json()["error"]["code"] == "TIMEOUT"

"""The service takes ensembles and margins: probability maps, members limit, field names."""

from __future__ import annotations

from typing import Any

import pytest
from service_helpers import ClientFactory

import caplan

pytestmark = pytest.mark.anyio

TWO: dict[str, Any] = {
    "grid": {"walls": ["....."] * 3},
    "start": [0, 0],
    "goal": [4, 2],
    "ensemble": 4,
    "obstacles": [{"cells": [[4, 0]], "rate": 1, "appears_at": [1, 2, 3, 50]}],
}


async def test_predict_probability(make_client: ClientFactory) -> None:
    # First in this process: the kernels compile here, not inside the service's deadline (the
    # service compiles them at start; this client skips that warm-up).
    expected = caplan.predict(TWO, 2, probability=True).tolist()
    async with make_client() as client:
        r = await client.post("/v1/predict", json={"scenario": TWO, "at": 2, "probability": True})
        bad = await client.post("/v1/predict", json={"scenario": TWO, "at": 2, "probability": 3})
    assert r.status_code == 200
    assert r.json()["probability"] == expected
    assert bad.status_code == 422 and bad.json()["error"]["field"] == "probability"


async def test_ensemble_errors(make_client: ClientFactory) -> None:
    wrong = {**TWO, "obstacles": [{"cells": [[4, 0]], "rate": [1, 2]}]}
    async with make_client(max_members=3) as client:
        over = await client.post("/v1/plan", json=TWO)
        length = await client.post(
            "/v1/plan", json={**wrong, "ensemble": 2, "planner": {"confidence": 2}}
        )
        lists = await client.post("/v1/plan", json={**wrong, "ensemble": 3})
        ok = await client.post("/v1/plan", json={**TWO, "ensemble": 1, "obstacles": []})
    assert over.status_code == 413 and over.json()["error"]["field"] == "ensemble"
    assert length.status_code == 422 and length.json()["error"]["field"] == "planner.confidence"
    assert lists.status_code == 422 and lists.json()["error"]["field"] == "obstacles[0].rate"
    assert ok.status_code == 200 and ok.json()["verified"]["survival"] == 1.0


async def test_plan_reports_margins(make_client: ClientFactory) -> None:
    sc = {**TWO, "robot": {"margin": 1}, "planner": {"name": "max_margin", "confidence": 0.5}}
    async with make_client() as client:
        r = await client.post("/v1/plan", json=sc)
    body = r.json()
    assert r.status_code == 200, body
    assert body == caplan.plan(sc).model_dump(mode="json") | {"stats": body["stats"]}
    assert all("margin" in i for i in body["intervals"])

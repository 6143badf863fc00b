"""POST /v1/render draws ensembles (P(occupied at t) for ``at``, the path in margin colours)
and fleets: the same bytes as caplan.render.render_png, bad ``at`` a 422 naming it."""

from __future__ import annotations

from typing import Any

import pytest
from service_helpers import ClientFactory

pytest.importorskip("matplotlib")
pytest.importorskip("PIL")

from caplan.render import render_png

pytestmark = pytest.mark.anyio

WALLS = ["........", "........", "..@@@@..", "........", "........"]

ENSEMBLE: dict[str, Any] = {
    "name": "two members",
    "grid": {"walls": WALLS},
    "start": [0, 4],
    "goal": [7, 4],
    "ensemble": 2,
    "obstacles": [{"id": "fire", "cells": [[4, 0]], "rate": [1, 0.5], "appears_at": [0, 3]}],
    "planner": {"name": "exact_time", "confidence": 0.5},
}

FLEET: dict[str, Any] = {
    "name": "two agents",
    "grid": {"walls": WALLS},
    "agents": [
        {"id": "a", "start": [0, 0], "goal": [[7, 4], [0, 4]]},
        {"id": "b", "start": [7, 0], "goal": [0, 4]},
    ],
    "obstacles": [{"cells": [[4, 0]], "rate": 0.2, "max_extent": 1}],
}


async def test_render_an_ensemble_at_t(make_client: ClientFactory) -> None:
    async with make_client() as client:
        at = await client.post("/v1/render", params={"at": 4, "width": 500}, json=ENSEMBLE)
        whole = await client.post("/v1/render", json=ENSEMBLE)
    assert at.status_code == 200, at.text
    assert at.headers["content-type"] == "image/png"
    assert at.content == render_png(ENSEMBLE, at=4, width_px=500).data
    assert whole.status_code == 200 and whole.content == render_png(ENSEMBLE).data
    assert at.content != whole.content


async def test_render_a_fleet(make_client: ClientFactory) -> None:
    async with make_client() as client:
        r = await client.post("/v1/render", params={"at": 2}, json=FLEET)
    assert r.status_code == 200, r.text
    assert r.content == render_png(FLEET, at=2).data


@pytest.mark.parametrize("at", [-1, "soon", 10**30])
async def test_render_bad_at_is_422(make_client: ClientFactory, at: Any) -> None:
    async with make_client() as client:
        r = await client.post("/v1/render", params={"at": at}, json=ENSEMBLE)
    assert r.status_code == 422, r.text
    assert r.json()["error"]["field"] == "at"


async def test_render_a_bad_ensemble_names_the_field(make_client: ClientFactory) -> None:
    wrong = {**ENSEMBLE, "obstacles": [{"cells": [[4, 0]], "rate": [1, 0.5, 0.2]}]}
    async with make_client() as client:
        r = await client.post("/v1/render", params={"at": 2}, json=wrong)
    assert r.status_code == 422, r.text
    assert r.json()["error"]["field"] == "obstacles[0].rate"

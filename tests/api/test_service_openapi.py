"""The OpenAPI document: valid, complete, and its request examples are valid scenarios."""

from __future__ import annotations

from typing import Any

import pytest
from openapi_spec_validator import validate
from service_helpers import ClientFactory

import caplan

pytestmark = pytest.mark.anyio


async def fetch(make_client: ClientFactory, path: str) -> Any:
    async with make_client() as client:
        r = await client.get(path)
    assert r.status_code == 200
    return r


async def test_document_is_valid_openapi(make_client: ClientFactory) -> None:
    doc = (await fetch(make_client, "/openapi.json")).json()
    validate(doc)
    assert doc["openapi"].startswith("3.")
    operations = {(m.upper(), p) for p, item in doc["paths"].items() for m in item}
    assert {
        ("POST", "/v1/plan"),
        ("POST", "/v1/plan/stream"),
        ("POST", "/v1/predict"),
        ("GET", "/v1/plugins"),
        ("GET", "/healthz"),
    } <= operations
    schemas = doc["components"]["schemas"]
    for name in ("Scenario", "Result", "ErrorBody", "IntervalLine", "ResultLine"):
        assert name in schemas


async def test_examples_are_the_paper_scenarios_and_plan(make_client: ClientFactory) -> None:
    doc = (await fetch(make_client, "/openapi.json")).json()
    body = doc["paths"]["/v1/plan"]["post"]["requestBody"]["content"]["application/json"]
    assert body["schema"] == {"$ref": "#/components/schemas/Scenario"}
    examples = body["examples"]
    assert sum(name.startswith("paper-fig") for name in examples) == 4
    for example in examples.values():
        assert caplan.plan(example["value"]).status == "reached"
    predict = doc["paths"]["/v1/predict"]["post"]["requestBody"]["content"]["application/json"]
    for example in predict["examples"].values():
        assert set(example["value"]) == {"scenario", "at"}


async def test_docs_page(make_client: ClientFactory) -> None:
    r = await fetch(make_client, "/docs")
    assert "swagger" in r.text.lower()

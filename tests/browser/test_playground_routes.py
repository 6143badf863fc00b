"""The service endpoints the playground added, in process (no browser): /v1/field against the
library's own field, /v1/scenarios against the example files, /v1/limits against the settings,
and the page's files shipped and guarded."""

from __future__ import annotations

import base64
import fnmatch
import json
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from browser_support import REPO
from caplan.api.examples import scenarios
from caplan.api.routes.field import NEVER_INT32, pack_field
from caplan.api.settings import Settings
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import caplan
from caplan.field import NEVER


@pytest.fixture(scope="module")
def client(server: str) -> Iterator[httpx.Client]:
    """A client of the session's real ``caplan serve`` (settings from this environment)."""
    with httpx.Client(base_url=server, timeout=60) as c:
        yield c


def unpack(body: dict[str, Any]) -> np.ndarray:
    assert (body["dtype"], body["byteorder"], body["never"]) == ("int32", "little", NEVER_INT32)
    raw = np.frombuffer(base64.b64decode(body["data"]), dtype="<i4")
    return raw.reshape(body["height"], body["width"]).astype(np.int64)


@pytest.mark.parametrize("name", sorted(scenarios()))
def test_field_is_the_librarys_true_field(client: httpx.Client, name: str) -> None:
    scenario = scenarios()[name]
    r = client.post("/v1/field", json=scenario)
    assert r.status_code == 200
    want = caplan.occupancy_times(scenario)
    got = unpack(r.json())
    assert got.shape == want.shape
    assert np.array_equal(got == NEVER_INT32, want == NEVER)
    assert np.array_equal(got[want != NEVER], want[want != NEVER])


@settings(max_examples=60, deadline=None)
@given(
    hnp.arrays(
        np.int64,
        hnp.array_shapes(min_dims=2, max_dims=2, max_side=9),
        elements=st.integers(0, int(NEVER)),
    )
)
def test_packing_keeps_every_time_an_int32_holds(field: np.ndarray) -> None:
    got = unpack(pack_field(field))
    # The obvious twin: value by value, anything int32 cannot hold is "never".
    want = np.array(
        [[v if v < NEVER_INT32 else NEVER_INT32 for v in row] for row in field.tolist()]
    )
    assert np.array_equal(got, want.reshape(field.shape))


def test_field_errors_name_the_field(client: httpx.Client) -> None:
    bad = json.loads(json.dumps(scenarios()["quickstart"]))
    bad["obstacles"][0]["rate"] = -1
    r = client.post("/v1/field", json=bad)
    assert r.status_code == 422
    assert r.json()["error"]["field"] == "obstacles[0].rate"
    assert client.post("/v1/field", content=b"{nope").json()["error"]["code"] == "MALFORMED_JSON"
    cells = Settings().max_cells
    huge = {"grid": {"width": cells, "height": 2}, "start": [0, 0], "goal": [1, 1]}
    big = client.post("/v1/field", json=huge)
    assert big.status_code == 413


def test_scenarios_are_the_example_files(client: httpx.Client) -> None:
    rows = client.get("/v1/scenarios").json()
    assert [r["name"] for r in rows] == sorted(scenarios())
    for row in rows:
        assert row["scenario"] == scenarios()[row["name"]]
        assert row["title"] == row["scenario"]["name"]
        assert client.get(f"/v1/scenarios/{row['name']}").json() == row
    missing = client.get("/v1/scenarios/nope")
    assert missing.status_code == 404
    assert missing.json()["error"]["field"] == "name"
    assert "quickstart" in missing.json()["error"]["message"]


def test_limits_are_the_settings(client: httpx.Client) -> None:
    limits = client.get("/v1/limits").json()
    want = Settings()
    assert limits["max_cells"] == want.max_cells
    assert limits["max_body_bytes"] == want.max_body_bytes
    assert limits["plan_timeout_s"] == want.plan_timeout_s


def test_only_the_page_carries_the_policy(client: httpx.Client) -> None:
    assert "default-src 'self'" in client.get("/").headers["content-security-policy"]
    assert (
        "default-src 'self'" in client.get("/static/style.css").headers["content-security-policy"]
    )
    assert "content-security-policy" not in client.get("/docs").headers  # Swagger UI
    missing = client.post("/v2/plan", json={})
    assert missing.status_code == 404 and missing.json()["error"]["code"] == "NOT_FOUND"
    assert client.post("/", json={}).status_code == 405


def test_every_page_file_ships_in_the_wheel() -> None:
    config = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "caplan.api.static" in config["packages"]
    patterns = config["package-data"]["caplan.api.static"]
    static = REPO / "api" / "static"
    files = [p.relative_to(static).as_posix() for p in static.rglob("*") if p.is_file()]
    unshipped = [f for f in files if not any(fnmatch.fnmatchcase(f, pat) for pat in patterns)]
    assert not unshipped
    assert Path(static / "index.html").is_file()

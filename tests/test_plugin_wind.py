"""The example package examples/caplan-wind, installed for real, used from Python, the command
line and the service, and its own tests run against the installed copy."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from fixtures.plugins.support import (
    BROKEN,
    REPO,
    WIND,
    CliOutcome,
    plugin_site,
    run_cli_batch,
    run_python,
)

import caplan
from caplan.registry import Registry, RegistryOptions, discover

SCENARIO = WIND / "scenario-wind.json"


@pytest.fixture(scope="session")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    # The same site as test_plugin_safety: the wind package next to broken ones, installed once.
    return plugin_site(tmp_path_factory, "broken-and-wind", WIND, *BROKEN)


@pytest.fixture
def registry(site: Path, monkeypatch: pytest.MonkeyPatch) -> Registry:
    """A registry of this process that sees the installed site (as if pip had installed it)."""
    monkeypatch.syspath_prepend(str(site))
    return discover(RegistryOptions())


def scenario() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(SCENARIO.read_text())
    return data


def test_python_plans_with_wind_and_cautious(registry: Registry) -> None:
    result = caplan.plan(scenario(), registry=registry)
    assert result.status == "reached"
    assert result.verified.collision_free
    paper = scenario()
    paper["planner"]["step_policy"] = "paper"
    baseline = caplan.plan(paper, registry=registry)
    assert baseline.status == "reached"
    # Half the paper's Ts at each replan: it replans at least as often.
    assert len(result.intervals) >= len(baseline.intervals)
    assert all(i.step >= 1 for i in result.intervals)


def test_python_predict_grows_downwind(registry: Registry) -> None:
    east = {
        "grid": {"width": 25, "height": 9},
        "start": [0, 0],
        "goal": [24, 0],
        "obstacles": [
            {
                "cells": [[12, 4]],
                "rate": 1,
                "neighborhood": {"name": "wind", "direction": 90, "strength": 2},
            }
        ],
    }
    row = caplan.predict(east, at=2, registry=registry)[4]
    cols = np.flatnonzero(row)
    assert (cols.min(), cols.max()) == (10, 18)  # 2 cells upwind (west), 6 downwind (east)
    north = json.loads(json.dumps(east))
    north["obstacles"][0]["neighborhood"]["direction"] = 0
    column = caplan.predict(north, at=1, registry=registry)[:, 12]
    assert np.flatnonzero(column).tolist() == [1, 2, 3, 4, 5]  # row 0 is north: 3 up, 1 down


def test_bad_wind_parameters_name_the_field(registry: Registry) -> None:
    bad = scenario()
    bad["obstacles"][0]["neighborhood"]["direction"] = 400
    with pytest.raises(caplan.ScenarioError) as err:
        caplan.plan(bad, registry=registry)
    assert err.value.field == "obstacles[0].neighborhood.direction"
    assert "400" in err.value.message and "wind" in err.value.message


@pytest.fixture(scope="module")
def cli(site: Path) -> dict[str, CliOutcome]:
    return run_cli_batch(
        site,
        {
            "plan": (["plan", str(SCENARIO)], {}),
            "predict": (["predict", str(SCENARIO), "--at", "12"], {}),
            "plugins": (["plugins"], {}),
        },
    )


def test_cli_plans_the_example_scenario(cli: dict[str, CliOutcome]) -> None:
    outcome = cli["plan"]
    assert outcome.rc == 0, outcome.err
    result = json.loads(outcome.out)
    assert result["status"] == "reached"
    assert result["verified"]["collision_free"] is True
    assert len(result["intervals"]) > 1


def test_cli_predicts_the_wind_pushed_fire(cli: dict[str, CliOutcome]) -> None:
    outcome = cli["predict"]
    assert outcome.rc == 0, outcome.err
    rows = json.loads(outcome.out)["occupied"]
    # The fire starts at row 12, columns 8-9, and is pushed north-east: by t=12 it has gone
    # further up and right than left.
    burnt = [
        (x, y)
        for y, line in enumerate(rows)
        for x, ch in enumerate(line)
        if ch == "@" and (x, y) not in {(14, r) for r in range(3, 11)} and y >= 4
    ]
    xs = [x for x, _ in burnt]
    assert max(xs) - 9 > 8 - min(xs)


def test_cli_lists_the_wind_plugins_with_parameters(cli: dict[str, CliOutcome]) -> None:
    lines = cli["plugins"].out.splitlines()
    at = next(i for i, line in enumerate(lines) if line.split()[:2] == ["neighborhoods", "wind"])
    assert "direction=0.0, strength=1.0" in lines[at + 1]
    assert "caplan-wind 0.1.0" in lines[at + 1]


def test_the_example_packages_own_tests_pass_installed(site: Path) -> None:
    done = run_python(
        site, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(WIND / "tests"), cwd=WIND
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert " passed" in done.stdout


@pytest.mark.parametrize("deny", ["", "caplan-wind"])
def test_a_real_server_lists_and_uses_installed_plugins(
    site: Path, deny: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.syspath_prepend(str(REPO))  # plain `pytest` puts tests/ on the path, not the repo
    from benchmarks.load import Server  # `caplan serve` on a free loopback port

    env = {"PYTHONPATH": str(site), "CAPLAN_WARM_UP": "0", "CAPLAN_PLUGINS_DENY": deny}
    with Server(workers=1, env=env) as server:
        rows = httpx.get(f"{server.url}/v1/plugins", timeout=30).json()
        by_key = {(r["group"], r["name"], r["distribution"]): r for r in rows}
        wind = by_key[("caplan.neighborhoods", "wind", "caplan-wind")]
        boom = by_key[("caplan.neighborhoods", "boom", "caplan-fixture-import-error")]
        assert boom["status"] == "broken" and "failed to import" in boom["error"]
        broken = scenario()
        broken["obstacles"][0]["neighborhood"] = "boom"
        answer = httpx.post(f"{server.url}/v1/plan", json=broken, timeout=60)
        assert answer.status_code == 422
        error = answer.json()["error"]
        assert error["code"] == "PLUGIN_BROKEN"
        assert error["field"] == "obstacles[0].neighborhood.name"
        assert "caplan-fixture-import-error" in error["message"]

        answer = httpx.post(f"{server.url}/v1/plan", json=scenario(), timeout=120)
        if deny:
            assert wind["status"] == "disabled"
            assert answer.status_code == 422
            assert answer.json()["error"]["code"] == "UNKNOWN_PLUGIN"
            assert "CAPLAN_PLUGINS_DENY" in answer.json()["error"]["message"]
        else:
            assert wind["status"] == "ok"
            assert set(wind["parameters"]["properties"]) == {"direction", "strength"}
            assert answer.status_code == 200, answer.text
            assert answer.json()["status"] == "reached"

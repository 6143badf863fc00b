"""Plugin output is checked where a plan uses it, everywhere: Python, the CLI and the service.

The fixture package caplan-fixture-bad-output installs plugins that load and validate, then
answer garbage at run time: a heuristic that is NaN beyond three cells (admissible on every
single move, so only its use can tell), a neighbourhood whose offsets are all (0, 0) for one
valid parameter, a planner that jumps onto the goal. The example package caplan-wind brings a
well-behaved planner from a separate distribution.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import httpx
import pytest
from fixtures.plugins.support import BROKEN, REPO, WIND, CliOutcome, plugin_site, run_cli_batch

import caplan
from caplan.registry import Registry, RegistryOptions, discover

BASE: dict[str, Any] = {
    "grid": {"width": 12, "height": 6},
    "start": [0, 0],
    "goal": [11, 5],
    "obstacles": [{"id": "fire", "cells": [[6, 2]], "rate": 0.25}],
}

BAD = {
    "nan-heuristic": (
        {"planner": {"name": "exact_length", "heuristic": "nan_far"}},
        "planner.heuristic",
        "nan_far",
    ),
    "scaled-robot": (
        {"robot": {"neighborhood": {"name": "scaled", "scale": 0}}},
        "robot.neighborhood",
        "scaled",
    ),
    "scaled-obstacle": (
        {
            "obstacles": [
                {"cells": [[6, 2]], "rate": 1, "neighborhood": {"name": "scaled", "scale": 0}}
            ]
        },
        "obstacles[0].neighborhood",
        "scaled",
    ),
    "teleport": ({"planner": {"name": "teleport"}}, "planner", "teleport"),
}


def bad(case: str) -> dict[str, Any]:
    scenario = json.loads(json.dumps(BASE))
    scenario.update(BAD[case][0])
    return scenario


@pytest.fixture(scope="session")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return plugin_site(tmp_path_factory, "broken-and-wind", WIND, *BROKEN)


@pytest.fixture
def registry(site: Path, monkeypatch: pytest.MonkeyPatch) -> Registry:
    monkeypatch.syspath_prepend(str(site))
    return discover(RegistryOptions())


@pytest.mark.parametrize("case", list(BAD))
def test_python_refuses_bad_output_as_a_plugin_error(case: str, registry: Registry) -> None:
    _, field, name = BAD[case]
    with pytest.raises(caplan.PluginError) as err:
        caplan.plan(bad(case), registry=registry)
    assert err.value.code == "PLUGIN_ERROR"
    assert err.value.field == field
    assert name in err.value.message


def test_a_planner_from_an_installed_package_plans(registry: Registry) -> None:
    scenario = json.loads(json.dumps(BASE))
    scenario["planner"] = {"name": "lookahead", "ahead": 3}
    result = caplan.plan(scenario, registry=registry)
    assert result.planner == "lookahead" and result.status == "reached"
    assert result.verified.collision_free and len(result.intervals) > 2


@pytest.fixture(scope="module")
def cli(site: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, CliOutcome]:
    folder = tmp_path_factory.mktemp("bad-output")
    calls: dict[str, tuple[list[str], dict[str, str]]] = {}
    for case in BAD:
        path = folder / f"{case}.json"
        path.write_text(json.dumps(bad(case)))
        calls[case] = (["plan", str(path)], {})
    good = folder / "lookahead.json"
    good.write_text(json.dumps(BASE))
    calls["lookahead"] = (["plan", str(good), "--planner", "lookahead"], {})
    calls["plugins"] = (["plugins"], {})
    return run_cli_batch(site, calls)


@pytest.mark.parametrize("case", list(BAD))
def test_the_cli_refuses_bad_output_with_exit_2(case: str, cli: dict[str, CliOutcome]) -> None:
    outcome = cli[case]
    assert outcome.rc == 2, outcome.out
    assert f"[PLUGIN_ERROR] {BAD[case][1]}: " in outcome.err, outcome.err
    assert BAD[case][2] in outcome.err


def test_the_cli_plans_with_an_installed_planner_and_lists_it(cli: dict[str, CliOutcome]) -> None:
    assert cli["lookahead"].rc == 0, cli["lookahead"].err
    assert json.loads(cli["lookahead"].out)["planner"] == "lookahead"
    rows = [line.split()[:2] for line in cli["plugins"].out.splitlines()]
    for name in ("adaptive", "exact_time", "exact_length", "lookahead"):
        assert ["planners", name] in rows, cli["plugins"].out


def test_a_real_server_refuses_bad_output_and_plans_with_installed_planners(
    site: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.syspath_prepend(str(REPO))
    from benchmarks.load import Server  # `caplan serve` on a free loopback port

    env = {"PYTHONPATH": str(site), "CAPLAN_WARM_UP": "0"}
    with Server(workers=1, env=env) as server:
        for case, (_, field, name) in BAD.items():
            answer = httpx.post(f"{server.url}/v1/plan", json=bad(case), timeout=60)
            assert answer.status_code == 422, (case, answer.text)
            error = answer.json()["error"]
            assert (error["code"], error["field"]) == ("PLUGIN_ERROR", field)
            assert name in error["message"]
        scenario = json.loads(json.dumps(BASE))
        scenario["planner"] = {"name": "lookahead", "ahead": 3}
        answer = httpx.post(f"{server.url}/v1/plan", json=scenario, timeout=60)
        assert answer.status_code == 200, answer.text
        assert answer.json()["planner"] == "lookahead"
        rows = httpx.get(f"{server.url}/v1/plugins", timeout=30).json()
        planners = {r["name"]: r for r in rows if r["group"] == "caplan.planners"}
        assert {"adaptive", "exact_time", "exact_length", "lookahead"} <= set(planners)
        assert "ahead" in json.dumps(planners["lookahead"])

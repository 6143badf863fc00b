"""Broken plugin distributions, really installed, never take caplan down (SPEC section 7).

The distributions under tests/fixtures/plugins/ are installed once per session into a throwaway
folder together with examples/caplan-wind; caplan runs in a subprocess with that folder on
PYTHONPATH, so discovery goes through importlib.metadata exactly as for any installed package.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from fixtures.plugins.support import (
    BROKEN,
    WIND,
    CliOutcome,
    plugin_site,
    run_caplan,
    run_cli_batch,
)

BROKEN_ROWS = {
    # (group, name, distribution): words the error must contain
    ("caplan.neighborhoods", "boom", "caplan-fixture-import-error"): [
        "failed to import",
        "ModuleNotFoundError",
        "caplan_fixture_dependency_that_is_not",
    ],
    ("caplan.heuristics", "not_a_class", "caplan-fixture-wrong-type"): [
        "expected a subclass of caplan.plugin.HeuristicPlugin",
        "function",
    ],
    ("caplan.heuristics", "wrong_kind", "caplan-fixture-wrong-type"): [
        "expected a subclass of caplan.plugin.HeuristicPlugin",
        "NeighborhoodPlugin",
    ],
    ("caplan.neighborhoods", "moore", "caplan-fixture-duplicate"): [
        "duplicate name",
        "caplan[neighborhoods:moore]",
    ],
    ("caplan.step_policies", "ancient", "caplan-fixture-old-api"): ["plugin API 0", "speaks 1"],
}


@pytest.fixture(scope="session")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return plugin_site(tmp_path_factory, "broken-and-wind", WIND, *BROKEN)


def _scenario(folder: Path, name: str, **planner_or_obstacle: Any) -> str:
    scenario: dict[str, Any] = {
        "grid": {"walls": ["..........", "..........", ".........."]},
        "start": [0, 0],
        "goal": [9, 2],
        "obstacles": [
            {
                "id": "fire",
                "cells": [[8, 0]],
                "rate": 0.1,
                "neighborhood": planner_or_obstacle.pop("neighborhood", "moore"),
            }
        ],
        "planner": planner_or_obstacle,
    }
    path = folder / f"{name}.json"
    path.write_text(json.dumps(scenario))
    return str(path)


BROKEN_CHOICES = {
    "boom": (
        {"neighborhood": "boom"},
        "obstacles[0].neighborhood.name",
        "caplan-fixture-import-error",
    ),
    "not_a_class": (
        {"heuristic": "not_a_class"},
        "planner.heuristic.name",
        "caplan-fixture-wrong-type",
    ),
    "wrong_kind": (
        {"heuristic": "wrong_kind"},
        "planner.heuristic.name",
        "caplan-fixture-wrong-type",
    ),
    "ancient": ({"step_policy": "ancient"}, "planner.step_policy.name", "caplan-fixture-old-api"),
}
WIND_SPEC = {"name": "wind", "direction": 90, "strength": 2}
DENY_BROKEN = ",".join(p.name for p in BROKEN)


@pytest.fixture(scope="module")
def cli(site: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, CliOutcome]:
    """Every command line this module looks at, run in one subprocess that sees the site."""
    folder = tmp_path_factory.mktemp("safety-scenarios")
    calls: dict[str, tuple[list[str], dict[str, str]]] = {
        "list": (["plugins", "--json"], {}),
        "list-allow-dist": (["plugins", "--json"], {"CAPLAN_PLUGINS_ALLOW": "caplan-wind"}),
        "list-allow-one": (["plugins", "--json"], {"CAPLAN_PLUGINS_ALLOW": "neighborhoods:wind"}),
        "list-deny": (
            ["plugins", "--json"],
            {"CAPLAN_PLUGINS_DENY": "caplan-wind,caplan-fixture-old-api"},
        ),
        "list-builtins": (["plugins", "--json"], {"CAPLAN_DISABLE_PLUGIN_AUTOLOAD": "1"}),
        "plan-duplicate": (["plan", _scenario(folder, "dup", neighborhood="moore")], {}),
        "plan-allow-one": (
            ["plan", _scenario(folder, "allow", step_policy="cautious")],
            {"CAPLAN_PLUGINS_ALLOW": "neighborhoods:wind"},
        ),
        "plan-deny": (
            ["plan", _scenario(folder, "deny", neighborhood=WIND_SPEC)],
            {"CAPLAN_PLUGINS_DENY": "caplan-wind"},
        ),
        "plan-wind": (["plan", _scenario(folder, "wind", neighborhood=WIND_SPEC)], {}),
        "plan-builtins": (
            ["plan", _scenario(folder, "builtins")],
            {"CAPLAN_DISABLE_PLUGIN_AUTOLOAD": "1"},
        ),
        "check": (["plugins", "--check"], {}),
        "check-clean": (["plugins", "--check", "--json"], {"CAPLAN_PLUGINS_DENY": DENY_BROKEN}),
    }
    for name, (spec, _where, _dist) in BROKEN_CHOICES.items():
        calls[f"plan-{name}"] = (["plan", _scenario(folder, name, **spec)], {})
    return run_cli_batch(site, calls)


def rows_of(outcome: CliOutcome) -> list[dict[str, Any]]:
    assert outcome.rc == 0, outcome.err
    rows: list[dict[str, Any]] = json.loads(outcome.out)
    return rows


def row(rows: list[dict[str, Any]], group: str, name: str, dist: str) -> dict[str, Any]:
    found = [r for r in rows if (r["group"], r["name"], r["distribution"]) == (group, name, dist)]
    assert len(found) == 1, f"{dist}[{group}:{name}] listed {len(found)} times"
    return found[0]


def test_every_broken_distribution_is_listed_with_its_error(cli: dict[str, CliOutcome]) -> None:
    rows = rows_of(cli["list"])
    for (group, name, dist), words in BROKEN_ROWS.items():
        got = row(rows, group, name, dist)
        assert got["status"] == "broken"
        for word in words:
            assert word in got["error"], (dist, got["error"])
        assert dist in got["source"]
    # The good ones next to them still load, built-ins and the example package alike.
    assert row(rows, "caplan.neighborhoods", "wind", "caplan-wind")["status"] == "ok"
    assert row(rows, "caplan.neighborhoods", "moore", "caplan")["status"] == "ok"


def test_the_caplan_command_lists_broken_ones_and_their_package(site: Path) -> None:
    done = run_caplan(site, "plugins")  # the real console entry, one process of its own
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    for (_group, name, dist), words in BROKEN_ROWS.items():
        at = [i for i, line in enumerate(lines) if f" {name} " in line and "BROKEN" in line]
        assert at, f"{name} is not listed as BROKEN"
        assert words[0] in lines[at[0]]
        assert any(dist in lines[i + 1] for i in at)
    assert "0x" not in done.stdout  # no memory addresses: the listing is stable


@pytest.mark.parametrize("name", sorted(BROKEN_CHOICES))
def test_choosing_a_broken_plugin_is_a_clear_error_naming_the_package(
    cli: dict[str, CliOutcome], name: str
) -> None:
    _spec, where, dist = BROKEN_CHOICES[name]
    outcome = cli[f"plan-{name}"]
    assert outcome.rc == 2
    assert outcome.out == ""
    assert "Traceback" not in outcome.err
    assert f"[PLUGIN_BROKEN] {where}:" in outcome.err
    assert f"from {dist}" in outcome.err


def test_a_duplicate_never_replaces_the_builtin(cli: dict[str, CliOutcome]) -> None:
    # The fixture's "moore" only steps east; caplan's steps diagonally towards the goal.
    outcome = cli["plan-duplicate"]
    assert outcome.rc == 0, outcome.err
    result = json.loads(outcome.out)
    assert result["status"] == "reached"
    assert result["trajectory"][1] == [1, 1]


def test_allow_list_loads_only_what_it_names(cli: dict[str, CliOutcome]) -> None:
    rows = rows_of(cli["list-allow-dist"])
    assert row(rows, "caplan.neighborhoods", "wind", "caplan-wind")["status"] == "ok"
    assert row(rows, "caplan.step_policies", "cautious", "caplan-wind")["status"] == "ok"
    assert row(rows, "caplan.heuristics", "octile", "caplan")["status"] == "ok"  # built-ins stay
    for group, name, dist in BROKEN_ROWS:
        got = row(rows, group, name, dist)
        assert got["status"] == "disabled"
        assert "CAPLAN_PLUGINS_ALLOW" in got["error"]
    # group:name pairs pick single plugins out of a distribution.
    rows = rows_of(cli["list-allow-one"])
    assert row(rows, "caplan.neighborhoods", "wind", "caplan-wind")["status"] == "ok"
    assert row(rows, "caplan.step_policies", "cautious", "caplan-wind")["status"] == "disabled"
    outcome = cli["plan-allow-one"]
    assert outcome.rc == 2
    assert "[UNKNOWN_PLUGIN] planner.step_policy.name:" in outcome.err
    assert "from caplan-wind" in outcome.err and "CAPLAN_PLUGINS_ALLOW" in outcome.err


def test_deny_list_refuses_what_it_names(cli: dict[str, CliOutcome]) -> None:
    rows = rows_of(cli["list-deny"])
    assert row(rows, "caplan.neighborhoods", "wind", "caplan-wind")["status"] == "disabled"
    old = row(rows, "caplan.step_policies", "ancient", "caplan-fixture-old-api")
    assert old["status"] == "disabled"
    boom = row(rows, "caplan.neighborhoods", "boom", "caplan-fixture-import-error")
    assert boom["status"] == "broken"
    outcome = cli["plan-deny"]
    assert outcome.rc == 2
    assert "[UNKNOWN_PLUGIN] obstacles[0].neighborhood.name:" in outcome.err
    assert "from caplan-wind" in outcome.err and "CAPLAN_PLUGINS_DENY" in outcome.err
    # Without the deny-list the same scenario plans.
    assert cli["plan-wind"].rc == 0, cli["plan-wind"].err


def test_disabling_autoload_keeps_the_builtins_alone(cli: dict[str, CliOutcome]) -> None:
    rows = rows_of(cli["list-builtins"])
    usable = {(r["group"], r["name"]) for r in rows if r["status"] == "ok"}
    assert all(r["distribution"] == "caplan" for r in rows if r["status"] == "ok")
    assert ("caplan.step_policies", "paper") in usable
    assert ("caplan.neighborhoods", "wind") not in usable
    third_party = [r for r in rows if r["distribution"] != "caplan"]
    assert third_party and all(r["status"] == "disabled" for r in third_party)
    # Nothing third-party is even imported, so the import error is never met.
    assert all("failed to import" not in (r["error"] or "") for r in rows)
    assert cli["plan-builtins"].rc == 0, cli["plan-builtins"].err


def test_check_table_reports_broken_ones_and_passes_good_ones(cli: dict[str, CliOutcome]) -> None:
    outcome = cli["check"]
    assert outcome.rc == 1, outcome.err  # something installed is broken
    lines = outcome.out.splitlines()
    assert lines[0].split()[:4] == ["plugin", "group", "check", "result"]
    for _group, name, dist in BROKEN_ROWS:
        assert any(
            line.startswith(f"{dist}[") and f":{name}]" in line and "BROKEN" in line
            for line in lines
        ), name
    wind = [line for line in lines if line.startswith("caplan-wind[neighborhoods:wind]")]
    assert len(wind) == 3 and all("pass" in line for line in wind)
    cautious = [line for line in lines if line.startswith("caplan-wind[step_policies:cautious]")]
    assert len(cautious) == 2 and all("pass" in line for line in cautious)
    # With the broken ones denied the table is clean, and the exit status says so.
    clean = cli["check-clean"]
    assert clean.rc == 0, clean.out
    outcomes = {r["outcome"] for r in json.loads(clean.out)}
    assert outcomes <= {"pass", "info", "skipped", "disabled"}

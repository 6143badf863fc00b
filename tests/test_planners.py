"""Planners are plugins (SPEC section 12): listed, checked, run by an engine that names none."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import caplan
import caplan.search.padded as padded
from caplan.plugin import HeuristicPlugin, KernelForm, PlannerPlugin, Proposal, Situation
from caplan.registry import default_registry
from caplan.search import KernelHeuristic, search_cells
from caplan.testing import ContractError, check_planner, registry_with

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"
BUILTIN = ("adaptive", "exact_time", "exact_length")


def load(name: str) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((EXAMPLES / f"{name}.json").read_text())
    return data


def test_the_builtin_planners_are_registered_plugins() -> None:
    registry = default_registry()
    assert set(BUILTIN) <= set(registry.names("caplan.planners"))
    rows = {(r["group"], r["name"]): r for r in registry.describe()}
    for name in BUILTIN:
        assert rows[("caplan.planners", name)]["distribution"] == "caplan"
    fleet = {name for (group, name), row in rows.items() if row["agents"]}
    assert fleet == {"prioritized", "cbs"}
    assert all(
        row["agents"] is None for (group, _), row in rows.items() if group != "caplan.planners"
    )


@pytest.mark.parametrize("name", BUILTIN)
def test_builtin_planners_keep_the_planner_contract(name: str) -> None:
    cls = default_registry().get("caplan.planners", name)
    assert issubclass(cls, PlannerPlugin)
    statuses = check_planner(cls, cases=10)
    assert "reached" in statuses


class Reckless(PlannerPlugin):
    name = "reckless"
    description = "The shortest path on the walls alone: ignores every obstacle."

    def propose(self, situation: Situation) -> Proposal:
        walls_only = np.where(situation.field == 0, 0, 2**62).astype(np.int64)
        found = search_cells(
            walls_only,
            situation.moves,
            situation.heuristic,
            situation.position,
            situation.goal,
            flowing=False,
            horizon=0,
        )
        return Proposal.whole(found, situation)


def test_check_planner_catches_an_unsafe_planner() -> None:
    with pytest.raises(ContractError) as err:
        check_planner(Reckless, cases=20)
    assert err.value.check == "verified"
    assert "occupied cell" in str(err.value)


class Teleport(PlannerPlugin):
    name = "teleport"
    description = "Jumps onto the goal."

    def propose(self, situation: Situation) -> Proposal:
        return Proposal(np.array([situation.position, situation.goal]), 1, situation.time + 1)


class Nothing(PlannerPlugin):
    name = "nothing"
    description = "Proposes to stand still for no time."

    def propose(self, situation: Situation) -> Proposal:
        return Proposal(np.array([situation.position]), 0, situation.time)


class Raising(PlannerPlugin):
    name = "raising"
    description = "Fails."

    def propose(self, situation: Situation) -> Proposal:
        raise RuntimeError("lost")


@pytest.mark.parametrize(
    ("cls", "code", "words"),
    [
        (Teleport, "PLUGIN_ERROR", "not a robot move"),
        (Nothing, "PLUGIN_ERROR", "moves nothing"),
        (Raising, "PLUGIN_BROKEN", "RuntimeError: lost"),
    ],
)
def test_a_bad_proposal_is_refused_where_it_is_used(
    cls: type[PlannerPlugin], code: str, words: str
) -> None:
    scenario: dict[str, Any] = {"grid": {"width": 9, "height": 5}, "start": [0, 0], "goal": [8, 4]}
    scenario["planner"] = {"name": cls.name}
    with pytest.raises(caplan.PluginError) as err:
        caplan.plan(scenario, registry=registry_with(cls))
    assert err.value.code == code
    assert err.value.field == "planner"
    assert words in err.value.message and cls.name in err.value.message


def test_an_unknown_planner_is_unknown_plugin_naming_the_field() -> None:
    scenario = {"grid": {"width": 4, "height": 3}, "start": [0, 0], "goal": [3, 2]}
    scenario["planner"] = {"name": "nope"}
    with pytest.raises(caplan.UnknownPluginError) as err:
        caplan.plan(scenario)
    assert err.value.field == "planner.name"
    assert "adaptive" in err.value.message  # the known ones are listed


def test_planner_parameters_are_validated_into_params() -> None:
    scenario = {"grid": {"width": 4, "height": 3}, "start": [0, 0], "goal": [3, 2]}
    scenario["planner"] = {"name": "exact_time", "colour": "red"}
    with pytest.raises(caplan.ScenarioError) as err:
        caplan.plan(scenario)
    assert err.value.field == "planner.colour"


def _count_pads(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    calls: list[int] = []
    real = padded._pad

    def counting(occupancy: Any, pad: int) -> Any:
        calls.append(occupancy.size)
        return real(occupancy, pad)

    monkeypatch.setattr(padded, "_pad", counting)
    return calls


@pytest.mark.parametrize(
    ("name", "versions"),
    [("paper-fig1-two-obstacles", 1), ("paper-fig2-four-obstacles-one-added", 2)],
)
def test_the_field_is_padded_once_per_version(
    name: str, versions: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    scenario = load(name)
    calls = _count_pads(monkeypatch)
    result = caplan.plan(scenario)
    assert result.status == "reached"
    assert len(result.intervals) > versions  # many searches ...
    assert len(calls) == versions  # ... on one padded grid per version of the field


@pytest.mark.parametrize("module", ["engine.py", "world.py"])
def test_the_engine_and_the_world_name_no_planner(module: str) -> None:
    source = (REPO / "caplan" / module).read_text()
    for name in (*BUILTIN, "step_policy.name", "planner.name"):
        assert not re.search(rf"[\"']{re.escape(name)}[\"']", source), name
    assert "scenario" not in re.findall(r"self\.world\.(\w+)", source)


def test_predict_needs_no_planner_plugins() -> None:
    scenario = {
        "grid": {"width": 5, "height": 5},
        "start": [0, 0],
        "goal": [4, 4],
        "obstacles": [{"cells": [[2, 2]], "rate": 1}],
        "planner": {"name": "not_installed", "step_policy": "nor_this"},
        "robot": {"neighborhood": "nor_that"},
    }
    assert int(caplan.predict(scenario, at=1).sum()) == 9
    with pytest.raises(caplan.UnknownPluginError):
        caplan.plan(scenario)


class ScaledOctile(HeuristicPlugin):
    name = "scaled_octile"
    description = "0.9 x octile, declared so: the kernels compute it."

    def estimate(self, dx: Any, dy: Any) -> Any:
        return 0.9 * (dx + dy + (np.sqrt(2.0) - 2.0) * np.minimum(dx, dy))

    def kernel_form(self) -> KernelForm:
        return KernelForm("octile", 0.9)


def test_a_third_party_heuristic_can_declare_its_kernel_form() -> None:
    scenario = load("paper-fig1-two-obstacles")
    scenario["planner"] = {"name": "exact_length", "heuristic": "scaled_octile"}
    registry = registry_with(ScaledOctile)
    world = caplan.prepare(scenario, registry=registry)
    h = world.search_heuristic(world.goal)
    assert isinstance(h, KernelHeuristic) and h.scale == pytest.approx(0.9)
    fast = caplan.plan(scenario, registry=registry)
    baseline = caplan.plan(load("paper-fig1-two-obstacles"), planner="exact_length")
    assert (fast.arrival_time, fast.path_length) == pytest.approx(
        (baseline.arrival_time, baseline.path_length)
    )


def test_the_old_module_paths_still_import_with_a_warning() -> None:
    import importlib
    import sys

    for name in ("esri", "rosmap", "exports", "geotiff"):
        sys.modules.pop(f"caplan.{name}", None)
        with pytest.warns(DeprecationWarning, match=f"caplan.io.{name}"):
            old = importlib.import_module(f"caplan.{name}")
        new = importlib.import_module(f"caplan.io.{name}")
        assert all(getattr(old, n) is getattr(new, n) for n in new.__all__)
    from caplan.search.static import StaticMap as Inner
    from caplan.static import StaticMap

    assert StaticMap is Inner

"""Tests of caplan-x: the contract check, the entry point, a plan with it."""

from __future__ import annotations

import json
from pathlib import Path

import caplan
import pytest
from caplan.registry import discover
from caplan.testing import check_planner, example_params

from caplan_x import X

SCENARIO = Path(__file__).resolve().parent.parent / "scenario.json"


@pytest.mark.parametrize("params", example_params(X))
def test_contract(params: dict[str, object]) -> None:
    # Every plan of random worlds passes caplan's independent verifier, the same twice.
    check_planner(X, params)


def test_caplan_finds_it_through_its_entry_point() -> None:
    # Fails until the package is installed (pip install): that is what it checks.
    assert discover().get("caplan.planners", "x") is X


def test_a_scenario_plans_with_it() -> None:
    result = caplan.plan(json.loads(SCENARIO.read_text()))
    assert result.status == "reached"
    assert result.verified.collision_free

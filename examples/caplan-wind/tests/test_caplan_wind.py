"""caplan-wind's own tests: the contract checks, the model, a plan with both plugins."""

from __future__ import annotations

import json
from pathlib import Path

import caplan
import numpy as np
import pytest
from caplan.registry import discover
from caplan.testing import check_neighborhood, check_planner, check_step_policy, example_params

from caplan_wind import Cautious, LookAhead, Wind, wind_offsets

SCENARIO = Path(__file__).resolve().parent.parent / "scenario-wind.json"


@pytest.mark.parametrize("params", [*example_params(Wind), {"direction": 359.5, "strength": 8}])
def test_wind_keeps_the_neighbourhood_contract(params: dict[str, float]) -> None:
    check_neighborhood(Wind, params)


@pytest.mark.parametrize("params", example_params(Cautious))
def test_cautious_keeps_the_step_policy_contract(params: dict[str, float]) -> None:
    check_step_policy(Cautious, params)


@pytest.mark.parametrize("params", example_params(LookAhead))
def test_lookahead_keeps_the_planner_contract(params: dict[str, int]) -> None:
    check_planner(LookAhead, params)


def test_cautious_is_the_paper_ts_scaled_down() -> None:
    paper = discover().get("caplan.step_policies", "paper")
    full = check_step_policy(paper, seed=3)  # type: ignore[arg-type]
    half = check_step_policy(Cautious, {"fraction": 0.5}, seed=3)
    assert half == [max(1, ts // 2) for ts in full]


def test_no_wind_is_moore_range_one() -> None:
    got = {tuple(v) for v in wind_offsets(123.0, 0.0).tolist()}
    assert got == {(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)} - {(0, 0)}


@pytest.mark.parametrize(
    ("direction", "downwind"), [(0, (0, -1)), (90, (1, 0)), (180, (0, 1)), (270, (-1, 0))]
)
def test_reach_is_longest_downwind(direction: float, downwind: tuple[int, int]) -> None:
    offsets = wind_offsets(direction, 2.0)
    along = offsets @ np.array(downwind)
    assert along.max() == 3  # 1 + strength straight downwind
    assert along.min() == -1  # only the 3x3 ring upwind


def test_caplan_finds_both_plugins_through_entry_points() -> None:
    registry = discover()
    assert registry.get("caplan.neighborhoods", "wind") is Wind
    assert registry.get("caplan.step_policies", "cautious") is Cautious


def test_fire_grows_downwind_in_a_plan() -> None:
    scenario = {
        "grid": {"width": 21, "height": 9},
        "start": [0, 0],
        "goal": [20, 0],
        "obstacles": [
            {
                "cells": [[10, 4]],
                "rate": 1,
                "neighborhood": {"name": "wind", "direction": 90, "strength": 2},
            }
        ],
    }
    occupied = caplan.predict(scenario, at=2)
    cols = np.flatnonzero(occupied[4])
    assert (cols.min(), cols.max()) == (8, 16)  # 2 cells upwind (west), 6 downwind (east)


def test_the_example_scenario_is_planned_safely() -> None:
    result = caplan.plan(json.loads(SCENARIO.read_text()))
    assert result.status == "reached"
    assert result.verified.collision_free
    assert len(result.intervals) > 1  # cautious replans along the way

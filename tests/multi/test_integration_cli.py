"""Fleets on the command line (``--mapf-scen``) and in the exports (CSV, GeoJSON, ros-path)."""

from __future__ import annotations

import csv
import io
import json
import shutil
import sys
from pathlib import Path
from typing import Any

import pytest

import caplan
from caplan.cli import main
from caplan.io.exports import Georef, export_result
from caplan.scenario import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from datafiles import MOVINGAI

SCEN = MOVINGAI / "random-32-32-20-random-1.scen"


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_mapf_scen_plans_the_first_k_rows_on_the_scen_map(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run_cli(capsys, "plan", "--mapf-scen", str(SCEN), "--agents", "5")
    assert code == 0
    result = json.loads(out)
    rows = [line.split("\t") for line in SCEN.read_text().splitlines()[1:6]]
    assert [a["trajectory"][0] for a in result["agents"]] == [[int(r[4]), int(r[5])] for r in rows]
    assert result["status"] == "reached" and result["verified"]["agent_conflicts"] == []
    # The benchmark's rules: 4-connected moves, agents stay on their goals.
    for agent, row in zip(result["agents"], rows, strict=True):
        assert agent["goal"] == [int(row[6]), int(row[7])]
        steps = zip(agent["trajectory"], agent["trajectory"][1:], strict=False)
        assert all(abs(a[0] - b[0]) + abs(a[1] - b[1]) <= 1 for a, b in steps)


def test_mapf_scen_with_a_scenario_keeps_its_hazards_and_takes_at_goal(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    scenario = {
        "grid": {"movingai": str(MOVINGAI / "random-32-32-20.map")},
        "obstacles": [{"cells": [[16, 16]], "rate": 0.25}],
        "multi": {"at_goal": "stay"},
    }
    path = tmp_path / "fleet.json"
    path.write_text(json.dumps(scenario))
    args = ["plan", str(path), "--mapf-scen", str(SCEN), "--agents", "4", "--at-goal", "leave"]
    code, out, _ = run_cli(capsys, *args, "--planner", "cbs")
    assert code == 0
    result = json.loads(out)
    assert result["planner"] == "cbs" and len(result["agents"]) == 4
    assert result["verified"]["min_margin"] is not None  # the fire was there to keep clear of


def test_mapf_scen_finds_its_map_next_to_it_or_says_so(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    lonely = tmp_path / "alone.scen"
    shutil.copy(SCEN, lonely)
    code, _, err = run_cli(capsys, "plan", "--mapf-scen", str(lonely), "--agents", "2")
    assert code == 2 and "mapf_scen" in err and "--map" in err
    code, out, _ = run_cli(
        capsys,
        "plan",
        "--mapf-scen",
        str(lonely),
        "--agents",
        "2",
        "--map",
        str(MOVINGAI / "random-32-32-20.map"),
    )
    assert code == 0 and json.loads(out)["status"] == "reached"
    code, _, err = run_cli(
        capsys, "plan", "--mapf-scen", str(SCEN), "--map", str(MOVINGAI / "empty-16-16.map")
    )
    assert code == 2 and "32x32" in err


def test_agents_without_mapf_scen_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_cli(capsys, "plan", "--agents", "3")
    assert code == 2 and "--mapf-scen" in err


def fleet_result() -> tuple[caplan.Result, Any]:
    scenario = load_scenario(
        {
            "grid": {"width": 6, "height": 4, "resolution": 0.5, "origin": [1.0, 2.0, 0.0]},
            "agents": [
                {"id": "north,1", "start": [0, 0], "goal": [5, 0]},
                {"id": "south", "start": [0, 3], "goal": [[5, 3], [5, 2]]},
            ],
        }
    )
    return caplan.plan(scenario), scenario


def test_csv_has_one_block_of_rows_per_agent() -> None:
    result, scenario = fleet_result()
    text = export_result(result, "csv", georef=Georef.from_grid(scenario.grid))
    rows = list(csv.DictReader(io.StringIO(text)))
    assert list(rows[0]) == ["agent", "t", "x", "y", "world_x", "world_y"]
    agents = result.agents or []
    for agent in agents:
        mine = [r for r in rows if r["agent"] == agent.id]
        assert [(int(r["x"]), int(r["y"])) for r in mine] == agent.trajectory
        assert [int(r["t"]) for r in mine] == list(range(len(agent.trajectory)))
    assert len(rows) == sum(len(a.trajectory) for a in agents)


def test_geojson_is_one_feature_per_agent() -> None:
    result, scenario = fleet_result()
    data = json.loads(export_result(result, "geojson"))
    assert data["type"] == "FeatureCollection"
    assert [f["properties"]["agent"] for f in data["features"]] == ["north,1", "south"]
    for feature, agent in zip(data["features"], result.agents or [], strict=True):
        assert feature["properties"]["status"] == agent.status
        assert feature["properties"]["arrival_time"] == agent.arrival_time
        assert [tuple(c) for c in feature["geometry"]["coordinates"]] == agent.trajectory
    assert data["properties"]["sum_of_costs"] == result.sum_of_costs
    assert data["properties"]["agent_conflicts"] == []
    world = json.loads(export_result(result, "geojson", georef=Georef.from_grid(scenario.grid)))
    assert world["features"][0]["geometry"]["coordinates"][0] == [1.25, 3.75]


def test_ros_path_is_one_path_per_agent() -> None:
    result, scenario = fleet_result()
    data = json.loads(export_result(result, "ros-path", georef=Georef.from_grid(scenario.grid)))
    assert list(data["agents"]) == ["north,1", "south"]
    for agent in result.agents or []:
        poses = data["agents"][agent.id]["poses"]
        assert len(poses) == len(agent.trajectory)
        assert poses[0]["header"]["frame_id"] == "map"

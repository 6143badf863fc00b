"""``caplan plan`` with real maps and hazard rasters in and exported paths out."""

from __future__ import annotations

import argparse
import csv
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from caplan.cli import main
from caplan.cli._common import hazard_options, inline_hazards, read_scenario_file
from caplan.errors import ScenarioError
from caplan.io.esri import Raster, read_esri_ascii, write_esri_ascii

REPO = Path(__file__).resolve().parent.parent
SHARED = REPO.parent / "shared" / "data"
TURTLEBOT = SHARED / "ros" / "turtlebot3_world" / "map.yaml"
FIRE_FROM_NORTH = SHARED / "farsite" / "flatland_centerIgnit_3mph0deg7hr_atmRAWS_ArrivalTime.asc"
FIRE_FROM_SOUTH = SHARED / "farsite" / "flatland_centerIgnit_3mph180deg7hr_atmRAWS_ArrivalTime.asc"
MAPS = REPO / "examples" / "maps"


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["plan", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict[str, Any]:
    code, out, err = _run(capsys, *argv)
    assert code == 0, err
    data: dict[str, Any] = json.loads(out)
    return data


@pytest.fixture(scope="module", autouse=True)
def _shared_data() -> None:
    for path in (TURTLEBOT, FIRE_FROM_NORTH, FIRE_FROM_SOUTH):
        if not path.is_file():
            pytest.fail(f"{path} is missing; shared/ must sit beside the repository")


def test_turtlebot_map_plan_and_csv_in_metres(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    scenario = tmp_path / "tb3.json"
    scenario.write_text(
        json.dumps({"grid": {"width": 1, "height": 1}, "start": [150, 190], "goal": [240, 190]}),
        encoding="utf-8",
    )
    result = _json(capsys, str(scenario), "--map", str(TURTLEBOT), "--planner", "exact_time")
    assert result["status"] == "reached" and result["verified"]["collision_free"]
    code, out, _ = _run(
        capsys, str(scenario), "--map", str(TURTLEBOT), "--planner", "exact_time", "--format", "csv"
    )
    assert code == 0
    rows = list(csv.DictReader(io.StringIO(out)))
    assert len(rows) == len(result["trajectory"])
    assert (float(rows[0]["world_x"]), float(rows[0]["world_y"])) == pytest.approx((-2.475, -0.325))
    assert (float(rows[-1]["world_x"]), float(rows[-1]["world_y"])) == pytest.approx(
        (-10 + 240.5 * 0.05, -0.325)
    )


def test_unknown_cells_free_on_request(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    # [200, 100] is unknown (grey) in the TurtleBot3 map: a wall unless --unknown free.
    scenario = tmp_path / "tb3.json"
    scenario.write_text(
        json.dumps({"grid": {"width": 1, "height": 1}, "start": [200, 100], "goal": [201, 100]}),
        encoding="utf-8",
    )
    code, _, err = _run(capsys, str(scenario), "--map", str(TURTLEBOT))
    assert code == 2 and "START_OCCUPIED" in err
    result = _json(capsys, str(scenario), "--map", str(TURTLEBOT), "--unknown", "free")
    assert result["status"] == "reached"


def test_image_instead_of_yaml_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(
        capsys, str(MAPS / "room.json"), "--map", str(TURTLEBOT.with_suffix(".pgm"))
    )
    assert code == 2 and "give the map's YAML" in err


def test_sample_room_through_grid_ros_with_the_smoke_raster(
    capsys: pytest.CaptureFixture[str],
) -> None:
    smoke = str(MAPS / "sample_smoke.asc")
    quick = _json(
        capsys, str(MAPS / "room.json"), "--hazard", smoke, "--hazard-unit", "s", "--per-step", "1"
    )
    assert quick["status"] == "reached" and quick["verified"]["collision_free"]
    slow = _json(
        capsys, str(MAPS / "room.json"), "--hazard", smoke, "--hazard-unit", "s", "--per-step", "2"
    )
    assert slow["status"] == "no_path"


def _flatland(capsys: pytest.CaptureFixture[str], fire: Path, *extra: str) -> dict[str, Any]:
    return _json(
        capsys,
        str(MAPS / "flatland-crossing.json"),
        "--hazard",
        str(fire),
        "--hazard-unit",
        "min",
        *extra,
    )


def test_crossing_the_flatland_ahead_of_the_fire(capsys: pytest.CaptureFixture[str]) -> None:
    result = _flatland(capsys, FIRE_FROM_NORTH, "--per-step", "1")
    assert result["status"] == "reached" and result["verified"]["collision_free"]
    assert result["arrival_time"] == 95


def test_flatland_fire_side_matters_so_rows_are_not_flipped(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # The robot crosses row 60, south of the ignition (row 44). Wind from the north drives the
    # fire onto its row and forces a detour; wind from the south leaves the straight line open.
    south = _flatland(capsys, FIRE_FROM_NORTH, "--per-step", "2", "--planner", "exact_time")
    north = _flatland(capsys, FIRE_FROM_SOUTH, "--per-step", "2", "--planner", "exact_time")
    assert north["path_length"] == pytest.approx(95.0)
    assert south["path_length"] > 96.0
    assert south["verified"]["collision_free"] and north["verified"]["collision_free"]


def test_per_step_with_its_own_unit_is_converted(capsys: pytest.CaptureFixture[str]) -> None:
    minutes = _flatland(capsys, FIRE_FROM_NORTH, "--per-step", "2", "--planner", "exact_time")
    seconds = _flatland(capsys, FIRE_FROM_NORTH, "--per-step", "120s", "--planner", "exact_time")
    assert seconds["trajectory"] == minutes["trajectory"]
    args = argparse.Namespace(
        hazard=["x.asc"], hazard_unit="h", per_step="30min", hazard_offset=None
    )
    options = hazard_options(args)
    assert options.per_step == 0.5 and options.step_seconds == 1800.0


def test_ros_path_stamps_follow_the_hazard_time_base(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "path.json"
    code, text, _ = _run(
        capsys,
        str(MAPS / "flatland-crossing.json"),
        "--hazard",
        str(FIRE_FROM_NORTH),
        "--hazard-unit",
        "min",
        "--per-step",
        "0.5",
        "--format",
        "ros-path",
        "-o",
        str(out),
    )
    assert code == 0
    assert out.read_text(encoding="utf-8") == text
    path = json.loads(text)
    stamps = [p["header"]["stamp"]["sec"] for p in path["poses"][:3]]
    assert stamps == [0, 30, 60]  # half a minute a step
    first = path["poses"][0]["pose"]["position"]
    # cell [2, 60] of the 30 m grid whose lower-left corner is (20000, 20000)
    assert (first["x"], first["y"]) == pytest.approx((20000 + 2.5 * 30, 20000 + 39.5 * 30))
    # an explicit --step-seconds wins
    code, text, _ = _run(
        capsys,
        str(MAPS / "flatland-crossing.json"),
        "--hazard",
        str(FIRE_FROM_NORTH),
        "--hazard-unit",
        "min",
        "--per-step",
        "0.5",
        "--format",
        "geojson",
        "--step-seconds",
        "10",
    )
    times = json.loads(text)["properties"]["coordinateProperties"]["times"]
    assert times[:3] == [0.0, 10.0, 20.0]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--per-step", "30s"], "add --hazard-unit"),
        (["--per-step", "-1"], "--per-step must be"),
        (["--per-step", "0"], "--per-step must be > 0"),
        (["--hazard-offset", "1"], "DX,DY"),
        (["--hazard-offset=-1,0"], ">= 0"),
    ],
)
def test_bad_hazard_flags_are_one_line_errors(
    capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    code, out, err = _run(
        capsys, str(MAPS / "flatland-crossing.json"), "--hazard", str(FIRE_FROM_NORTH), *argv
    )
    assert code == 2 and out == ""
    assert message in err and "Traceback" not in err


def test_raster_of_another_size_is_an_error_not_a_resampling(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, _, err = _run(capsys, str(MAPS / "room.json"), "--hazard", str(FIRE_FROM_NORTH))
    assert code == 2
    assert "100 x 100 cells but the map is 40 x 24" in err and "--hazard-offset" in err


def test_raster_cell_size_must_match_the_map_resolution(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    fire = read_esri_ascii(FIRE_FROM_NORTH)
    coarse = tmp_path / "coarse.asc"
    write_esri_ascii(coarse, Raster(values=fire.values, cellsize=60.0))
    code, _, err = _run(capsys, str(MAPS / "flatland-crossing.json"), "--hazard", str(coarse))
    assert code == 2 and "does not resample" in err and "resolution is 30" in err


def test_offset_places_a_smaller_raster(tmp_path: Path) -> None:
    smoke = read_esri_ascii(MAPS / "sample_smoke.asc")
    data = {"grid": {"width": 50, "height": 30}, "start": [0, 0], "goal": [49, 29]}
    args = argparse.Namespace(
        hazard=[str(MAPS / "sample_smoke.asc")], hazard_unit="s", per_step="1", hazard_offset="5,3"
    )
    placed = inline_hazards(data, hazard_options(args))["hazards"][0]
    arrival = placed["arrival"]
    assert len(arrival) == 30 and all(len(row) == 50 for row in arrival)
    rows = smoke.arrival_rows()
    assert [row[5:45] for row in arrival[3:27]] == rows
    assert all(v is None for v in arrival[0] + arrival[29])
    assert all(row[:5] == [None] * 5 and row[45:] == [None] * 5 for row in arrival)
    assert placed["id"] == "sample_smoke" and placed["per_step"] == 1.0

    args.hazard_offset = "11,3"  # 11 + 40 > 50
    with pytest.raises(ScenarioError, match="outside the 50 x 30 map"):
        inline_hazards(data, hazard_options(args))


def test_grid_ros_is_read_relative_to_the_scenario() -> None:
    data = read_scenario_file(MAPS / "room.json")
    assert data["grid"]["resolution"] == 0.25
    assert data["grid"]["origin"] == [-5.0, -3.0, 0.0]
    assert len(data["grid"]["walls"]) == 24
    free = read_scenario_file(MAPS / "room.json", unknown="free")["grid"]["walls"]
    assert data["grid"]["walls"][20][35] == "@" and free[20][35] == "."


def test_movingai_map_still_works(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    scenario = tmp_path / "s.json"
    scenario.write_text(
        json.dumps({"grid": {"width": 1, "height": 1}, "start": [1, 1], "goal": [14, 14]}),
        encoding="utf-8",
    )
    movingai = SHARED / "movingai" / "empty-16-16.map"
    result = _json(capsys, str(scenario), "--map", str(movingai))
    assert result["status"] == "reached"


def test_geotiff_hazard_from_the_command_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    pytest.importorskip("rasterio")
    from caplan.io.geotiff import write_geotiff

    fire = read_esri_ascii(FIRE_FROM_NORTH)
    seconds = Raster(values=fire.values * 60.0, xll=fire.xll, yll=fire.yll, cellsize=30.0)
    tif = tmp_path / "fire.tif"
    write_geotiff(tif, seconds)
    from_tif = _json(
        capsys,
        str(MAPS / "flatland-crossing.json"),
        "--hazard",
        str(tif),
        "--hazard-unit",
        "s",
        "--per-step",
        "2min",
        "--planner",
        "exact_time",
    )
    from_asc = _flatland(capsys, FIRE_FROM_NORTH, "--per-step", "2", "--planner", "exact_time")
    assert from_tif["trajectory"] == from_asc["trajectory"]


def test_hazard_field_matches_the_raster(tmp_path: Path) -> None:
    from caplan import prepare

    args = argparse.Namespace(
        hazard=[str(FIRE_FROM_NORTH)], hazard_unit="min", per_step="0.5", hazard_offset=None
    )
    data = inline_hazards(read_scenario_file(MAPS / "flatland-crossing.json"), hazard_options(args))
    world = prepare(data)
    values = read_esri_ascii(FIRE_FROM_NORTH).values
    burned = ~np.isnan(values)
    assert world.hazard_field is not None
    np.testing.assert_array_equal(world.hazard_field[burned], np.floor(values[burned] / 0.5))


def test_predict_takes_the_same_hazard_flags(capsys: pytest.CaptureFixture[str]) -> None:
    """``caplan predict --hazard`` shows the fire where its arrival time says, minutes per step."""
    scenario = REPO / "examples" / "maps" / "flatland-crossing.json"
    arrival = read_esri_ascii(FIRE_FROM_NORTH).values
    for t in (60, 200):
        code = main(
            [
                "predict",
                str(scenario),
                "--at",
                str(t),
                "--hazard",
                str(FIRE_FROM_NORTH),
                "--hazard-unit",
                "min",
                "--per-step",
                "2",
            ]
        )
        out, err = capsys.readouterr()
        assert code == 0, err
        rows = json.loads(out)["occupied"]
        occupied = np.array([[ch == "@" for ch in row] for row in rows])
        # Two minutes a step: burning from step floor(arrival / 2) on.
        expected = ~np.isnan(arrival) & (np.floor(np.nan_to_num(arrival, nan=1e18) / 2) <= t)
        assert occupied.shape == arrival.shape
        assert (occupied == expected).all()
        assert 0 < int(expected.sum()) < expected.size

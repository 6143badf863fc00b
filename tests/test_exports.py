"""Result exports: CSV, GeoJSON and nav_msgs/Path, their world frame and their times."""

from __future__ import annotations

import csv
import io
import json
import math
from datetime import UTC, datetime
from typing import Any

import pytest

from caplan import plan
from caplan.errors import ScenarioError
from caplan.io.exports import FORMATS, Georef, export_result
from caplan.result import Result
from caplan.scenario import Grid

# the TurtleBot3 map's frame: 384 x 384 at 0.05 m, lower-left corner at (-10, -10)
TB3 = Georef(height=384, resolution=0.05, origin=(-10.0, -10.0, 0.0))


def _result(traj: list[list[int]]) -> dict[str, Any]:
    return {
        "status": "reached",
        "arrival_time": len(traj) - 1,
        "path_length": 0.0,
        "trajectory": traj,
        "intervals": [],
        "verified": {"collision_free": True, "first_collision": None},
        "stats": {"planning_ms": 0.0, "expanded": 0, "replans": 0},
        "planner": "exact_time",
    }


def test_formats_and_media_types() -> None:
    assert FORMATS == {
        "json": "application/json",
        "csv": "text/csv",
        "geojson": "application/geo+json",
        "ros-path": "application/json",
    }


def test_json_is_the_result_itself() -> None:
    result = plan({"grid": {"walls": ["....", ".@..", "...."]}, "start": [0, 0], "goal": [3, 2]})
    assert json.loads(export_result(result, "json")) == result.model_dump(mode="json")


def test_csv_in_cells_without_a_frame() -> None:
    text = export_result(_result([[0, 0], [1, 0], [1, 1]]), "csv")
    assert text == "t,x,y\n0,0,0\n1,1,0\n2,1,1\n"


def test_csv_world_columns_at_cell_centres_y_from_the_south() -> None:
    rows = list(
        csv.DictReader(
            io.StringIO(export_result(_result([[150, 190], [0, 0], [383, 383]]), "csv", georef=TB3))
        )
    )
    assert list(rows[0]) == ["t", "x", "y", "world_x", "world_y"]
    # x = -10 + (150 + 0.5) * 0.05; y = -10 + (384 - 1 - 190 + 0.5) * 0.05
    assert float(rows[0]["world_x"]) == pytest.approx(-2.475)
    assert float(rows[0]["world_y"]) == pytest.approx(-0.325)
    # row 0 (the image's top) is the north edge: the largest y; the last row the smallest
    assert float(rows[1]["world_y"]) == pytest.approx(-10 + 383.5 * 0.05)
    assert float(rows[2]["world_y"]) == pytest.approx(-10 + 0.5 * 0.05)
    assert rows[1]["world_y"] == "9.175"  # no float noise in the text


def test_csv_of_an_ungeoreferenced_grid_has_cells_only() -> None:
    georef = Georef.from_grid(Grid(width=4, height=3))
    assert not georef.georeferenced
    assert export_result(_result([[0, 0]]), "csv", georef=georef) == "t,x,y\n0,0,0\n"


def test_geojson_linestring_with_times_and_steps() -> None:
    doc = json.loads(
        export_result(
            _result([[150, 190], [151, 190], [151, 189]]), "geojson", georef=TB3, step_seconds=0.5
        )
    )
    assert doc["type"] == "Feature"
    assert doc["geometry"]["type"] == "LineString"
    coords = doc["geometry"]["coordinates"]
    assert coords[0] == pytest.approx([-2.475, -0.325])
    assert coords[2] == pytest.approx([-2.425, -0.275])  # one row up is 5 cm north
    props = doc["properties"]
    assert props["t_step"] == [0, 1, 2]
    assert props["coordinateProperties"]["times"] == [0.0, 0.5, 1.0]
    assert props["coordinates"] == "world" and props["frame_id"] == "map"
    assert props["status"] == "reached"


def test_geojson_times_as_iso_with_a_start_time_and_a_point_for_one_position() -> None:
    start = datetime(2026, 7, 1, 12, 0, tzinfo=UTC)
    doc = json.loads(export_result(_result([[3, 4]]), "geojson", step_seconds=30, start_time=start))
    assert doc["geometry"] == {"type": "Point", "coordinates": [3, 4]}
    assert doc["properties"]["coordinateProperties"]["times"] == ["2026-07-01T12:00:00Z"]
    two = json.loads(
        export_result(_result([[3, 4], [4, 4]]), "geojson", step_seconds=30, start_time=start)
    )
    assert two["properties"]["coordinateProperties"]["times"][1] == "2026-07-01T12:00:30Z"


def test_ros_path_poses_stamps_and_headings() -> None:
    traj = [[10, 10], [10, 10], [11, 10], [11, 9], [11, 9]]  # wait, east, north, wait
    path = json.loads(export_result(_result(traj), "ros-path", georef=TB3, step_seconds=0.5))
    assert path["header"]["frame_id"] == "map"
    poses = path["poses"]
    assert len(poses) == len(traj)
    assert [p["header"]["stamp"] for p in poses] == [
        {"sec": 0, "nanosec": 0},
        {"sec": 0, "nanosec": 500_000_000},
        {"sec": 1, "nanosec": 0},
        {"sec": 1, "nanosec": 500_000_000},
        {"sec": 2, "nanosec": 0},
    ]
    assert all(p["header"]["frame_id"] == "map" for p in poses)
    first = poses[0]["pose"]["position"]
    assert (first["x"], first["y"], first["z"]) == pytest.approx((-9.475, 8.675, 0.0))
    yaws = [
        2 * math.atan2(p["pose"]["orientation"]["z"], p["pose"]["orientation"]["w"]) for p in poses
    ]
    # the wait before the first move already faces east; moving up a row faces north
    assert yaws == pytest.approx([0.0, 0.0, math.pi / 2, math.pi / 2, math.pi / 2])


def test_ros_path_absolute_stamps_with_a_start_time() -> None:
    start = datetime(2026, 7, 1, 12, 0, tzinfo=UTC)
    path = json.loads(
        export_result(
            _result([[0, 0], [1, 0]]),
            "ros-path",
            georef=Georef(height=1),
            step_seconds=2.5,
            start_time=start,
        )
    )
    epoch = int(start.timestamp())
    assert path["poses"][1]["header"]["stamp"] == {"sec": epoch + 2, "nanosec": 500_000_000}


def test_origin_yaw_rotates_the_grid_about_its_origin() -> None:
    georef = Georef(height=2, resolution=1.0, origin=(5.0, 5.0, math.pi / 2))
    # cell [0, 1] is the lower-left cell: local (0.5, 0.5) turned a quarter is (-0.5, 0.5)
    assert georef.world(0, 1) == pytest.approx((4.5, 5.5))


def test_georef_from_a_georeferenced_grid() -> None:
    georef = Georef.from_grid(Grid(width=3, height=2, resolution=0.5, origin=(1.0, 2.0)))
    assert georef == Georef(height=2, resolution=0.5, origin=(1.0, 2.0, 0.0))
    assert georef.world(0, 1) == (1.25, 2.25)


def test_bad_requests_are_clear_errors() -> None:
    with pytest.raises(ScenarioError, match="unknown format 'kml'") as info:
        export_result(_result([[0, 0]]), "kml")
    assert info.value.field == "format"
    with pytest.raises(ScenarioError, match="needs the grid's frame"):
        export_result(_result([[0, 0]]), "ros-path")
    with pytest.raises(ScenarioError, match="step_seconds"):
        export_result(_result([[0, 0]]), "csv", step_seconds=0)


def test_a_result_model_exports_like_its_dict() -> None:
    result = Result.model_validate(_result([[0, 0], [1, 1]]))
    assert export_result(result, "csv") == export_result(_result([[0, 0], [1, 1]]), "csv")

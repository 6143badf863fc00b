"""A result's trajectory in the forms other tools read: JSON, CSV, GeoJSON, ``nav_msgs/Path``.

``export_result(result, fmt, georef=...)`` is the one entry point; the command line
(``caplan plan --format``) and the service (``?format=`` / ``Accept``) both call it, and
``FORMATS`` maps each format name to the media type to answer with.

World coordinates. A ``Georef`` says where the grid lies: ``resolution`` (world units per cell),
``origin`` ``(x, y, yaw)`` of the lower-left corner of the grid (ROS ``map_server``'s origin)
and the grid's ``height``. Grid row 0 is the top, so a cell's centre is

    local_x = (col + 0.5) * resolution
    local_y = (height - 1 - row + 0.5) * resolution       (y counted from the south)
    world   = origin_xy + R(yaw) @ local

Times. Step ``t`` lasts ``step_seconds`` (default 1 s), so a point's time is
``t * step_seconds`` seconds after the start; with ``start_time`` (an aware datetime) the
ROS stamps are absolute (Unix time) and the GeoJSON times ISO 8601 strings, otherwise stamps
start at 0 and GeoJSON times are seconds from the start.

Formats:
``json``      the result itself (SPEC section 6).
``csv``       ``t,x,y`` (cells), plus ``world_x,world_y`` when the grid is georeferenced.
``geojson``   a Feature: a LineString (a Point for a one-position trajectory) in world
              coordinates when georeferenced, else in cells ``[x, y]``; per-point
              ``properties.coordinateProperties.times`` and ``properties.t_step``.
``ros-path``  ``nav_msgs/Path`` as JSON with ROS 2 field names (``sec``/``nanosec``): frame
              ``map``, one PoseStamped per step, positions at cell centres, each pose facing
              along its next move (a wait keeps the heading).

A result for agents (SPEC section 11): ``csv`` rows are ``agent,t,x,y[,world_x,world_y]``, one
agent after another; ``geojson`` is a FeatureCollection of one Feature per agent (its id,
status, arrival time, goal and hazard verdict in ``properties``; the fleet's status, sum of
costs, makespan and conflicts in the collection's ``properties``); ``ros-path`` is one
``nav_msgs/Path`` per agent: ``{"agents": {id: Path, ...}}`` (a fleet manager publishes each on
its robot's topic).
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from itertools import pairwise
from typing import Any

from caplan.errors import ScenarioError
from caplan.result import Result
from caplan.scenario import Grid

__all__ = ["FORMATS", "Georef", "export_result"]

FORMATS: dict[str, str] = {
    "json": "application/json",
    "csv": "text/csv",
    "geojson": "application/geo+json",
    "ros-path": "application/json",
}


@dataclass(frozen=True)
class Georef:
    """Where a grid lies in the world (see the module docstring)."""

    height: int
    resolution: float = 1.0
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    georeferenced: bool = True
    frame_id: str = "map"

    def __post_init__(self) -> None:
        if self.height < 1:
            raise ValueError(f"height must be >= 1, got {self.height}")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"resolution must be a finite number > 0, got {self.resolution}")

    @classmethod
    def from_grid(cls, grid: Grid, frame_id: str = "map") -> Georef:
        """The grid's own frame; ``georeferenced`` is False (unit cells at 0, 0) without
        ``grid.resolution``."""
        height = grid.shape[0]
        if grid.resolution is None:
            return cls(height=height, georeferenced=False, frame_id=frame_id)
        ox, oy, *rest = grid.origin or (0.0, 0.0)
        return cls(
            height=height,
            resolution=grid.resolution,
            origin=(ox, oy, rest[0] if rest else 0.0),
            frame_id=frame_id,
        )

    def world(self, x: int, y: int) -> tuple[float, float]:
        """The world position of the centre of cell ``[x, y]``."""
        lx = (x + 0.5) * self.resolution
        ly = (self.height - 1 - y + 0.5) * self.resolution
        ox, oy, yaw = self.origin
        if yaw:
            c, s = math.cos(yaw), math.sin(yaw)
            lx, ly = c * lx - s * ly, s * lx + c * ly
        return _clean(ox + lx), _clean(oy + ly)


def _clean(value: float) -> float:
    """Drop float noise such as -9.975000000000001 (nanometres at most for metre maps)."""
    return round(value, 9) + 0.0


def _as_dict(result: Result | Mapping[str, Any]) -> dict[str, Any]:
    if isinstance(result, Result):
        return result.model_dump(mode="json")
    return dict(result)


def _trajectory(data: Mapping[str, Any]) -> list[tuple[int, int]]:
    return [(int(p[0]), int(p[1])) for p in data.get("trajectory") or []]


def _seconds(t: int, step_seconds: float) -> float:
    return _clean(t * step_seconds)


def _csv(traj: Sequence[tuple[int, int]], georef: Georef | None) -> str:
    world = georef is not None and georef.georeferenced
    out = io.StringIO()
    out.write("t,x,y,world_x,world_y\n" if world else "t,x,y\n")
    _csv_rows(out, "", traj, georef)
    return out.getvalue()


def _csv_rows(
    out: io.StringIO, prefix: str, traj: Sequence[tuple[int, int]], georef: Georef | None
) -> None:
    world = georef is not None and georef.georeferenced
    for t, (x, y) in enumerate(traj):
        if world:
            assert georef is not None
            wx, wy = georef.world(x, y)
            out.write(f"{prefix}{t},{x},{y},{wx!r},{wy!r}\n")
        else:
            out.write(f"{prefix}{t},{x},{y}\n")


def _csv_field(text: str) -> str:
    """An agent id as one CSV field (quoted when it holds a comma, a quote or a line end)."""
    if any(ch in text for ch in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


def _fleet_csv(data: Mapping[str, Any], georef: Georef | None) -> str:
    world = georef is not None and georef.georeferenced
    out = io.StringIO()
    out.write("agent,t,x,y,world_x,world_y\n" if world else "agent,t,x,y\n")
    for agent in data["agents"]:
        _csv_rows(out, _csv_field(str(agent["id"])) + ",", _trajectory(agent), georef)
    return out.getvalue()


def _iso(start: datetime, seconds: float) -> str:
    moment = (start + timedelta(seconds=seconds)).astimezone(UTC)
    return moment.isoformat().replace("+00:00", "Z")


def _geojson(
    data: Mapping[str, Any],
    traj: Sequence[tuple[int, int]],
    georef: Georef | None,
    step_seconds: float,
    start_time: datetime | None,
) -> str:
    feature = _feature(data, traj, georef, step_seconds, start_time)
    return json.dumps(feature, indent=2) + "\n"


def _fleet_geojson(
    data: Mapping[str, Any], georef: Georef | None, step_seconds: float, start_time: datetime | None
) -> str:
    features = []
    for agent in data["agents"]:
        feature = _feature(
            {**agent, "planner": data.get("planner")},
            _trajectory(agent),
            georef,
            step_seconds,
            start_time,
        )
        feature["id"] = str(agent["id"])
        feature["properties"] = {
            "agent": str(agent["id"]),
            "goal": agent.get("goal"),
            **feature["properties"],
        }
        features.append(feature)
    verified = data.get("verified") or {}
    collection = {
        "type": "FeatureCollection",
        "features": features,
        "properties": {
            "status": data.get("status"),
            "planner": data.get("planner"),
            "sum_of_costs": data.get("sum_of_costs"),
            "makespan": data.get("makespan"),
            "collision_free": verified.get("collision_free"),
            "agent_conflicts": verified.get("agent_conflicts"),
        },
    }
    return json.dumps(collection, indent=2) + "\n"


def _feature(
    data: Mapping[str, Any],
    traj: Sequence[tuple[int, int]],
    georef: Georef | None,
    step_seconds: float,
    start_time: datetime | None,
) -> dict[str, Any]:
    world = georef is not None and georef.georeferenced
    coords: list[list[float]] = []
    for x, y in traj:
        if world:
            assert georef is not None
            coords.append(list(georef.world(x, y)))
        else:
            coords.append([x, y])
    seconds = [_seconds(t, step_seconds) for t in range(len(traj))]
    times: list[Any] = seconds if start_time is None else [_iso(start_time, s) for s in seconds]
    geometry: dict[str, Any]
    if len(coords) == 1:
        geometry = {"type": "Point", "coordinates": coords[0]}
    else:
        geometry = {"type": "LineString", "coordinates": coords}
    properties: dict[str, Any] = {
        "status": data.get("status"),
        "arrival_time": data.get("arrival_time"),
        "path_length": data.get("path_length"),
        "planner": data.get("planner"),
        "collision_free": (data.get("verified") or {}).get("collision_free"),
        "coordinates": "world" if world else "cells (x = column, y = row from the top)",
        "step_seconds": step_seconds,
        "t_step": list(range(len(traj))),
        "coordinateProperties": {"times": times},
    }
    if world:
        assert georef is not None
        properties["frame_id"] = georef.frame_id
        properties["resolution"] = georef.resolution
    return {"type": "Feature", "geometry": geometry, "properties": properties}


def _stamp(seconds: float, start_time: datetime | None) -> dict[str, int]:
    if start_time is not None:
        seconds += start_time.timestamp()
    whole = math.floor(seconds)
    nanosec = round((seconds - whole) * 1e9)
    if nanosec >= 1_000_000_000:
        whole, nanosec = whole + 1, nanosec - 1_000_000_000
    return {"sec": int(whole), "nanosec": int(nanosec)}


def _headings(traj: Sequence[tuple[int, int]], yaw0: float) -> list[float]:
    """Yaw of each pose: along its next move (y counted from the south); a wait keeps the
    heading it had, and waits before the first move already face that move."""
    moves: list[float | None] = []
    for (x0, y0), (x1, y1) in pairwise(traj):
        moves.append(math.atan2(y0 - y1, x1 - x0) if (x0, y0) != (x1, y1) else None)
    heading = next((m for m in moves if m is not None), 0.0)
    yaws = []
    for t in range(len(traj)):
        move = moves[t] if t < len(moves) else None
        if move is not None:
            heading = move
        yaws.append(heading + yaw0)
    return yaws


def _ros_path(
    traj: Sequence[tuple[int, int]],
    georef: Georef | None,
    step_seconds: float,
    start_time: datetime | None,
) -> str:
    return json.dumps(_path_message(traj, georef, step_seconds, start_time), indent=2) + "\n"


def _fleet_ros_paths(
    data: Mapping[str, Any], georef: Georef | None, step_seconds: float, start_time: datetime | None
) -> str:
    paths = {
        str(agent["id"]): _path_message(_trajectory(agent), georef, step_seconds, start_time)
        for agent in data["agents"]
    }
    return json.dumps({"agents": paths}, indent=2) + "\n"


def _path_message(
    traj: Sequence[tuple[int, int]],
    georef: Georef | None,
    step_seconds: float,
    start_time: datetime | None,
) -> dict[str, Any]:
    if georef is None:
        raise ScenarioError(
            "the ros-path format needs the grid's frame (georef=Georef.from_grid(grid)): "
            "y is counted from the south, which needs the grid's height",
            field="format",
        )
    poses = []
    for t, ((x, y), yaw) in enumerate(zip(traj, _headings(traj, georef.origin[2]), strict=True)):
        wx, wy = georef.world(x, y)
        poses.append(
            {
                "header": {
                    "stamp": _stamp(t * step_seconds, start_time),
                    "frame_id": georef.frame_id,
                },
                "pose": {
                    "position": {"x": wx, "y": wy, "z": 0.0},
                    "orientation": {
                        "x": 0.0,
                        "y": 0.0,
                        "z": _clean(math.sin(yaw / 2)),
                        "w": _clean(math.cos(yaw / 2)),
                    },
                },
            }
        )
    return {
        "header": {"stamp": _stamp(0.0, start_time), "frame_id": georef.frame_id},
        "poses": poses,
    }


def export_result(
    result: Result | Mapping[str, Any],
    fmt: str,
    *,
    georef: Georef | None = None,
    step_seconds: float = 1.0,
    start_time: datetime | None = None,
) -> str:
    """``result`` as text in format ``fmt`` (a key of ``FORMATS``).

    ``georef`` gives world coordinates (CSV world columns, GeoJSON in world units; required for
    ``ros-path``); ``step_seconds`` and ``start_time`` set the time base of stamps and times.
    """
    if fmt not in FORMATS:
        raise ScenarioError(
            f"unknown format {fmt!r}; expected one of {', '.join(FORMATS)}", field="format"
        )
    if not (math.isfinite(step_seconds) and step_seconds > 0):
        raise ScenarioError(
            f"step_seconds must be a finite number > 0, got {step_seconds}", field="step_seconds"
        )
    if start_time is not None and start_time.tzinfo is None:
        start_time = start_time.replace(tzinfo=UTC)
    data = _as_dict(result)
    if fmt == "json":
        return json.dumps(data, indent=2) + "\n"
    if data.get("agents") is not None:
        if fmt == "csv":
            return _fleet_csv(data, georef)
        if fmt == "geojson":
            return _fleet_geojson(data, georef, step_seconds, start_time)
        return _fleet_ros_paths(data, georef, step_seconds, start_time)
    traj = _trajectory(data)
    if fmt == "csv":
        return _csv(traj, georef)
    if fmt == "geojson":
        return _geojson(data, traj, georef, step_seconds, start_time)
    return _ros_path(traj, georef, step_seconds, start_time)

"""Helpers shared by the subcommands: reading scenario, map and hazard files, writing output.

Only the command line reads files named in a scenario or on the command line; the service
never does (it takes the grid and the ``hazards`` arrays inline).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

from caplan.errors import ScenarioError
from caplan.io.mapf import read_mapf_scen
from caplan.io.movingai import read_movingai_map
from caplan.limits import InputLimits

__all__ = [
    "HAZARD_UNITS",
    "HazardOptions",
    "add_hazard_arguments",
    "add_limit_arguments",
    "add_map_arguments",
    "add_mapf_arguments",
    "emit_json",
    "emit_text",
    "hazard_options",
    "inline_hazards",
    "input_limits",
    "read_json",
    "read_map",
    "read_scenario_args",
    "read_scenario_file",
    "with_mapf_agents",
]

HAZARD_UNITS: dict[str, float] = {"s": 1.0, "min": 60.0, "h": 3600.0}
"""Seconds in each unit a raster may be written in."""

_ROS_SUFFIXES = (".yaml", ".yml")
_IMAGE_SUFFIXES = (".pgm", ".png", ".bmp", ".jpg", ".jpeg")


def read_json(path: str | Path, what: str = "scenario") -> Any:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"cannot read {what} file {path}: {exc.strerror or exc}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            f"{path} is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}"
        ) from None


def read_map(
    path: str | Path, *, ros_thresholds: str = "humble", unknown: str = "wall"
) -> dict[str, Any]:
    """A scenario ``grid`` object from a map file: a ROS map YAML or a MovingAI ``.map``.

    A ROS map keeps its ``resolution`` and ``origin``; its unknown cells become walls unless
    ``unknown="free"``. An image path is refused: the YAML holds the thresholds.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in _ROS_SUFFIXES or suffix in _IMAGE_SUFFIXES:
        from caplan.io.rosmap import READINGS, UnknownAs, load_ros_map

        if ros_thresholds not in READINGS:
            raise ScenarioError(
                f"--ros-thresholds is one of {', '.join(READINGS)}, got {ros_thresholds!r}",
                field="ros_thresholds",
            )
        if unknown not in ("wall", "free"):
            raise ScenarioError(f"--unknown is 'wall' or 'free', got {unknown!r}", field="unknown")
        ros = load_ros_map(path, reading=ros_thresholds)
        return ros.grid(cast("UnknownAs", unknown))
    return {"walls": read_movingai_map(path)}


def read_scenario_file(
    path: str | Path,
    map_path: str | None = None,
    *,
    ros_thresholds: str = "humble",
    unknown: str = "wall",
) -> dict[str, Any]:
    """A scenario dict from a JSON file, with the maps it names read and inlined.

    ``map_path`` (``--map``) replaces the grid; otherwise ``grid.movingai`` (a ``.map``) or
    ``grid.ros`` (a map YAML), relative to the scenario file, is read into ``grid``; other
    ``grid`` keys given beside it win over what the file says (e.g. ``resolution``).
    """
    data = read_json(path)
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: a scenario is a JSON object, got {type(data).__name__}")
    grid = data.get("grid")
    opts = {"ros_thresholds": ros_thresholds, "unknown": unknown}
    if map_path is not None:
        data["grid"] = read_map(map_path, **opts)
    elif isinstance(grid, dict) and ("movingai" in grid or "ros" in grid):
        if "movingai" in grid and "ros" in grid:
            raise ScenarioError("give grid.movingai or grid.ros, not both", field="grid")
        key = "movingai" if "movingai" in grid else "ros"
        ref = Path(str(grid[key]))
        if not ref.is_absolute():
            ref = Path(path).parent / ref
        if key == "ros" and ref.suffix.lower() not in _ROS_SUFFIXES + _IMAGE_SUFFIXES:
            raise ScenarioError(
                f"grid.ros must name a map YAML file, got {grid[key]!r}", field="grid.ros"
            )
        rest = {k: v for k, v in grid.items() if k != key}
        loaded = read_map(ref, **opts) if key == "ros" else {"walls": read_movingai_map(ref)}
        data["grid"] = {**loaded, **rest}
    return data


def read_scenario_args(args: argparse.Namespace) -> tuple[dict[str, Any], HazardOptions]:
    """The scenario of a command with the map and hazard options (plan, predict), maps and
    rasters inlined, and the hazard options it was read with; with ``--mapf-scen`` its agents
    come from the MAPF benchmark file (``with_mapf_agents``)."""
    hazards = hazard_options(args)
    mapf = getattr(args, "mapf_scen", None)
    if getattr(args, "scenario", None) is None:
        if mapf is None:
            raise ScenarioError("give a scenario file, or --mapf-scen FILE", field="scenario")
        data: dict[str, Any] = {}
    else:
        data = read_scenario_file(
            args.scenario, args.map_path, ros_thresholds=args.ros_thresholds, unknown=args.unknown
        )
    if mapf is not None:
        data = with_mapf_agents(data, mapf, args.agents, args.map_path, args.at_goal)
    elif getattr(args, "agents", None) is not None or getattr(args, "at_goal", None) is not None:
        raise ScenarioError("--agents and --at-goal go with --mapf-scen FILE", field="mapf_scen")
    return inline_hazards(data, hazards), hazards


# --- MAPF benchmark files -------------------------------------------------------------------


def add_mapf_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--mapf-scen",
        metavar="FILE",
        help="agents from a MovingAI MAPF .scen file (one agent a row); the map is the scen's "
        "map column, next to the scen file, unless --map is given",
    )
    parser.add_argument(
        "--agents", type=int, metavar="K", help="with --mapf-scen: the first K rows (default all)"
    )
    parser.add_argument(
        "--at-goal",
        choices=("stay", "leave"),
        default=None,
        help="with --mapf-scen: multi.at_goal (default: the scenario's, else stay, the "
        "benchmark's rule)",
    )


def with_mapf_agents(
    data: dict[str, Any],
    scen_path: str,
    agents: int | None,
    map_path: str | None,
    at_goal: str | None,
) -> dict[str, Any]:
    """The scenario with its agents (and, without --map, its grid) from a MAPF ``.scen``.

    Without a scenario file the problem is the benchmark's own: 4-connected moves with waits
    and agents that stay on their goals; a scenario file's ``robot`` and ``multi`` are kept.
    """
    given = bool(data)
    scen = read_mapf_scen(scen_path, agents)
    if map_path is None:
        if not scen.map_path.is_file():
            raise ScenarioError(
                f"the scen's map {scen.map_name!r} is not next to it ({scen.map_path}); "
                "give --map FILE",
                field="mapf_scen",
            )
        data = {**data, "grid": {"walls": read_movingai_map(scen.map_path)}}
    elif not given:
        data = {"grid": read_map(map_path)}
    height, width = _grid_shape(data)
    if (width, height) != (scen.width, scen.height):
        raise ScenarioError(
            f"{scen_path} is for a {scen.width}x{scen.height} map but the grid is {width}x{height}",
            field="mapf_scen",
        )
    out = {k: v for k, v in data.items() if k not in ("start", "goal")}
    out["agents"] = [
        {"id": str(i), "start": list(a.start), "goal": list(a.goal)}
        for i, a in enumerate(scen.agents)
    ]
    multi = dict(out.get("multi") or {})
    if at_goal is not None or "at_goal" not in multi:
        multi["at_goal"] = at_goal or "stay"
    out["multi"] = multi
    if not given:
        out["robot"] = {"neighborhood": "von_neumann"}
    return out


# --- hazard rasters -------------------------------------------------------------------------


@dataclass(frozen=True)
class HazardOptions:
    """What ``--hazard`` and its companions asked for, checked."""

    files: tuple[str, ...]
    unit: str | None  # the unit the raster's values are written in
    per_step: float  # raster units per time step
    offset: tuple[int, int] | None
    step_seconds: float | None  # seconds per step, when the unit says so
    ensemble: bool = False  # the files are the members of one hazard (SPEC section 10)


def add_limit_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--max-cells",
        type=int,
        default=None,
        metavar="N",
        help=f"largest grid accepted, in cells (default {InputLimits.max_cells:,}); a big map "
        "takes some 60-90 bytes of memory per cell",
    )


def input_limits(args: argparse.Namespace) -> InputLimits:
    """The library's limits, with the ones the command line raised."""
    if args.max_cells is None:
        return InputLimits()
    if args.max_cells < 1:
        raise ScenarioError(f"--max-cells must be >= 1, got {args.max_cells}", field="max_cells")
    return InputLimits(max_cells=args.max_cells)


def add_map_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--map",
        dest="map_path",
        metavar="FILE",
        help="the grid from a map file: a ROS map YAML (map.yaml, with its PGM/PNG) or a "
        "MovingAI .map; replaces scenario.grid",
    )
    parser.add_argument(
        "--ros-thresholds",
        choices=("humble", "jazzy"),
        default="humble",
        help="how a ROS map's pixels meet its thresholds: humble = ROS 1 and ROS 2 up to "
        "Humble (mean of channels, strict > and <); jazzy = later nav2 (grey, inclusive >= "
        "and <=, alpha < 255 unknown). Default humble",
    )
    parser.add_argument(
        "--unknown",
        choices=("wall", "free"),
        default="wall",
        help="what a ROS map's unknown cells are (default wall, the safe side)",
    )


def add_hazard_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--ensemble",
        action="store_true",
        help="the --hazard files are the members of one ensemble (one hazard, K members; "
        "SPEC section 10) rather than separate hazards",
    )
    parser.add_argument(
        "--hazard",
        action="append",
        default=[],
        metavar="FILE",
        help="an arrival-time raster (ESRI ASCII .asc, or GeoTIFF .tif with caplan[geo]) to "
        "add as a hazard; repeatable, the options below apply to each",
    )
    parser.add_argument(
        "--hazard-unit",
        choices=tuple(HAZARD_UNITS),
        default=None,
        help="the unit the raster's times are written in (FARSITE: min, LISFLOOD-FP: h, "
        "ELMFIRE: s); lets --per-step carry its own unit and gives each step its seconds",
    )
    parser.add_argument(
        "--per-step",
        default="1",
        metavar="DT[UNIT]",
        help="how long one time step lasts: a number in the raster's unit (0.5), or with a "
        "unit of its own (30s, 0.5min, 0.01h; needs --hazard-unit). Default 1",
    )
    parser.add_argument(
        "--hazard-offset",
        default=None,
        metavar="DX,DY",
        help="place a raster smaller than the map with its first (north) row and column at "
        "map cell [DX, DY]; map cells outside it are never reached",
    )


_PER_STEP = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*(s|min|h)?\s*$")


def hazard_options(args: argparse.Namespace) -> HazardOptions:
    """Check the hazard flags; ``per_step`` comes back in the raster's own unit."""
    files = tuple(getattr(args, "hazard", None) or ())
    unit = getattr(args, "hazard_unit", None)
    text = str(getattr(args, "per_step", "1"))
    match = _PER_STEP.match(text)
    if not match:
        raise ScenarioError(
            f"--per-step must be a number > 0, optionally with a unit s, min or h (e.g. 0.5 or "
            f"30s), got {text!r}",
            field="per_step",
        )
    value, own_unit = float(match.group(1)), match.group(2)
    if not (math.isfinite(value) and value > 0):
        raise ScenarioError(f"--per-step must be > 0, got {text!r}", field="per_step")
    if own_unit is not None:
        if unit is None:
            raise ScenarioError(
                f"--per-step {text} has a unit but the raster's is not known; add "
                "--hazard-unit s|min|h (the unit the raster's times are written in)",
                field="per_step",
            )
        value = value * HAZARD_UNITS[own_unit] / HAZARD_UNITS[unit]
    offset = None
    raw = getattr(args, "hazard_offset", None)
    if raw is not None:
        parts = str(raw).split(",")
        try:
            dx, dy = (int(p) for p in parts)
        except ValueError:
            raise ScenarioError(
                f"--hazard-offset is DX,DY in whole cells (e.g. 10,5), got {raw!r}",
                field="hazard_offset",
            ) from None
        if dx < 0 or dy < 0:
            raise ScenarioError(
                f"--hazard-offset must be >= 0 in both axes, got {raw!r}", field="hazard_offset"
            )
        offset = (dx, dy)
    seconds = None if unit is None else value * HAZARD_UNITS[unit]
    ensemble = bool(getattr(args, "ensemble", False))
    if ensemble and len(files) < 1:
        raise ScenarioError("--ensemble needs --hazard files (one per member)", field="ensemble")
    return HazardOptions(files, unit, value, offset, seconds, ensemble)


def _grid_shape(data: dict[str, Any]) -> tuple[int, int]:
    grid = data.get("grid")
    if isinstance(grid, dict):
        walls = grid.get("walls")
        if isinstance(walls, list) and walls and all(isinstance(r, str) for r in walls):
            return len(walls), len(walls[0])
        w, h = grid.get("width"), grid.get("height")
        if isinstance(w, int) and isinstance(h, int) and w > 0 and h > 0:
            return h, w
    raise ScenarioError(
        "a hazard raster needs the scenario's grid size: give grid.walls, "
        "grid.width and grid.height, or --map",
        field="grid",
    )


def _read_raster(path: str) -> Any:
    suffix = Path(path).suffix.lower()
    if suffix in (".tif", ".tiff"):
        from caplan.io.geotiff import read_geotiff

        return read_geotiff(path)
    from caplan.io.esri import read_esri_ascii

    return read_esri_ascii(path)


def inline_hazards(data: dict[str, Any], options: HazardOptions) -> dict[str, Any]:
    """Append each ``--hazard`` raster to ``data["hazards"]`` as an inline arrival array.

    Without an offset the raster must be the map's size; with one it must fit inside the map.
    When the grid has a ``resolution``, the raster's cell size must equal it.
    """
    if not options.files:
        return data
    height, width = _grid_shape(data)
    hazards = list(data.get("hazards") or [])
    grid = data.get("grid") or {}
    resolution = grid.get("resolution") if isinstance(grid, dict) else None
    for name in options.files:
        raster = _read_raster(name)
        rows, cols = raster.shape
        arrival = raster.arrival_rows()
        if options.offset is None:
            if (rows, cols) != (height, width):
                raise ScenarioError(
                    f"{name} is {cols} x {rows} cells but the map is {width} x {height}; caplan "
                    "does not resample (give --hazard-offset DX,DY to place a smaller raster)",
                    field="hazard",
                )
        else:
            dx, dy = options.offset
            if dx + cols > width or dy + rows > height:
                raise ScenarioError(
                    f"{name} ({cols} x {rows}) at offset {dx},{dy} reaches column "
                    f"{dx + cols - 1}, row {dy + rows - 1}, outside the {width} x {height} map",
                    field="hazard_offset",
                )
            full: list[list[float | None]] = [[None] * width for _ in range(height)]
            for r, row in enumerate(arrival):
                full[dy + r][dx : dx + cols] = row
            arrival = full
        if isinstance(resolution, int | float) and not math.isclose(
            raster.cellsize, float(resolution), rel_tol=1e-6
        ):
            raise ScenarioError(
                f"{name}: cells are {raster.cellsize:g} wide but the map's resolution is "
                f"{resolution:g}; caplan does not resample",
                field="hazard",
            )
        hazards.append({"id": Path(name).stem, "arrival": arrival, "per_step": options.per_step})
    if options.ensemble:
        return _as_members(data, hazards, len(options.files))
    return {**data, "hazards": hazards}


def _as_members(data: dict[str, Any], hazards: list[dict[str, Any]], k: int) -> dict[str, Any]:
    """The last k hazards (the --hazard files) as the K members of one hazard."""
    given, files = hazards[:-k], hazards[-k:]
    if data.get("ensemble", 1) not in (1, k):
        raise ScenarioError(
            f"--ensemble with {k} --hazard files, but the scenario's ensemble is "
            f"{data['ensemble']}",
            field="ensemble",
        )
    member = {
        "id": "+".join(h["id"] for h in files),
        "members": [h["arrival"] for h in files],
        "per_step": files[0]["per_step"],
    }
    return {**data, "ensemble": k, "hazards": [*given, member]}


# --- output ---------------------------------------------------------------------------------


def emit_text(text: str, out: str | None = None) -> None:
    """Print ``text``; also write it to ``out`` when given."""
    if out:
        Path(out).write_text(text, encoding="utf-8")
    sys.stdout.write(text)


# An innermost list of numbers: a cell [x, y] or a short row, kept on one line when indenting.
_FLAT_LIST = re.compile(r"\[\s+(-?[\d.eE+-]+(?:,\s+-?[\d.eE+-]+)*)\s+\]")


def _one_line(match: re.Match[str]) -> str:
    return "[" + ", ".join(part.strip() for part in match.group(1).split(",")) + "]"


def emit_json(payload: Any, out: str | None = None, *, indent: int | None = 2) -> None:
    """Print ``payload`` as JSON; also write it to ``out`` when given.

    Indented for people, but with each cell ``[x, y]`` on one line: a trajectory of a thousand
    cells is a thousand lines, not four thousand.
    """
    text = json.dumps(payload, indent=indent)
    if indent is not None:
        text = _FLAT_LIST.sub(_one_line, text)
    emit_text(text + "\n", out)

"""``caplan plan SCENARIO.json [--planner NAME] [--map FILE] [--hazard FILE ...] [-o OUT]``.

``--map`` takes a MovingAI ``.map`` or a ROS map YAML; ``--hazard`` adds arrival-time rasters
(``caplan.cli._common`` reads them); ``--format`` picks the output (``caplan.io.exports``).
``--mapf-scen FILE --agents K [--at-goal stay|leave]`` plans the first K agents of a MovingAI
MAPF benchmark file (the scenario file is then optional).
"""

from __future__ import annotations

import argparse
from datetime import datetime

from caplan.cli._common import (
    add_hazard_arguments,
    add_limit_arguments,
    add_map_arguments,
    add_mapf_arguments,
    emit_json,
    emit_text,
    input_limits,
    read_scenario_args,
)
from caplan.errors import ScenarioError
from caplan.io.exports import FORMATS

__all__ = ["HELP", "NAME", "register", "run"]

NAME = "plan"
HELP = "plan and simulate a scenario; print the result (JSON, or --format csv|geojson|ros-path)"


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenario", nargs="?", help="scenario JSON file (optional with --mapf-scen)"
    )
    parser.add_argument(
        "--planner", metavar="NAME", help="override scenario.planner.name (see caplan plugins)"
    )
    add_map_arguments(parser)
    add_mapf_arguments(parser)
    add_hazard_arguments(parser)
    add_limit_arguments(parser)
    parser.add_argument(
        "--format",
        choices=tuple(FORMATS),  # the formats caplan.io.exports writes, named there once
        default="json",
        help="output format (default json, the result of SPEC section 6)",
    )
    parser.add_argument(
        "--step-seconds",
        type=float,
        default=None,
        metavar="S",
        help="seconds one time step lasts, for csv/geojson/ros-path times and stamps (default: "
        "--per-step in --hazard-unit when both are known, else 1)",
    )
    parser.add_argument(
        "--start-time",
        default=None,
        metavar="ISO8601",
        help="wall-clock time of step 0 (e.g. 2026-07-01T12:00:00Z): absolute ROS stamps and "
        "ISO times in GeoJSON; default: times count from 0",
    )
    parser.add_argument("-o", "--output", help="also write the output to this file")
    parser.add_argument("--timeout", type=float, default=None, help="planning deadline, seconds")


def _start_time(text: str | None) -> datetime | None:
    if text is None:
        return None
    try:
        return datetime.fromisoformat(text)
    except ValueError:
        raise ScenarioError(
            f"--start-time must be an ISO 8601 time such as 2026-07-01T12:00:00Z, got {text!r}",
            field="start_time",
        ) from None


def run(args: argparse.Namespace) -> int:
    from caplan.core import plan
    from caplan.io.exports import Georef, export_result
    from caplan.scenario import load_scenario

    if args.step_seconds is not None and not 0 < args.step_seconds < float("inf"):
        raise ScenarioError(
            f"--step-seconds must be a number > 0, got {args.step_seconds}", field="step_seconds"
        )
    data, hazards = read_scenario_args(args)
    start = _start_time(args.start_time)
    scenario = load_scenario(data)
    result = plan(scenario, planner=args.planner, timeout=args.timeout, limits=input_limits(args))
    if args.format == "json":
        emit_json(result.model_dump(mode="json"), args.output)
        return 0
    step = args.step_seconds if args.step_seconds is not None else hazards.step_seconds
    text = export_result(
        result,
        args.format,
        georef=Georef.from_grid(scenario.grid),
        step_seconds=1.0 if step is None else step,
        start_time=start,
    )
    emit_text(text, args.output)
    return 0

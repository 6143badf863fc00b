"""``caplan plan SCENARIO.json [--planner NAME] [--map FILE.map] [-o RESULT.json]``."""

from __future__ import annotations

import argparse

from caplan.cli._common import emit_json, read_scenario_file
from caplan.core import PLANNERS, plan

NAME = "plan"
HELP = "plan and simulate a scenario; print the result as JSON"


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="scenario JSON file")
    parser.add_argument("--planner", choices=PLANNERS, help="override scenario.planner.name")
    parser.add_argument("--map", dest="map_path", help="a MovingAI .map file to use as the grid")
    parser.add_argument("-o", "--output", help="also write the result to this file")
    parser.add_argument("--timeout", type=float, default=None, help="planning deadline, seconds")


def run(args: argparse.Namespace) -> int:
    scenario = read_scenario_file(args.scenario, args.map_path)
    result = plan(scenario, planner=args.planner, timeout=args.timeout)
    emit_json(result.model_dump(mode="json"), args.output)
    return 0

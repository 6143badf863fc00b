"""``caplan predict SCENARIO.json --at T``."""

from __future__ import annotations

import argparse

from caplan.cli._common import emit_json, read_scenario_file
from caplan.core import predict
from caplan.grid import walls_rows

NAME = "predict"
HELP = "print the occupancy map at time T ('@' occupied, '.' free)"


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="scenario JSON file")
    parser.add_argument("--at", type=int, required=True, help="the time step to predict")
    parser.add_argument("--map", dest="map_path", help="a MovingAI .map file to use as the grid")
    parser.add_argument("-o", "--output", help="also write the answer to this file")


def run(args: argparse.Namespace) -> int:
    scenario = read_scenario_file(args.scenario, args.map_path)
    occupied = predict(scenario, args.at)
    emit_json({"time": args.at, "occupied": walls_rows(occupied)}, args.output)
    return 0

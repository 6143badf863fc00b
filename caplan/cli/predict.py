"""``caplan predict SCENARIO.json --at T [--map FILE] [--hazard FILE ...]``."""

from __future__ import annotations

import argparse

from caplan.cli._common import (
    add_hazard_arguments,
    add_map_arguments,
    emit_json,
    read_scenario_args,
)
from caplan.core import predict
from caplan.grid import walls_rows

__all__ = ["HELP", "NAME", "register", "run"]

NAME = "predict"
HELP = "print the occupancy map at time T ('@' occupied, '.' free)"


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="scenario JSON file")
    parser.add_argument("--at", type=int, required=True, help="the time step to predict")
    add_map_arguments(parser)
    add_hazard_arguments(parser)
    parser.add_argument("-o", "--output", help="also write the answer to this file")


def run(args: argparse.Namespace) -> int:
    scenario, _ = read_scenario_args(args)
    occupied = predict(scenario, args.at)
    emit_json({"time": args.at, "occupied": walls_rows(occupied)}, args.output)
    return 0

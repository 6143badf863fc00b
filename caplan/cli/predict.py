"""``caplan predict SCENARIO.json --at T [--map FILE] [--hazard FILE ...]``."""

from __future__ import annotations

import argparse

from caplan.cli._common import (
    add_hazard_arguments,
    add_limit_arguments,
    add_map_arguments,
    emit_json,
    input_limits,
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
    add_limit_arguments(parser)
    parser.add_argument(
        "--probability",
        action="store_true",
        help="print P(occupied at T) per cell instead: the fraction of ensemble members "
        "occupying it (rows of numbers)",
    )
    parser.add_argument("-o", "--output", help="also write the answer to this file")


def run(args: argparse.Namespace) -> int:
    scenario, _ = read_scenario_args(args)
    if args.probability:
        chance = predict(scenario, args.at, probability=True, limits=input_limits(args))
        rows = [[round(float(v), 6) for v in row] for row in chance]
        emit_json({"time": args.at, "probability": rows}, args.output)
        return 0
    occupied = predict(scenario, args.at, limits=input_limits(args))
    emit_json({"time": args.at, "occupied": walls_rows(occupied)}, args.output)
    return 0

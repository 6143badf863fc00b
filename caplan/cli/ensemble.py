"""``caplan ensemble SCENARIO.json --members K --seed S -o OUT.json``: draw a K-member scenario."""

from __future__ import annotations

import argparse

from caplan.cli._common import emit_json, read_scenario_file
from caplan.ensemble import sample

__all__ = ["HELP", "NAME", "register", "run"]

NAME = "ensemble"
HELP = (
    "write an explicit K-member scenario drawn from a scenario's ranges (an obstacle's "
    '"uncertain": {"rate": fraction, "appears_at": steps}), seeded and reproducible'
)


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="scenario JSON file with ranges")
    parser.add_argument("--members", type=int, required=True, help="K, the number of members")
    parser.add_argument("--seed", type=int, default=0, help="the random seed (default 0)")
    parser.add_argument("-o", "--output", help="also write the scenario to this file")


def run(args: argparse.Namespace) -> int:
    data = read_scenario_file(args.scenario)
    emit_json(sample(data, members=args.members, seed=args.seed), args.output)
    return 0

"""The two readings of the paper's reduction 1 side by side, on random scenarios.

``python -m benchmarks.policies [--count 300] [--seed 2012]`` plans every scenario with
``exact_time`` (the optimum) and with ``adaptive`` under ``reduction1: "pairs"`` and
``"obstacles"``, and prints a markdown table: how many arrived, arrival / optimum (mean and worst,
over the scenarios both the reading and ``exact_time`` reached), how many plans the verifier
passed, and how often the engine shortened the policy's Ts (``policy_step > step``). The same seed
gives the same scenarios and the same table.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from caplan.core import plan

__all__ = ["Tally", "compare", "main", "random_scenario"]

READINGS = ("pairs", "obstacles")
RATES = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5)
HOODS: tuple[Any, ...] = ("moore", "von_neumann", {"name": "moore", "range": 2})


def random_scenario(rng: np.random.Generator) -> dict[str, Any]:
    """A square room with scattered walls, 2-6 obstacles, start and goal on open ground."""
    size = int(rng.integers(20, 61))
    walls = rng.random((size, size)) < rng.uniform(0.0, 0.2)
    free = np.argwhere(~walls)
    picks = rng.choice(len(free), size=8, replace=False)
    (sy, sx), (gy, gx) = free[picks[0]], free[picks[1]]
    obstacles = []
    for n, k in enumerate(picks[2 : 2 + int(rng.integers(2, 7))]):
        y, x = free[k]
        obstacles.append(
            {
                "id": f"o{n}",
                "cells": [[int(x), int(y)]],
                "rate": float(rng.choice(RATES)),
                "neighborhood": HOODS[int(rng.integers(len(HOODS)))],
                "appears_at": int(rng.choice([0, 0, 0, int(rng.integers(1, 30))])),
            }
        )
    rows = ["".join("@" if w else "." for w in row) for row in walls]
    return {
        "grid": {"walls": rows},
        "start": [int(sx), int(sy)],
        "goal": [int(gx), int(gy)],
        "obstacles": obstacles,
        "limits": {"max_time": 4 * size},
    }


@dataclass
class Tally:
    """What one reading did over all scenarios."""

    reached: int = 0
    verified: int = 0
    ratios: list[float] = field(default_factory=list)
    intervals: int = 0
    shortened: int = 0

    def add(self, result: Any, optimum: int | None) -> None:
        self.reached += result.status == "reached"
        self.verified += bool(result.verified.collision_free)
        if result.status == "reached" and optimum:
            self.ratios.append(result.arrival_time / optimum)
        self.intervals += len(result.intervals)
        self.shortened += sum(iv.policy_step > iv.step for iv in result.intervals)


def compare(count: int, seed: int) -> tuple[int, dict[str, Tally]]:
    """Plan ``count`` random scenarios; the number the optimum reaches, and each reading's tally."""
    rng = np.random.default_rng(seed)
    tallies = {reading: Tally() for reading in READINGS}
    reachable = 0
    for _ in range(count):
        scenario = random_scenario(rng)
        best = plan(scenario, planner="exact_time")
        optimum = best.arrival_time if best.status == "reached" else None
        reachable += optimum is not None
        for reading in READINGS:
            policy = {"name": "paper", "reduction1": reading}
            spec = {**scenario, "planner": {"name": "adaptive", "step_policy": policy}}
            tallies[reading].add(plan(spec), optimum)
    return reachable, tallies


def table(count: int, reachable: int, tallies: dict[str, Tally]) -> str:
    lines = [
        f"{count} random scenarios, {reachable} reachable (exact_time arrives)",
        "",
        "| reduction1 | reached | verified | arrival / optimum: mean | worst "
        "| Ts shortened by the engine |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for reading, t in tallies.items():
        mean = float(np.mean(t.ratios)) if t.ratios else float("nan")
        worst = max(t.ratios, default=float("nan"))
        lines.append(
            f"| {reading} | {t.reached} | {t.verified} | {mean:.3f} | {worst:.3f} "
            f"| {t.shortened} of {t.intervals} intervals |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.policies", description=__doc__)
    parser.add_argument("--count", type=int, default=300, help="random scenarios (default 300)")
    parser.add_argument("--seed", type=int, default=2012, help="random seed (default 2012)")
    args = parser.parse_args(argv)
    if args.count < 1:
        parser.error(f"--count must be at least 1, got {args.count}")
    began = time.perf_counter()
    reachable, tallies = compare(args.count, args.seed)
    print(table(args.count, reachable, tallies))
    print(f"\n({time.perf_counter() - began:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

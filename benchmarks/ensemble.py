"""Margins and ensembles (issue 13): two targets, measured side by side, never asserted.

* ``confidence``: T_q for K members on a large grid, end to end (``caplan.prepare``: validation,
  each member's field, the order statistic) and the order statistic alone. Target: K = 50 on
  1000 x 1000 under 1 s end to end.
* ``max_margin``: the max-margin search (``caplan.margin.max_margin_search``) against
  exact_time's earliest-arrival search, both from t = 0 on the same compiled field of each of
  the paper's four scenarios (examples/paper-*.json). Target: at most 10x.

``python -m benchmarks.ensemble [--smoke] [--repeat N]`` prints the rows as JSON and writes
``benchmarks/results/ensemble.json`` (``--smoke``: small cases, under ``results/smoke/``).
``run(cfg)`` returns the section in the shape ``benchmarks/__main__`` collects.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.harness import REPO, Config, machine_info, median_ms, ratio
from caplan.core import plan, prepare
from caplan.ensemble import confidence_field, sample
from caplan.margin import max_margin_search
from caplan.search import search_cells

__all__ = ["confidence_scenario", "main", "run"]


def confidence_scenario(side: int, members: int, seed: int = 0) -> dict[str, Any]:
    """A side x side open grid, 12 fires with one rate and one start time per member."""
    rng = np.random.default_rng(seed)
    obstacles = []
    for _ in range(12):
        x, y = (int(v) for v in rng.integers(0, side, size=2))
        rates = [round(float(r), 3) for r in rng.uniform(0.2, 1.5, size=members)]
        starts = [int(a) for a in rng.integers(0, 20, size=members)]
        obstacles.append({"cells": [[x, y]], "rate": rates, "appears_at": starts})
    return {
        "grid": {"width": side, "height": side},
        "start": [0, 0],
        "goal": [side - 1, side - 1],
        "ensemble": members,
        "obstacles": obstacles,
        "planner": {"confidence": 0.9},
    }


def sampled_scenario(side: int, members: int, seed: int = 0) -> dict[str, Any]:
    """The same fires with moderate uncertainty, drawn by the sampler: rate +- 30 %,
    appears_at +- 5 steps (what caplan ensemble writes)."""
    rng = np.random.default_rng(seed)
    obstacles = []
    for _ in range(12):
        x, y = (int(v) for v in rng.integers(0, side, size=2))
        rate = round(float(rng.uniform(0.3, 1.2)), 2)
        start = int(rng.integers(5, 20))
        uncertain = {"rate": 0.3, "appears_at": 5}
        obstacles.append(
            {"cells": [[x, y]], "rate": rate, "appears_at": start, "uncertain": uncertain}
        )
    grid = {"width": side, "height": side}
    ranged = {"grid": grid, "start": [0, 0], "goal": [side - 1, side - 1], "obstacles": obstacles}
    return sample(ranged, members=members, seed=seed)


def _partition_ms(fields: Any, q: float, cfg: Config) -> float:
    """The same T_q from a (K, H, W) stack (small grids only: the stack is K fields)."""
    stack = fields.stack()
    return median_ms(lambda: confidence_field(stack, q), cfg.repeat)


def _confidence_rows(cfg: Config) -> list[dict[str, Any]]:
    side, members = (100, 10) if cfg.smoke else (1000, 50)
    rows = []
    for spread, q in (("wide", 0.9), ("wide", 1.0), ("sampled", 0.9), ("sampled", 0.5)):
        make = confidence_scenario if spread == "wide" else sampled_scenario
        sc = make(side, members)
        sc["planner"] = {"confidence": q}
        fields = prepare(sc).member_fields
        began = time.process_time()
        wall = median_ms(lambda s=sc: prepare(s), cfg.repeat)
        cpu = (time.process_time() - began) * 1000.0 / (cfg.repeat + 1)
        rows.append(
            {
                "grid": f"{side}x{side}",
                "spread": spread,  # wide: rates 0.2-1.5, starts 0-19; sampled: +-30 %, +-5
                "members": members,
                "confidence": q,
                "end_to_end_ms": wall,
                "end_to_end_cpu_ms": cpu,  # steadier than wall time on a shared machine
                "order_statistic_ms": median_ms(
                    lambda f=fields, c=q: f.confidence_field(c), cfg.repeat
                ),
                "stacked_partition_ms": _partition_ms(fields, q, cfg) if cfg.smoke else None,
                "target_ms": 1000.0,
            }
        )
    return rows


def _margin_rows(cfg: Config) -> tuple[list[dict[str, Any]], list[str]]:
    rows, problems = [], []
    for path in sorted((REPO / "examples").glob("paper-*.json")):
        scenario = json.loads(path.read_text())
        world = prepare(scenario, planner="exact_time")
        h = world.search_heuristic(world.goal)
        args = (world.known_field, world.moves, h, world.start, world.goal)

        def exact(a: Any = args, t: int = world.max_time) -> Any:
            return search_cells(*a, flowing=True, max_time=t)

        def best(a: Any = args, t: int = world.max_time) -> Any:
            return max_margin_search(*a, max_time=t)

        earliest, widest = exact(), best()
        if earliest.path is not None and widest.path is None:
            problems.append(f"{path.stem}: exact_time finds a path, max_margin none")
        exact_ms = median_ms(exact, cfg.repeat)
        margin_ms = median_ms(best, cfg.repeat)
        plan_exact = median_ms(lambda s=scenario: plan(s, planner="exact_time"), cfg.repeat)
        plan_margin = median_ms(lambda s=scenario: plan(s, planner="max_margin"), cfg.repeat)
        rows.append(
            {
                "scenario": path.stem,
                "exact_time_arrival": None if earliest.path is None else len(earliest.path) - 1,
                "max_margin_arrival": None if widest.path is None else len(widest.path) - 1,
                "margin": widest.margin,
                "searches": widest.searches,
                "exact_time_ms": exact_ms,
                "max_margin_ms": margin_ms,
                "ratio": ratio(margin_ms, exact_ms),
                "plan_exact_time_ms": plan_exact,  # whole plan() calls, replans at events
                "plan_max_margin_ms": plan_margin,
                "plan_ratio": ratio(plan_margin, plan_exact),
                "target_ratio": 10.0,
            }
        )
    return rows, problems


def run(cfg: Config) -> dict[str, Any]:
    margin, problems = _margin_rows(cfg)
    return {"rows": _confidence_rows(cfg) + margin, "problems": problems}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.ensemble", description=__doc__)
    parser.add_argument("--smoke", action="store_true", help="small cases, one run")
    parser.add_argument("--repeat", type=int, default=None, help="runs per timing (default 5)")
    args = parser.parse_args(argv)
    cfg = Config.make(args.smoke, args.repeat)
    section = run(cfg)
    section["machine"] = machine_info()
    out = REPO / "benchmarks" / "results" / ("smoke" if cfg.smoke else "")
    out.mkdir(parents=True, exist_ok=True)
    text = json.dumps(section, indent=2)
    (Path(out) / "ensemble.json").write_text(text + "\n")
    sys.stdout.write(text + "\n")
    return 1 if section["problems"] else 0


if __name__ == "__main__":
    raise SystemExit(main())

# mypy: disable-error-code="import-untyped"
"""Expanding fronts: caplan ``exact_time`` beside w9 ``SpaceTimeAStar`` on the same field.

Open N x N grids with K single-cell obstacles (Moore or von Neumann, rates drawn from a few
values scaled by 1 / sqrt(K) so that a way through exists), start and goal in opposite corners.
The robot has the 8 moves and may cut corners, which is what w9's ``DiagonalMovement.always``
does with a reservation table (it checks no side cells at all); every move and every wait costs
1 there, so its least cost is our earliest arrival. w9 gets the occupancy times as permanent
vertex constraints (``add_vertex_constraint(T(c), c, permanent=True)``); computing T is left
out of its time, building its table is in. ``find_path_with_depth_limit(stay_at_goal=False)``
because caplan's arrival does not promise the goal stays free afterwards.

* end to end: caplan ``plan(scenario)`` (validation, field, search, verification) vs w9 table
  plus search (the table and the search timed apart in each run);
* search only: ``search_cells`` on the compiled world vs w9 ``find_path`` on the built table.
"""

from __future__ import annotations

import math
import statistics
import time
from functools import partial
from typing import Any

import numpy as np

from benchmarks.harness import Config, median_ms, ratio
from caplan.core import plan, prepare
from caplan.search import search_cells

__all__ = ["make_scenario", "run"]

SLOW_MS = 5000.0  # a peer run this slow is timed once, not warmed up and repeated
RATES = (0.25, 0.5, 0.75, 1.0)  # a few rates: obstacles alike share one field sweep


def make_scenario(n: int, k: int, hood: str, seed: int, scale: float) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    obstacles: list[dict[str, Any]] = []
    while len(obstacles) < k:
        x, y = (int(v) for v in rng.integers(0, n, 2))
        if min(math.hypot(x - 2, y - 2), math.hypot(x - n + 3, y - n + 3)) < n / 10:
            continue
        rate = round(float(rng.choice(RATES)) * scale / math.sqrt(k), 3) or 0.001
        obstacles.append(
            {"id": str(len(obstacles)), "cells": [[x, y]], "rate": rate, "neighborhood": hood}
        )
    return {
        "grid": {"width": n, "height": n, "blocked": []},
        "start": [2, 2],
        "goal": [n - 3, n - 3],
        "obstacles": obstacles,
        "robot": {"neighborhood": "moore", "corner_cutting": True},
        "planner": {"name": "exact_time"},
    }


def _reachable(n: int, k: int, hood: str) -> dict[str, Any]:
    for scale in (2.0, 1.0, 0.5, 0.25, 0.125):
        scenario = make_scenario(n, k, hood, 1, scale)
        if plan(scenario).status == "reached":
            return scenario
    return scenario


def _w9(scenario: dict[str, Any], field: np.ndarray, max_time: int, repeat: int) -> dict[str, Any]:
    from w9_pathfinding.diagonal_movement import DiagonalMovement
    from w9_pathfinding.envs import Grid
    from w9_pathfinding.mapf import ReservationTable, SpaceTimeAStar

    n = scenario["grid"]["width"]
    start, goal = tuple(scenario["start"]), tuple(scenario["goal"])
    ys, xs = np.nonzero(field <= max_time)
    times = field[ys, xs].tolist()
    xs_l, ys_l = xs.tolist(), ys.tolist()

    def table() -> tuple[Any, Any]:
        grid = Grid(width=n, height=n, diagonal_movement=DiagonalMovement.always)
        rt = ReservationTable(grid)
        for x, y, t in zip(xs_l, ys_l, times, strict=True):
            rt.add_vertex_constraint(time=t, node=(x, y), permanent=True)
        return grid, rt

    def search(grid: Any, rt: Any) -> Any:
        return SpaceTimeAStar(grid).find_path_with_depth_limit(
            start, goal, search_depth=max_time, stay_at_goal=False, reservation_table=rt
        )

    def once() -> tuple[float, float, Any]:
        began = time.perf_counter()
        grid, rt = table()
        built = time.perf_counter()
        path = search(grid, rt)
        return (built - began) * 1000.0, (time.perf_counter() - built) * 1000.0, path

    # Table and search are timed apart within each run; end to end is their sum. A first run
    # slower than SLOW_MS is the only one (w9 takes minutes on the 1000x1000 cases).
    runs = [once()]
    if sum(runs[0][:2]) <= SLOW_MS:
        runs = [once() for _ in range(repeat)]
    table_ms = statistics.median(r[0] for r in runs)
    search_ms = statistics.median(r[1] for r in runs)
    path = runs[-1][2]
    arrival = len(path) - 1 if path else None
    return {
        "end_to_end_ms": statistics.median(r[0] + r[1] for r in runs),
        "table_ms": table_ms,
        "search_ms": search_ms,
        "arrival": arrival,
        "runs": len(runs),
    }


def run(cfg: Config) -> dict[str, Any]:
    sizes = (40,) if cfg.smoke else (200, 1000)
    counts = (3,) if cfg.smoke else (6, 50, 500)
    rows: list[dict[str, Any]] = []
    problems: list[str] = []
    for n in sizes:
        for k in counts:
            for hood in ("moore", "von_neumann"):
                scenario = _reachable(n, k, hood)
                result = plan(scenario)
                e2e = median_ms(partial(plan, scenario), cfg.repeat)
                world = prepare(scenario)
                h = world.heuristic_to(world.goal)

                def search(w: Any = world, h: Any = h) -> Any:
                    return search_cells(
                        w.known_field,
                        w.moves,
                        h,
                        w.start,
                        w.goal,
                        flowing=True,
                        max_time=w.max_time,
                    )

                search_ms = median_ms(search, cfg.repeat)
                row: dict[str, Any] = {
                    "grid": f"{n}x{n}",
                    "obstacles": k,
                    "neighborhood": hood,
                    "rates": sorted({o["rate"] for o in scenario["obstacles"]}),
                    "status": result.status,
                    "arrival": result.arrival_time,
                    "caplan": {
                        "end_to_end_ms": e2e,
                        "search_ms": search_ms,
                        "planning_ms": result.stats.planning_ms,
                    },
                }
                try:
                    peer = _w9(scenario, world.true_field, world.max_time, cfg.repeat)
                except ImportError:
                    peer = None
                row["w9"] = peer
                if peer is not None:
                    row["ratio_end_to_end"] = ratio(e2e, peer["end_to_end_ms"])
                    row["ratio_search"] = ratio(search_ms, peer["search_ms"])
                    if peer["arrival"] != result.arrival_time:
                        problems.append(
                            f"{n}x{n} K={k} {hood}: w9 arrives at {peer['arrival']},"
                            f" caplan at {result.arrival_time}"
                        )
                rows.append(row)
    return {"rows": rows, "problems": problems}

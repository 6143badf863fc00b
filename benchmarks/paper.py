"""The paper's four simulations (examples/paper-*.json) under each planner.

``planning_ms`` is caplan's own count (stats.planning_ms: step policy and searches, every
replan); ``wall_ms`` is the whole ``plan()`` call (validation, field, simulation, verification).
"""

from __future__ import annotations

import json
from typing import Any

from benchmarks.harness import REPO, Config, median_ms
from caplan.core import plan

__all__ = ["run"]

PLANNERS = ("adaptive", "exact_time", "exact_length")


def _size(grid: dict[str, Any]) -> str:
    if grid.get("walls"):
        return f"{len(grid['walls'][0])}x{len(grid['walls'])}"
    return f"{grid['width']}x{grid['height']}"


def run(cfg: Config) -> dict[str, Any]:
    rows: list[dict[str, Any]] = []
    for path in sorted((REPO / "examples").glob("paper-*.json")):
        scenario = json.loads(path.read_text())
        for planner in PLANNERS:
            result = plan(scenario, planner=planner)
            samples: list[float] = []

            def once(
                s: dict[str, Any] = scenario, p: str = planner, into: list[float] = samples
            ) -> None:
                into.append(plan(s, planner=p).stats.planning_ms)

            wall = median_ms(once, cfg.repeat)
            samples = sorted(samples[1:])  # the first is the warm-up
            rows.append(
                {
                    "scenario": path.stem,
                    "grid": _size(scenario["grid"]),
                    "planner": planner,
                    "status": result.status,
                    "arrival": result.arrival_time,
                    "path_length": round(result.path_length, 3),
                    "replans": result.stats.replans,
                    "expanded": result.stats.expanded,
                    "planning_ms": samples[len(samples) // 2],
                    "wall_ms": wall,
                    "collision_free": result.verified.collision_free,
                }
            )
    return {"rows": rows, "problems": []}

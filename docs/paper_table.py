"""Print the README's table: the paper's four simulations under each planner.

``adaptive`` runs twice, once with each reading of the paper's reduction 1 (``pairs``, the default,
and ``obstacles``), beside the exact optimum ``exact_time`` (and ``exact_length``). Planning time is
the median of 5 runs after a warm-up, in one process. Run from the repo root:
``python docs/paper_table.py``.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import Any

import caplan

ROOT = Path(__file__).resolve().parent.parent
RUNS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("adaptive, pairs", {"name": "adaptive", "step_policy": {"name": "paper"}}),
    (
        "adaptive, obstacles",
        {"name": "adaptive", "step_policy": {"name": "paper", "reduction1": "obstacles"}},
    ),
    ("exact_time", {"name": "exact_time"}),
    ("exact_length", {"name": "exact_length"}),
)


def main() -> None:
    caplan.warm_up()
    print(
        "| scenario | planner | status | arrival | / optimum | length | replans | Ts shortened "
        "| planning ms |"
    )
    print("|---|---|---|---:|---:|---:|---:|---:|---:|")
    for path in sorted((ROOT / "examples").glob("paper-*.json")):
        scenario = json.loads(path.read_text())
        optimum = caplan.plan(scenario, planner="exact_time").arrival_time
        for label, planner in RUNS:
            runs = [caplan.plan({**scenario, "planner": planner}) for _ in range(6)][1:]
            r = runs[-1]
            ms = statistics.median(x.stats.planning_ms for x in runs)
            ratio = f"{r.arrival_time / optimum:.3f}" if r.arrival_time and optimum else "-"
            shortened = sum(
                iv.policy_step is not None and iv.policy_step > iv.step for iv in r.intervals
            )
            print(
                f"| {path.stem} | {label} | {r.status} | {r.arrival_time} | {ratio} | "
                f"{r.path_length:.2f} | {r.stats.replans} | {shortened} | {ms:.1f} |"
            )


if __name__ == "__main__":
    main()

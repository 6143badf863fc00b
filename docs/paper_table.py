"""Print the README's table: the paper's four simulations under each planner.

Planning time is the median of 5 runs after a warm-up, in one process. Run from the repo root:
``python docs/paper_table.py``.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

import caplan

PLANNERS = ("adaptive", "exact_time", "exact_length")
ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    caplan.warm_up()
    print("| scenario | planner | status | arrival | length | replans | planning ms |")
    print("|---|---|---|---:|---:|---:|---:|")
    for path in sorted((ROOT / "examples").glob("paper-*.json")):
        scenario = json.loads(path.read_text())
        for name in PLANNERS:
            runs = [caplan.plan(scenario, planner=name) for _ in range(6)][1:]
            r = runs[-1]
            ms = statistics.median(x.stats.planning_ms for x in runs)
            print(
                f"| {path.stem} | {name} | {r.status} | {r.arrival_time} | "
                f"{r.path_length:.2f} | {r.stats.replans} | {ms:.1f} |"
            )


if __name__ == "__main__":
    main()

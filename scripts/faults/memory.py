"""Peak memory of ``caplan serve`` for the largest requests it accepts (CAPLAN_MAX_CELLS cells).

    python scripts/faults/memory.py             # 2000 x 2000 = 4 000 000 cells, every planner
    python scripts/faults/memory.py --side 1000

One server (one worker, one planning thread); for each request the RSS of the server and its
children is sampled every 50 ms (``/proc``) and the peak over the idle figure is printed, with
the answer's status and size. Loopback only; bounded by the plan deadline (60 s here).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from benchmarks.load import MemorySampler, Server, rss_tree


def serpentine(n: int) -> list[str]:
    rows = []
    for y in range(n):
        gap = n - 1 if (y // 2) % 2 == 0 else 0
        rows.append("." * n if y % 2 == 0 else "@" * gap + "." + "@" * (n - gap - 1))
    return rows


def requests(side: int) -> dict[str, dict[str, Any]]:
    open_grid = {
        "grid": {"width": side, "height": side},
        "start": [0, 0],
        "goal": [side - 1, side - 1],
        "obstacles": [{"cells": [[side // 2, side // 2]], "rate": 0.25}],
    }
    return {
        "open, adaptive": {**open_grid, "planner": {"name": "adaptive"}},
        "open, exact_time": {**open_grid, "planner": {"name": "exact_time"}},
        "open, exact_length": {**open_grid, "planner": {"name": "exact_length"}},
        "maze walls, exact_time": {
            "grid": {"walls": serpentine(side)},
            "start": [0, 0],
            "goal": [0, side // 5],
            "obstacles": [{"cells": [[side // 2, side - 2]], "rate": 0.01, "through_walls": False}],
            "planner": {"name": "exact_time"},
            "limits": {"max_time": 1_000_000},
        },
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--side", type=int, default=2000)
    args = parser.parse_args(argv)
    cells = args.side * args.side
    env = {
        "CAPLAN_MAX_CELLS": str(cells),
        "CAPLAN_PLAN_TIMEOUT_S": "60",
        "CAPLAN_PLAN_CONCURRENCY": "1",
    }
    rows = []
    with Server(workers=1, env=env) as server:
        for name, scenario in requests(args.side).items():
            body = json.dumps(scenario).encode()
            idle = rss_tree(server.pid)
            began = time.monotonic()
            with MemorySampler(server.pid, every_s=0.05) as sampler:
                response = httpx.post(
                    f"{server.url}/v1/plan",
                    content=body,
                    timeout=120,
                    headers={"content-type": "application/json"},
                )
            seconds = time.monotonic() - began
            answer = response.json()
            status = answer.get("status") or answer.get("error", {}).get("code")
            rows.append(
                {
                    "request": name,
                    "cells": cells,
                    "body_mb": round(len(body) / 1e6, 2),
                    "http": response.status_code,
                    "status": status,
                    "answer_mb": round(len(response.content) / 1e6, 2),
                    "seconds": round(seconds, 2),
                    "idle_rss_mb": round(idle / 2**20),
                    "peak_rss_mb": round(sampler.peak / 2**20),
                    "extra_mb": round((sampler.peak - idle) / 2**20),
                }
            )
            print(json.dumps(rows[-1]), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""A 4096 x 4096 map (16 M cells) through each planner: time and peak memory (issue 16, target 7).

``python -m benchmarks.big [--side 4096] [--planners adaptive,exact_time,...]``

Each planner runs in a fresh process (so peak memory is its own): the scenario is written once
as a JSON file (rows of ``walls`` text, six spreading obstacles, start and goal in opposite
corners) and the child reads it, validates it, builds the field, plans and serialises the
result, with the cell limit raised. The child reports the wall time and the process's peak
resident memory after each stage, which says where the memory goes.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.harness import REPO, write_json

__all__ = ["CHILD", "PLANNERS", "main", "run_planner", "run_service", "scenario"]

PLANNERS = ("adaptive", "exact_time", "exact_length", "max_margin")

CHILD = r"""
import json, resource, sys, time
def peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
stages = {}
began = time.perf_counter()
def mark(name):
    stages[name] = {"s": round(time.perf_counter() - began, 3), "peak_mb": round(peak_mb(), 1)}
import caplan
from caplan.core import prepare
from caplan.engine import run
from caplan.limits import InputLimits
mark("imported")
with open(sys.argv[1], "rb") as f:
    data = json.load(f)
mark("json read")
side = len(data["grid"]["walls"])
world = prepare(data, planner=sys.argv[2], limits=InputLimits(max_cells=side * side))
mark("validated, field built")
result = run(world)
mark("planned")
body = result.model_dump_json()
mark("serialised")
print(json.dumps({"stages": stages, "status": result.status, "arrival": result.arrival_time,
                  "bytes": len(body)}))
"""


def scenario(side: int, seed: int = 16) -> dict[str, Any]:
    """An open map with 2 % of its cells in wall blocks, six fronts, corner to corner."""
    rng = np.random.default_rng(seed)
    walls = np.zeros((side, side), dtype=np.bool_)
    block = max(2, side // 128)
    for _ in range(int(0.02 * side * side / block**2)):
        x, y = rng.integers(0, side - block, size=2)
        walls[y : y + block, x : x + block] = True
    margin = side // 16
    walls[: margin + 1, : margin + 1] = False
    walls[-margin - 1 :, -margin - 1 :] = False
    obstacles = []
    for i, (fx, fy) in enumerate(((0.3, 0.6), (0.5, 0.5), (0.7, 0.3), (0.2, 0.2), (0.8, 0.8))):
        x, y = int(fx * side), int(fy * side)
        walls[y, x] = False
        rate = [0.05, 0.1, 0.2, 0.25, 0.5][i]
        obstacles.append({"id": f"F{i}", "cells": [[x, y]], "rate": rate})
    rows = ["".join("@" if w else "." for w in row) for row in walls]
    return {
        "name": f"big {side}x{side}",
        "grid": {"walls": rows},
        "start": [1, side - 2],
        "goal": [side - 2, 1],
        "obstacles": obstacles,
    }


def run_planner(path: Path, planner: str) -> dict[str, Any]:
    """One child process: its stage report, with its peak resident memory as the OS counts it."""
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(path), planner],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    if out.returncode != 0:
        return {"planner": planner, "error": out.stderr.strip().splitlines()[-1:]}
    report: dict[str, Any] = json.loads(out.stdout.strip().splitlines()[-1])
    report["planner"] = planner
    return report


def run_service(path: Path, planner: str) -> dict[str, Any]:
    """The same scenario as one ``POST /v1/plan`` to ``caplan serve`` with raised limits."""
    import time

    import httpx

    from benchmarks.load import MemorySampler, Server

    body = path.read_bytes()
    data = json.loads(body)
    data["planner"] = {"name": planner}
    body = json.dumps(data).encode()
    cells = len(data["grid"]["walls"]) ** 2
    env = {
        "CAPLAN_MAX_CELLS": str(cells),
        "CAPLAN_MAX_BODY_BYTES": str(2 * len(body)),
        "CAPLAN_PLAN_TIMEOUT_S": "3600",
    }
    with Server(workers=1, env=env) as server, MemorySampler(server.pid) as memory:
        began = time.perf_counter()
        response = httpx.post(
            f"{server.url}/v1/plan",
            content=body,
            headers={"content-type": "application/json"},
            timeout=3600,
        )
        wall = time.perf_counter() - began
    answer = response.json() if response.status_code == 200 else {}
    return {
        "planner": planner,
        "via": "service",
        "http_status": response.status_code,
        "status": answer.get("status"),
        "arrival": answer.get("arrival_time"),
        "wall_s": round(wall, 2),
        "server_peak_mb": round(memory.peak / 2**20, 1),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.big", description=__doc__)
    parser.add_argument("--side", type=int, default=4096)
    parser.add_argument("--planners", default=",".join(PLANNERS))
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument(
        "--service", action="store_true", help="through caplan serve (one request) instead"
    )
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big.json"
        path.write_text(json.dumps(scenario(args.side)))
        size_mb = path.stat().st_size / 2**20
        for planner in args.planners.split(","):
            run_one = run_service if args.service else run_planner
            row = run_one(path, planner.strip())
            print(json.dumps(row), flush=True)
            rows.append(row)
    report = {"side": args.side, "scenario_mb": round(size_mb, 1), "rows": rows}
    if args.json:
        write_json(args.json, report, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

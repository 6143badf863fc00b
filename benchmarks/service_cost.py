"""What one ``POST /v1/plan`` costs the server, split (issue 16, target 3).

``python -m benchmarks.service_cost [--requests 40]``

In this process, CPU time (``time.process_time``, so other load on the machine does not count)
of each step the plan route's thread does, per scenario, median of ``--requests`` runs:
parse (``json.loads`` with the depth guard), validate (``load_scenario``), plan (``plan()``:
the field, the search, the simulation) and serialise (the JSON answer's bytes). Then one
``caplan serve --workers 1`` answers the same requests one at a time from one client; its CPU
per request (from /proc) minus those four steps is the HTTP and event-loop share.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx

from benchmarks.harness import write_json
from benchmarks.load import Server, cpu_tree, paper_scenarios

__all__ = ["DEFAULT_DEPTH", "in_process", "main", "over_http"]

DEFAULT_DEPTH = 32


def _cpu_ms(fn: Callable[[], object], repeat: int) -> float:
    fn()
    runs = []
    for _ in range(repeat):
        began = time.process_time()
        fn()
        runs.append((time.process_time() - began) * 1000.0)
    return statistics.median(runs)


def in_process(body: bytes, repeat: int) -> dict[str, float]:
    """CPU ms of each step of the plan route's work for one request body."""
    from api import formats
    from api.body import parse_json
    from caplan.core import plan
    from caplan.registry import default_registry
    from caplan.scenario import load_scenario

    registry = default_registry()
    data = parse_json(body, DEFAULT_DEPTH)
    scenario = load_scenario(data)
    result = plan(scenario, registry=registry)
    return {
        "parse_ms": _cpu_ms(lambda: parse_json(body, DEFAULT_DEPTH), repeat),
        "validate_ms": _cpu_ms(lambda: load_scenario(data), repeat),
        "plan_ms": _cpu_ms(lambda: plan(scenario, registry=registry), repeat),
        "serialise_ms": _cpu_ms(lambda: formats.render(result, "json", scenario.grid), repeat),
    }


def over_http(bodies: dict[str, bytes], repeat: int) -> dict[str, float]:
    """Server CPU ms per request, one client, one request at a time, per scenario."""
    out = {}
    with Server(workers=1) as server, httpx.Client(base_url=server.url, timeout=60) as http:
        headers = {"content-type": "application/json"}
        for name, body in bodies.items():
            http.post("/v1/plan", content=body, headers=headers).raise_for_status()
            before = cpu_tree(server.pid)
            for _ in range(repeat):
                http.post("/v1/plan", content=body, headers=headers).raise_for_status()
            out[name] = 1000 * (cpu_tree(server.pid) - before) / repeat
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.service_cost", description=__doc__)
    parser.add_argument("--requests", type=int, default=40)
    parser.add_argument(
        "--scenarios", default="[pq]*.json", help="glob under examples/ (paper-*, quickstart)"
    )
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    bodies = paper_scenarios(args.scenarios)
    server = over_http(bodies, args.requests)
    rows: list[dict[str, Any]] = []
    for name, body in bodies.items():
        steps = in_process(body, args.requests)
        inside = sum(steps.values())
        row = {"scenario": name, **{k: round(v, 3) for k, v in steps.items()}}
        row["server_cpu_ms"] = round(server[name], 3)
        row["http_ms"] = round(server[name] - inside, 3)
        row["over_plan_ms"] = round(server[name] - steps["plan_ms"], 3)
        rows.append(row)
        print(json.dumps(row), flush=True)
    if args.json:
        write_json(args.json, {"requests": args.requests, "rows": rows}, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

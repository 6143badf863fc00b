"""The keep-alive race behind the load test's rare ``ReadError`` (issue 16, target 5).

uvicorn closes a keep-alive connection that has been idle ``timeout_keep_alive`` seconds (5 by
default); httpx keeps an idle connection in its pool for ``keepalive_expiry`` seconds (also 5 by
default) and reuses it. A request sent on a connection the server is closing at that moment
fails with ``ReadError`` / ``RemoteProtocolError`` (the server's FIN or RST comes instead of an
answer). This script provokes exactly that moment on purpose: each of ``--connections`` clients
sends a request, waits close to the server's keep-alive timeout, and sends again on the same
connection, many times; it counts the failures:

    python -m benchmarks.keepalive --url http://127.0.0.1:8000 --server-keepalive 5 \
        --client-expiry 30         # the race: failures
    python -m benchmarks.keepalive ... --client-expiry 4    # pool expires first: none

A client whose pool expiry is shorter than the server's keep-alive never reuses a connection the
server may be closing; that is what ``benchmarks.load`` now does (``CLIENT_KEEPALIVE_S``).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import random
import time
from collections import Counter
from pathlib import Path
from typing import Any

import httpx

from benchmarks.harness import write_json

__all__ = ["main", "race"]


async def _one_client(
    url: str, rounds: int, idle_s: float, jitter_s: float, expiry_s: float, seed: int
) -> Counter[str]:
    outcomes: Counter[str] = Counter()
    rng = random.Random(seed)
    limits = httpx.Limits(max_connections=1, max_keepalive_connections=1, keepalive_expiry=expiry_s)
    async with httpx.AsyncClient(base_url=url, limits=limits, timeout=10.0) as http:
        for _ in range(rounds):
            try:
                response = await http.get("/healthz")
                outcomes[
                    "ok" if response.status_code == 200 else f"HTTP {response.status_code}"
                ] += 1
            except httpx.HTTPError as exc:
                outcomes[type(exc).__name__] += 1
            await asyncio.sleep(idle_s + rng.uniform(-jitter_s, jitter_s))
    return outcomes


async def _race(
    url: str, connections: int, rounds: int, idle_s: float, jitter_s: float, expiry_s: float
) -> Counter[str]:
    parts = await asyncio.gather(
        *(_one_client(url, rounds, idle_s, jitter_s, expiry_s, seed) for seed in range(connections))
    )
    total: Counter[str] = Counter()
    for part in parts:
        total.update(part)
    return total


def race(
    url: str,
    *,
    connections: int,
    rounds: int,
    idle_s: float,
    jitter_s: float,
    client_expiry_s: float,
) -> dict[str, Any]:
    """Requests separated by ``idle_s`` +- ``jitter_s`` of idleness, outcome counts."""
    began = time.monotonic()
    outcomes = asyncio.run(_race(url, connections, rounds, idle_s, jitter_s, client_expiry_s))
    return {
        "url": url,
        "connections": connections,
        "rounds": rounds,
        "idle_s": idle_s,
        "jitter_s": jitter_s,
        "client_keepalive_expiry_s": client_expiry_s,
        "outcomes": dict(outcomes),
        "failed": sum(n for k, n in outcomes.items() if k != "ok"),
        "seconds": round(time.monotonic() - began, 1),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.keepalive", description=__doc__)
    parser.add_argument("--url", required=True, help="a running caplan service (loopback)")
    parser.add_argument("--server-keepalive", type=float, default=5.0, help="its keep-alive, s")
    parser.add_argument("--client-expiry", type=float, default=5.0, help="httpx pool expiry, s")
    parser.add_argument("--connections", type=int, default=32)
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--jitter", type=float, default=0.02, help="+- seconds around it")
    parser.add_argument("--json", default=None, help="also write the report here")
    args = parser.parse_args(argv)
    report = race(
        args.url,
        connections=args.connections,
        rounds=args.rounds,
        idle_s=args.server_keepalive,
        jitter_s=args.jitter,
        client_expiry_s=args.client_expiry,
    )
    report["server_keepalive_s"] = args.server_keepalive
    print(json.dumps(report, indent=2))
    if args.json:
        write_json(Path(args.json), report, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

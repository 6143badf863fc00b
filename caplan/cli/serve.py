"""``caplan serve [--host 127.0.0.1] [--port 8000] [--workers N]``: the HTTP service (uvicorn).

Defaults come from ``CAPLAN_HOST``, ``CAPLAN_PORT`` and ``CAPLAN_WORKERS``; every other setting
(limits, deadline, plugins) is read from the environment by each worker (README, HTTP service).
"""

from __future__ import annotations

import argparse
import os

NAME = "serve"
HELP = "run the HTTP planning service (POST /v1/plan, /v1/plan/stream, /v1/predict, ...)"

APP_FACTORY = "caplan.api.app:create_app"


def _env_int(key: str, default: int) -> int:
    raw = os.environ.get(key, "").strip()
    return int(raw) if raw.isdigit() else default


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--host",
        default=os.environ.get("CAPLAN_HOST", "127.0.0.1"),
        help="address to listen on (default 127.0.0.1; CAPLAN_HOST)",
    )
    parser.add_argument(
        "--port",
        type=int,
        default=_env_int("CAPLAN_PORT", 8000),
        help="TCP port (default 8000; CAPLAN_PORT)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=_env_int("CAPLAN_WORKERS", 1),
        help="worker processes (default 1; CAPLAN_WORKERS)",
    )
    parser.add_argument(
        "--log-level",
        default="info",
        choices=["critical", "error", "warning", "info", "debug"],
        help="uvicorn log level (default info)",
    )


def run(args: argparse.Namespace) -> int:
    import uvicorn

    from caplan.errors import ScenarioError

    if args.workers < 1:
        raise ScenarioError(f"--workers must be >= 1, got {args.workers}", field="workers")
    if not 0 <= args.port <= 65535:
        raise ScenarioError(f"--port must be 0..65535, got {args.port}", field="port")
    # The import string with factory=True lets uvicorn build the app in each worker process.
    uvicorn.run(
        APP_FACTORY,
        factory=True,
        host=args.host,
        port=args.port,
        workers=args.workers,
        log_level=args.log_level,
        access_log=False,
        timeout_graceful_shutdown=10,
    )
    return 0

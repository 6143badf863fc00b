"""``caplan serve [--host 127.0.0.1] [--port 8000] [--workers N]``: the HTTP service (uvicorn).

Defaults come from ``CAPLAN_HOST``, ``CAPLAN_PORT`` and ``CAPLAN_WORKERS`` (and the idle
keep-alive from ``CAPLAN_KEEP_ALIVE_S``); every other setting
(limits, deadline, plugins) is read from the environment by each worker (README, HTTP service).
"""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["APP_FACTORY", "HELP", "NAME", "register", "run"]

NAME = "serve"
HELP = "run the HTTP planning service (POST /v1/plan, /v1/plan/stream, /v1/predict, ...)"

APP_FACTORY = "caplan.api.app:create_app"


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--host", help="address to listen on (default 127.0.0.1; CAPLAN_HOST)")
    parser.add_argument("--port", type=int, help="TCP port (default 8000; CAPLAN_PORT)")
    parser.add_argument("--workers", type=int, help="worker processes (default 1; CAPLAN_WORKERS)")
    parser.add_argument(
        "--log-level",
        default="info",
        choices=["critical", "error", "warning", "info", "debug"],
        help="uvicorn log level (default info)",
    )


def _settings() -> Any:  # caplan.api.settings.Settings (mypy sees api/ as its own package)
    """The service settings, with a bad CAPLAN_* variable reported by name (not a traceback)."""
    import importlib

    from pydantic import ValidationError

    from caplan.errors import ScenarioError

    try:
        return importlib.import_module("caplan.api.settings").Settings()
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        name = "CAPLAN_" + str(err["loc"][0]).upper() if err["loc"] else "CAPLAN_*"
        raise ScenarioError(
            f"{err['msg']} (got {err.get('input')!r})", field=name, code="INVALID_SETTING"
        ) from None


def run(args: argparse.Namespace) -> int:
    import uvicorn

    from caplan.errors import ScenarioError

    settings = _settings()  # every worker reads them again; this checks them once, up front
    host = args.host if args.host is not None else settings.host
    port = args.port if args.port is not None else settings.port
    workers = args.workers if args.workers is not None else settings.workers
    if workers < 1:
        raise ScenarioError(f"--workers must be >= 1, got {workers}", field="workers")
    if not 0 <= port <= 65535:
        raise ScenarioError(f"--port must be 0..65535, got {port}", field="port")
    # The import string with factory=True lets uvicorn build the app in each worker process.
    uvicorn.run(
        APP_FACTORY,
        factory=True,
        host=host,
        port=port,
        workers=workers,
        log_level=args.log_level,
        access_log=False,
        timeout_graceful_shutdown=10,
        # Above every common client pool expiry (httpx 5 s, browsers up to 60 s): at uvicorn's
        # default (5 s) an idle connection closed as a client reuses it loses that request.
        timeout_keep_alive=settings.keep_alive_s,
    )
    return 0

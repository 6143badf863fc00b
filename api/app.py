"""The app factory. ``create_app()`` reads the settings from the environment; tests pass their own.

uvicorn with several workers imports ``caplan.api.app:create_app`` with ``factory=True``.
"""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

import anyio
from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware

from caplan import __version__
from caplan.core import warm_up
from caplan.registry import discover

from .errors import install_error_handlers
from .openapi import install_openapi
from .routes import ROUTERS
from .routes.playground import install_playground
from .service import PlanningPool, Service
from .settings import Settings, get_settings

__all__ = ["create_app"]

_log = logging.getLogger("caplan.api")

_DESCRIPTION = """\
Safe, short robot paths on grids where obstacles spread over time (SPEC section 8).

Errors always have the body `{"error": {"code", "message", "field"}}`: 422 for an invalid
scenario (codes INVALID_SCENARIO, START_OCCUPIED, GOAL_OCCUPIED, OUTSIDE_GRID, UNKNOWN_PLUGIN,
PLUGIN_BROKEN, MALFORMED_JSON), 413 TOO_LARGE for anything over a limit, 503 TIMEOUT when a
plan runs past the deadline. "No path" is a 200 result with `status: no_path`.
"""


def create_app(settings: Settings | None = None) -> FastAPI:
    """A new app; its lifespan discovers the plugins once and warms the kernels."""
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        registry = discover(settings.registry_options(), lazy=False)  # all listed: import now
        warm_s = 0.0
        if settings.warm_up:
            warm_s = await anyio.to_thread.run_sync(warm_up, registry)
            _log.info("kernels warm in %.2f s", warm_s)
        pool = PlanningPool(settings.plan_concurrency, settings.plan_timeout_s)
        app.state.service = Service(settings, registry, pool, warm_s)
        try:
            yield
        finally:
            pool.shutdown()

    app = FastAPI(
        title="caplan",
        version=__version__,
        description=_DESCRIPTION,
        lifespan=lifespan,
        docs_url="/docs",
        openapi_url="/openapi.json",
        redoc_url=None,
    )
    install_error_handlers(app)
    origins = settings.cors_origin_list()
    if origins:  # CORS is off unless an operator names the origins
        app.add_middleware(
            CORSMiddleware,
            allow_origins=origins,
            allow_methods=["GET", "POST"],
            allow_headers=["Content-Type", "Accept"],
        )
    for router in ROUTERS:
        app.include_router(router)
    install_playground(app)  # GET / and /static: the page, with its own CSP
    install_openapi(app, _DESCRIPTION)
    return app

"""Helpers for the service tests (imported by name: pytest puts this folder on sys.path)."""

from __future__ import annotations

import json
from collections.abc import AsyncIterator, Callable
from contextlib import AbstractAsyncContextManager, asynccontextmanager
from pathlib import Path
from typing import Any

import httpx
from caplan.api.app import create_app
from caplan.api.settings import Settings

EXAMPLES_DIR = Path(__file__).resolve().parents[2] / "examples"

ClientFactory = Callable[..., AbstractAsyncContextManager[httpx.AsyncClient]]


def example(name: str) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((EXAMPLES_DIR / f"{name}.json").read_text("utf-8"))
    return data


@asynccontextmanager
async def app_client(**overrides: Any) -> AsyncIterator[httpx.AsyncClient]:
    """A client talking to a fresh app; ``overrides`` are Settings fields."""
    settings = Settings(**{"warm_up": False, **overrides})
    app = create_app(settings)
    # httpx's ASGI transport does not run the lifespan; run it here as uvicorn would.
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://caplan.test") as c:
            yield c

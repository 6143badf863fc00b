"""The playground: ``GET /`` is its page, ``/static/...`` its scripts and styles.

Files come from the package folder ``caplan.api.static`` (shipped in the wheel and the image).
Every answer here carries a Content-Security-Policy of ``default-src 'self'``: the page runs
only its own scripts and styles and talks only to this service. The policy is not put on the
JSON endpoints or ``/docs`` (whose Swagger UI needs scripts from elsewhere).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from fastapi import APIRouter, FastAPI
from fastapi.responses import FileResponse
from starlette.responses import Response
from starlette.staticfiles import StaticFiles
from starlette.types import Scope

__all__ = ["PAGE_HEADERS", "STATIC_DIR", "install_playground", "page", "router"]

STATIC_DIR = Path(str(resources.files("caplan.api") / "static"))

PAGE_HEADERS = {
    "Content-Security-Policy": (
        "default-src 'self'; img-src 'self' blob: data:; object-src 'none'; "
        "base-uri 'none'; frame-ancestors 'none'; form-action 'none'"
    ),
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
}

router = APIRouter(tags=["playground"])


class _PageFiles(StaticFiles):
    """Static files with the page's security headers."""

    async def get_response(self, path: str, scope: Scope) -> Response:
        response = await super().get_response(path, scope)
        response.headers.update(PAGE_HEADERS)
        return response


@router.get("/", include_in_schema=False)
async def page() -> FileResponse:
    return FileResponse(STATIC_DIR / "index.html", media_type="text/html", headers=PAGE_HEADERS)


def install_playground(app: FastAPI) -> None:
    """Serve the page at ``/`` and its files under ``/static`` (nothing else is caught)."""
    app.include_router(router)
    app.mount("/static", _PageFiles(directory=STATIC_DIR), name="static")

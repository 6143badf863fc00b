"""The caplan HTTP service (installed as ``caplan.api``): ``create_app`` builds the FastAPI app.

Run it with ``caplan serve``; the endpoints are listed in SPEC section 8 and the README.
"""

from __future__ import annotations

__all__ = ["create_app"]


def __getattr__(name: str) -> object:
    # Lazy, so that ``import caplan.api.settings`` does not pull in FastAPI.
    if name == "create_app":
        from .app import create_app

        return create_app
    raise AttributeError(name)

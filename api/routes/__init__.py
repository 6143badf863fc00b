"""The service's routers, one module per resource; ``create_app`` includes each of ``ROUTERS``.

To add a resource, write a module with a ``router`` and append it here.
"""

from __future__ import annotations

from fastapi import APIRouter

from . import field, health, limits, plan, plugins, predict, render, scenarios

__all__ = ["ROUTERS"]

ROUTERS: list[APIRouter] = [
    plan.router,
    predict.router,
    plugins.router,
    health.router,
    render.router,
    field.router,
    scenarios.router,
    limits.router,
]

"""``GET /v1/plugins``: every plugin found at start, broken and disabled ones with their error."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from ..deps import ServiceDep
from ..models import PluginRow

__all__ = ["list_plugins", "router"]

router = APIRouter(prefix="/v1", tags=["plugins"])


@router.get("/plugins", response_model=list[PluginRow], summary="List the plugins")
async def list_plugins(service: ServiceDep) -> list[dict[str, Any]]:
    """The same rows as ``caplan plugins --json``: group, name, parameters, source, status."""
    return service.registry.describe()

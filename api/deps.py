"""FastAPI dependencies shared by the routes."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from .service import Service

__all__ = ["ServiceDep", "get_service"]


def get_service(request: Request) -> Service:
    """The service state the lifespan stored on the app."""
    service: Service = request.app.state.service
    return service


ServiceDep = Annotated[Service, Depends(get_service)]

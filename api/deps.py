"""FastAPI dependencies shared by the routes."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from .service import Service

__all__ = ["ServiceDep", "get_service"]


async def get_service(request: Request) -> Service:
    """The service state the lifespan stored on the app.

    ``async`` on purpose: FastAPI runs a plain ``def`` dependency in a thread pool, a thread
    hop per request that showed up as a top cost of the event loop under load.
    """
    service: Service = request.app.state.service
    return service


ServiceDep = Annotated[Service, Depends(get_service)]

"""``GET /healthz``: cheap, never touches the planning threads (liveness and readiness)."""

from __future__ import annotations

import os
import time
from collections import Counter

from fastapi import APIRouter

from caplan import __version__

from ..deps import ServiceDep
from ..models import Health

__all__ = ["healthz", "router"]

router = APIRouter(tags=["health"])


@router.get("/healthz", response_model=Health, summary="Liveness and readiness")
async def healthz(service: ServiceDep) -> Health:
    """200 once the plugins are loaded and the kernels are warm; answers while plans run."""
    counts = Counter(p.status for p in service.registry.plugins)
    return Health(
        status="ok",
        version=__version__,
        plugins=dict(sorted(counts.items())),
        warm_up_s=round(service.warm_up_s, 3),
        uptime_s=round(time.time() - service.started, 3),
        pid=os.getpid(),
    )

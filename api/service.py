"""What every request shares: settings, the plugin registry, and the planning thread pool.

Planning is CPU work in numba kernels that release the GIL, so it runs in a pool of
``CAPLAN_PLAN_CONCURRENCY`` threads and the event loop keeps answering (``/healthz`` included).
The deadline of a request starts when its body has arrived, so time spent waiting for a free
planner counts against it: an overloaded service answers TIMEOUT instead of queueing forever.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import TypeVar

from caplan.errors import PlanningTimeout
from caplan.registry import Registry

from .settings import Settings

__all__ = ["PlanningPool", "Service"]

T = TypeVar("T")

# How long after its deadline the service stops waiting for a job that is still queued or
# running; the search itself stops at the deadline, so this is only a safety margin. It was
# 0.25 s: with a 4 MB plan holding the GIL now and then, TIMEOUT once came 1 s late in CI.
_GRACE_S = 0.1


class PlanningPool:
    """Planning threads with per-request deadlines.

    ``threads`` plans are admitted at once. A request that times out gives its slot back at
    once, even though its thread only stops at the search's next deadline check; spare threads
    (as many again) let the next request start meanwhile instead of queueing behind it.
    """

    def __init__(self, threads: int, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self._slots = asyncio.Semaphore(threads)
        self._executor = ThreadPoolExecutor(
            max_workers=2 * threads, thread_name_prefix="caplan-plan"
        )

    def deadline(self) -> float:
        """A new request's deadline on the ``time.monotonic`` clock."""
        return time.monotonic() + self.timeout_s

    async def run(self, job: Callable[[float], T], deadline: float) -> T:
        """``job(deadline)`` in a planning thread; ``PlanningTimeout`` once the deadline passes.

        Waiting for a free slot counts against the deadline; a job whose request has timed out
        or whose client has gone away before it started never starts.
        """

        def guarded() -> T:
            if time.monotonic() >= deadline:
                raise PlanningTimeout(
                    "the service was busy: the request waited for a free planner past its deadline"
                )
            return job(deadline)

        await self._admit(deadline)
        try:
            future = asyncio.get_running_loop().run_in_executor(self._executor, guarded)
            wait = max(0.0, deadline - time.monotonic()) + _GRACE_S
            try:
                # asyncio.wait leaves the job running on a timeout (it stops at its deadline
                # check) and needs no shield around it.
                done, _ = await asyncio.wait((future,), timeout=wait)
            except asyncio.CancelledError:
                future.cancel()
                raise
            if not done:
                future.cancel()
                raise PlanningTimeout()
            return future.result()
        finally:
            self._slots.release()

    async def _admit(self, deadline: float) -> None:
        """Take a planning slot, waiting at most until ``deadline``."""
        if not self._slots.locked():
            await self._slots.acquire()  # free: returns at once, without a task and a timer
            return
        try:
            await asyncio.wait_for(self._slots.acquire(), max(0.0, deadline - time.monotonic()))
        except TimeoutError:
            raise PlanningTimeout(
                "the service was busy: the request waited for a free planner past its deadline"
            ) from None

    def shutdown(self) -> None:
        self._executor.shutdown(wait=False, cancel_futures=True)


@dataclass
class Service:
    """Stored on ``app.state.service`` by the lifespan."""

    settings: Settings
    registry: Registry
    pool: PlanningPool
    warm_up_s: float = 0.0
    started: float = field(default_factory=time.time)

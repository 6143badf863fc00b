"""How many random cases a hypothesis test runs, with the settings every such test here shares.

No deadline (the first case compiles kernels) and no health check for slow or filtered data:
the strategies build whole scenarios on purpose.
"""

from __future__ import annotations

from hypothesis import HealthCheck, settings

__all__ = ["cases"]


def cases(n: int) -> settings:
    return settings(
        max_examples=n,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )

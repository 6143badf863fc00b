"""Compile hot loops with numba when it is there (``CAPLAN_NO_JIT=1`` runs them as Python)."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar, cast

__all__ = ["JIT_ENABLED", "njit"]

F = TypeVar("F", bound=Callable[..., Any])

JIT_ENABLED = os.environ.get("CAPLAN_NO_JIT", "").strip() not in {"1", "true", "yes"}

if JIT_ENABLED:
    try:
        import numba
    except ImportError:  # pragma: no cover - numba is a dependency; this keeps source trees usable
        JIT_ENABLED = False

if JIT_ENABLED:

    def njit(func: F) -> F:
        # cache=True keeps compiled code on disk (NUMBA_CACHE_DIR where the package is read-only);
        # nogil=True lets the service plan in threads while the event loop keeps answering.
        return cast(F, numba.njit(cache=True, nogil=True)(func))

else:

    def njit(func: F) -> F:
        return func

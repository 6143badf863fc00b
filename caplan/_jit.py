"""Compile hot loops with numba when it is there (``CAPLAN_NO_JIT=1`` runs them as Python).

Compiled code is cached on disk, so only the first run on a machine pays for compilation
(tens of seconds; later processes load it in about a second). numba keeps the cache beside the
package, or in the user's cache directory when the package is read-only, or wherever
``NUMBA_CACHE_DIR`` says: in a read-only container point that at a writable directory (a
volume, to keep it across runs). Where no directory is writable at all, caplan compiles in
memory in each process instead of failing (``CACHE_ENABLED`` is then False).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar, cast

__all__ = ["CACHE_ENABLED", "JIT_ENABLED", "njit"]

F = TypeVar("F", bound=Callable[..., Any])

JIT_ENABLED = os.environ.get("CAPLAN_NO_JIT", "").strip() not in {"1", "true", "yes"}
CACHE_ENABLED = JIT_ENABLED

if JIT_ENABLED:
    try:
        import numba
    except ImportError:  # pragma: no cover - numba is a dependency; this keeps source trees usable
        JIT_ENABLED = False

if JIT_ENABLED:

    def njit(func: F) -> F:
        # nogil=True lets the service plan in threads while the event loop keeps answering.
        global CACHE_ENABLED
        if CACHE_ENABLED:
            try:
                return cast(F, numba.njit(cache=True, nogil=True)(func))
            except RuntimeError:  # numba found no writable cache directory
                CACHE_ENABLED = False
        return cast(F, numba.njit(nogil=True)(func))

else:

    def njit(func: F) -> F:
        return func

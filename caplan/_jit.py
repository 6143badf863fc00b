"""Compile hot loops with numba when it is there (``CAPLAN_NO_JIT=1`` runs them as Python).

numba is imported when a kernel first runs, not when caplan is imported: a command that plans
nothing (``caplan --help``, ``caplan plugins``) or that is still reading its input does not
pay the third of a second ``import numba`` costs. Until then ``njit`` hands out a stand-in; the
first call of any stand-in turns all of them into numba dispatchers and puts those in place of
the stand-ins in every loaded module, so that kernels calling kernels compile as one.

Compiled code is cached on disk, so only the first run on a machine pays for compilation
(tens of seconds; later processes load it in about a second). numba keeps the cache beside the
package, or in the user's cache directory when the package is read-only, or wherever
``NUMBA_CACHE_DIR`` says: in a read-only container point that at a writable directory (a
volume, to keep it across runs). Where no directory is writable at all, caplan compiles in
memory in each process instead of failing (``CACHE_ENABLED`` is then False).

After ``caplan compile`` (``caplan.aot``) the first kernel call looks for the kernels compiled
ahead of time instead: a call whose argument types one of them was built for runs it, without
numba; any other call loads numba and goes on as above.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import threading
from collections.abc import Callable
from typing import Any, TypeVar, cast

from caplan.aot import call_key, load_table

__all__ = [
    "CACHE_ENABLED",
    "JIT_ENABLED",
    "all_kernels",
    "implementation",
    "njit",
    "prefer_numba",
]

F = TypeVar("F", bound=Callable[..., Any])

JIT_ENABLED = os.environ.get("CAPLAN_NO_JIT", "").strip() not in {"1", "true", "yes"}
if JIT_ENABLED and importlib.util.find_spec("numba") is None:  # pragma: no cover
    JIT_ENABLED = False  # numba is a dependency; this keeps bare source trees usable
CACHE_ENABLED = JIT_ENABLED

_LOCK = threading.Lock()
_PENDING: list[_Deferred] = []
_ALL: list[_Deferred] = []  # every kernel made, for ``caplan compile``
_NUMBA: Any = None  # the numba module, once a kernel has needed it
_AOT: Any = None  # caplan.aot.AotTable once looked for and found
_AOT_LOOKED = False


def _compile(func: Callable[..., Any]) -> Any:
    """A numba dispatcher of ``func`` (compiled on its first call, per argument types)."""
    # nogil=True lets the service plan in threads while the event loop keeps answering.
    global CACHE_ENABLED
    if CACHE_ENABLED:
        try:
            return _NUMBA.njit(cache=True, nogil=True)(func)
        except RuntimeError:  # numba found no writable cache directory
            CACHE_ENABLED = False
    return _NUMBA.njit(nogil=True)(func)


class _Deferred:
    """Stands in for a kernel until numba is loaded; then forwards to its dispatcher."""

    def __init__(self, func: Callable[..., Any]) -> None:
        self.func = func
        self.key = f"{func.__module__}.{func.__qualname__}"
        self.dispatcher: Any = None
        self.compiled: dict[Any, Callable[..., Any]] | None = None  # ahead of time, by call key
        self.__name__ = func.__name__
        self.__qualname__ = func.__qualname__
        self.__doc__ = func.__doc__
        self.__module__ = func.__module__
        self.__wrapped__ = func

    def __call__(self, *args: Any) -> Any:
        return self.resolve(args)(*args)

    def resolve(self, args: tuple[Any, ...]) -> Callable[..., Any]:
        """What a call with arguments of exactly these types runs: the kernel compiled ahead
        of time for them, or numba's dispatcher."""
        if not _AOT_LOOKED:
            _look_for_compiled()
        compiled = self.compiled
        if compiled is not None:
            ready = compiled.get(call_key(args))
            if ready is not None:
                return ready
        if self.dispatcher is None:
            _load_all()
        dispatcher: Callable[..., Any] = self.dispatcher
        return dispatcher


def implementation(kernel: Callable[..., Any], *args: Any) -> Callable[..., Any]:
    """What ``kernel(*args)`` runs, to call directly again with arguments of exactly the same
    types (a caller that fixes them, such as a ``StaticMap``, skips the routing per call)."""
    return kernel.resolve(args) if isinstance(kernel, _Deferred) else kernel


def _look_for_compiled() -> None:
    """Once per process: attach the kernels of ``caplan compile`` if they match the code."""
    global _AOT, _AOT_LOOKED
    with _LOCK:
        if _AOT_LOOKED:
            return
        if _NUMBA is None:  # a process that already runs numba keeps to it
            _AOT = load_table()
        if _AOT is not None:
            for deferred in _ALL:
                deferred.compiled = _AOT.kernels.get(deferred.key)
        _AOT_LOOKED = True


def prefer_numba() -> None:
    """Never use kernels compiled ahead of time in this process (``caplan compile`` itself)."""
    global _AOT_LOOKED
    with _LOCK:
        _AOT_LOOKED = True


def all_kernels() -> list[_Deferred]:
    """Every kernel made so far (with its dispatcher once numba has run it)."""
    return list(_ALL)


def _load_all() -> None:
    """Import numba, make every pending kernel a dispatcher, swap them in where they are named."""
    global _NUMBA
    with _LOCK:
        if _NUMBA is None:
            import numba

            _set_up_target_without_blas()
            _NUMBA = numba
        pending = [d for d in _PENDING if d.dispatcher is None]
        for deferred in pending:
            deferred.dispatcher = _compile(deferred.func)
        _PENDING.clear()
        if pending:
            _swap_in(pending)


def _set_up_target_without_blas() -> None:
    """Build numba's CPU target now, with scipy hidden from it.

    Setting its target up, numba imports ``scipy.linalg`` (about a third of its start-up) only
    to offer ``np.dot`` and ``np.linalg`` inside compiled code, which no caplan kernel uses.
    Hidden, numba records that BLAS is missing and goes on; scipy stays importable afterwards.
    If scipy is loaded already there is nothing to save and nothing is hidden.
    """
    from numba.core.registry import cpu_target

    hidden = next((m for m in ("scipy", "scipy.linalg") if m not in sys.modules), None)
    if hidden is not None:
        sys.modules[hidden] = None  # type: ignore[assignment]  # importing it: ImportError
    try:
        cpu_target.target_context.refresh()
    finally:
        if hidden is not None and sys.modules.get(hidden, "") is None:
            del sys.modules[hidden]


def _swap_in(done: list[_Deferred]) -> None:
    # numba resolves a kernel's callees from module globals when it compiles: they must be
    # dispatchers by then, in the defining module and wherever they were imported to.
    ids = {id(d) for d in done}
    for module in list(sys.modules.values()):
        names = getattr(module, "__dict__", None)
        if not isinstance(names, dict):
            continue
        for name, value in list(names.items()):
            if id(value) in ids and isinstance(value, _Deferred):
                names[name] = value.dispatcher


if JIT_ENABLED:

    def njit(func: F) -> F:
        deferred = _Deferred(func)
        with _LOCK:
            _ALL.append(deferred)
            if _NUMBA is not None:  # kernels calling it compile against its dispatcher
                deferred.dispatcher = _compile(func)
                return cast(F, deferred.dispatcher)
            if _AOT is not None:
                deferred.compiled = _AOT.kernels.get(deferred.key)
            _PENDING.append(deferred)
        return cast(F, deferred)

else:

    def njit(func: F) -> F:
        return func

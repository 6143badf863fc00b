"""Timing and bookkeeping shared by the benchmark sections.

Every number is a median over ``repeat`` runs after one warm-up run (compilation, caches);
all peers run in this one process, one after the other, on the same inputs.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["Config", "data_dir", "machine_info", "median_ms", "ratio"]

REPO = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Config:
    smoke: bool
    repeat: int

    @classmethod
    def make(cls, smoke: bool, repeat: int | None) -> Config:
        return cls(smoke, repeat if repeat is not None else (1 if smoke else 5))


def median_ms(fn: Callable[[], object], repeat: int, warmup: int = 1) -> float:
    """Median wall time of ``fn()`` in milliseconds."""
    for _ in range(warmup):
        fn()
    runs = []
    for _ in range(max(1, repeat)):
        began = time.perf_counter()
        fn()
        runs.append((time.perf_counter() - began) * 1000.0)
    return statistics.median(runs)


def ratio(ours: float | None, theirs: float | None) -> float | None:
    """caplan / peer: below 1 means caplan is faster."""
    if ours is None or theirs is None or theirs <= 0:
        return None
    return ours / theirs


def data_dir() -> Path:
    """MovingAI maps: ``$CAPLAN_BENCH_DATA`` or the repository's ``data/movingai``."""
    env = os.environ.get("CAPLAN_BENCH_DATA")
    return Path(env) if env else REPO / "data" / "movingai"


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_info() -> dict[str, Any]:
    dists = ["caplan", "numpy", "numba", "w9-pathfinding", "pyastar2d", "pathfinding", "networkx"]
    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpu": _cpu_model(),
        "cpus": os.cpu_count(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "versions": {d: _version(d) for d in dists},
        "env": {
            k: os.environ.get(k)
            for k in ("OPENBLAS_CORETYPE", "NUMBA_CACHE_DIR", "NUMBA_NUM_THREADS")
            if k in os.environ
        },
        "when": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }

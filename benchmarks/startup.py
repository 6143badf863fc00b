"""Start-up: a whole ``caplan plan`` process, from its start to its exit (issue 16, target 6).

Each run is a fresh interpreter, so imports, plugin discovery and numba loading its cached
kernels are all in the figure; the warm-up run fills numba's cache. CPU is the child's user +
system time as the operating system counts it (wall time on a shared machine is mostly waiting).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from typing import Any

from benchmarks.harness import REPO, Config

__all__ = ["COMMAND", "SCENARIO", "TARGET_S", "run", "run_once"]

SCENARIO = "examples/paper-fig3-six-obstacles.json"
COMMAND = (sys.executable, "-m", "caplan", "plan", SCENARIO)
TARGET_S = 0.6


def run_once() -> tuple[float, float]:
    """Wall and CPU seconds of one ``caplan plan`` process."""
    began = time.perf_counter()
    with subprocess.Popen(COMMAND, cwd=REPO, stdout=subprocess.DEVNULL) as child:
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - began
    if child.returncode != 0:
        raise RuntimeError(f"caplan plan {SCENARIO} exited with {child.returncode}")
    return wall, usage.ru_utime + usage.ru_stime


def _spread(values: list[float]) -> dict[str, float]:
    return {"min": min(values), "median": statistics.median(values), "max": max(values)}


def run(cfg: Config) -> dict[str, Any]:
    runs = 1 if cfg.smoke else max(cfg.repeat, 8)
    run_once()  # warm-up: numba's cache filled, files in the page cache
    walls, cpus = zip(*(run_once() for _ in range(runs)), strict=True)
    row = {
        "command": "python -m caplan plan " + SCENARIO,
        "runs": runs,
        "wall_s": _spread(list(walls)),
        "cpu_s": _spread(list(cpus)),
        "target_s": TARGET_S,
    }
    return {"rows": [row], "problems": []}

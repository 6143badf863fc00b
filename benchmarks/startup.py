"""Start-up: a whole ``caplan plan`` process, from its start to its exit (issue 16, target 6).

Each run is a fresh interpreter, so imports, plugin discovery and loading the kernels are all in
the figure; the warm-up run of each variant fills the caches it uses. CPU is the child's user +
system time as the operating system counts it (wall time on a shared machine is mostly waiting).

Variants: with the kernels of ``caplan compile`` (if they match the code) and without them
(``CAPLAN_AOT=0``: numba loads its cached kernels), both with Python's bytecode cache as any
install has it. This project's machines set ``PYTHONDONTWRITEBYTECODE=1``, which makes every
process compile caplan's sources again; the children run without it, and one more row shows the
cost of that setting when it is set.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from typing import Any

from benchmarks.harness import REPO, Config

__all__ = ["COMMAND", "SCENARIO", "TARGET_S", "compiled_kernels_current", "run", "run_once"]

SCENARIO = "examples/paper-fig3-six-obstacles.json"
COMMAND = (sys.executable, "-m", "caplan", "plan", SCENARIO)
TARGET_S = 0.6


_NO_BYTECODE = "PYTHONDONTWRITEBYTECODE"


def compiled_kernels_current() -> bool:
    """Whether ``caplan compile`` has built kernels that match the code."""
    check = (sys.executable, "-m", "caplan", "compile", "--check")
    return subprocess.run(check, cwd=REPO, capture_output=True).returncode == 0


def _env(**changes: str | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != _NO_BYTECODE}
    env.update({k: v for k, v in changes.items() if v is not None})
    return env


def run_once(env: dict[str, str] | None = None) -> tuple[float, float]:
    """Wall and CPU seconds of one ``caplan plan`` process."""
    began = time.perf_counter()
    with subprocess.Popen(COMMAND, cwd=REPO, stdout=subprocess.DEVNULL, env=env) as child:
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - began
    if child.returncode != 0:
        raise RuntimeError(f"caplan plan {SCENARIO} exited with {child.returncode}")
    return wall, usage.ru_utime + usage.ru_stime


def _spread(values: list[float]) -> dict[str, float]:
    return {"min": min(values), "median": statistics.median(values), "max": max(values)}


def _variants() -> list[tuple[str, dict[str, str]]]:
    compiled = compiled_kernels_current()
    first = "kernels of `caplan compile`" if compiled else "numba (`caplan compile` not current)"
    out = [(first, _env())]
    if compiled:
        out.append(("numba (`CAPLAN_AOT=0`)", _env(CAPLAN_AOT="0")))
    if os.environ.get(_NO_BYTECODE):
        out.append((f"{first}, {_NO_BYTECODE}=1", _env(**{_NO_BYTECODE: "1"})))
    return out


def run(cfg: Config) -> dict[str, Any]:
    runs = 1 if cfg.smoke else max(cfg.repeat, 8)
    rows = []
    for kernels, env in _variants():
        run_once(env)  # warm-up: numba's and Python's caches filled, files in the page cache
        walls, cpus = zip(*(run_once(env) for _ in range(runs)), strict=True)
        rows.append(
            {
                "command": "python -m caplan plan " + SCENARIO,
                "kernels": kernels,
                "runs": runs,
                "wall_s": _spread(list(walls)),
                "cpu_s": _spread(list(cpus)),
                "target_s": TARGET_S,
            }
        )
    return {"rows": rows, "problems": []}

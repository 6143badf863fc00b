"""How the occupancy-time field scales: build and query time against grid size and obstacles.

Obstacles are single cells, half Moore and half von Neumann, through walls, with rates drawn
from four values (so at most eight groups share a sweep each); a second series gives every
obstacle its own rate, the worst case for the grouping (one sweep per obstacle). The query is
the predicted map at one time (``occupied_at``, what the adaptive planner and ``predict`` read).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.harness import Config, median_ms
from caplan.field import ObstacleModel, build_field, occupied_at
from caplan.plugin import NeighborhoodPlugin
from caplan.registry import default_registry

__all__ = ["obstacles", "plot", "run", "run_field"]

FEW_RATES = ("0.25", "0.5", "1", "2")


def _hood(name: str) -> NeighborhoodPlugin:
    plugin = default_registry().build("caplan.neighborhoods", name, {}, field="neighborhood")
    assert isinstance(plugin, NeighborhoodPlugin)
    return plugin


def obstacles(n: int, k: int, *, distinct: bool, seed: int = 5) -> list[ObstacleModel]:
    rng = np.random.default_rng(seed)
    moore, von_neumann = _hood("moore"), _hood("von_neumann")
    out = []
    for i in range(k):
        rate = Fraction(1000 + i, 1000) if distinct else Fraction(FEW_RATES[i % 4])
        out.append(
            ObstacleModel(
                id=str(i),
                seed=rng.integers(0, n, (1, 2)).astype(np.int64),
                rate=rate,
                neighborhood=moore if i % 2 else von_neumann,
                appears_at=int(rng.integers(0, 10)),
                max_extent=None,
                through_walls=True,
            )
        )
    return out


def _point(n: int, k: int, distinct: bool, repeat: int) -> dict[str, Any]:
    walls = np.zeros((n, n), dtype=np.bool_)
    obs = obstacles(n, k, distinct=distinct)
    build = median_ms(lambda: build_field(walls, obs), repeat)
    field = build_field(walls, obs)
    query = median_ms(lambda: occupied_at(field, 50), repeat)
    return {
        "grid": n,
        "obstacles": k,
        "distinct_rates": distinct,
        "build_ms": build,
        "query_ms": query,
    }


def _cpu_ms(fn: Callable[[], object], repeat: int) -> float:
    """Median CPU time of ``fn()`` in ms: on a shared machine it moves less than wall time."""
    fn()
    runs = []
    for _ in range(max(1, repeat)):
        began = time.process_time()
        fn()
        runs.append((time.process_time() - began) * 1000.0)
    return statistics.median(runs)


def _builder(walls: np.ndarray, obs: list[ObstacleModel]) -> Callable[[], object]:
    return lambda: build_field(walls, obs)


def run_field(cfg: Config) -> dict[str, Any]:
    """The field targets alone (quick): 1000 x 1000 with 100 and 1000 obstacles, 4 rates and
    every obstacle its own rate; wall and CPU medians."""
    n = 100 if cfg.smoke else 1000
    counts = (10, 100) if cfg.smoke else (100, 1000)
    walls = np.zeros((n, n), dtype=np.bool_)
    rows = []
    for distinct in (False, True):
        for k in counts:
            build = _builder(walls, obstacles(n, k, distinct=distinct))
            rows.append(
                {
                    "grid": n,
                    "obstacles": k,
                    "distinct_rates": distinct,
                    "build_ms": median_ms(build, cfg.repeat),
                    "build_cpu_ms": _cpu_ms(build, cfg.repeat),
                }
            )
    return {"rows": rows, "problems": []}


def run(cfg: Config) -> dict[str, Any]:
    sizes = (50, 100) if cfg.smoke else (100, 250, 500, 1000, 2000)
    counts = (1, 10) if cfg.smoke else (1, 10, 100, 1000)
    fixed_k, fixed_n = (10, 100) if cfg.smoke else (100, 1000)
    rows = []
    for distinct in (False, True):
        rows += [_point(n, fixed_k, distinct, cfg.repeat) for n in sizes]
        rows += [_point(fixed_n, k, distinct, cfg.repeat) for k in counts if k != fixed_k]
    return {"rows": rows, "problems": [], "fixed_obstacles": fixed_k, "fixed_grid": fixed_n}


def plot(result: dict[str, Any], path: Path) -> bool:
    """Build time against grid side and against obstacle count; False without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    rows = result["rows"]
    k0, n0 = result["fixed_obstacles"], result["fixed_grid"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    for distinct, style in ((False, "o-"), (True, "s--")):
        label = "every obstacle its own rate" if distinct else "4 rates (8 groups)"
        by_n = sorted(
            (r["grid"], r["build_ms"])
            for r in rows
            if r["obstacles"] == k0 and r["distinct_rates"] == distinct
        )
        by_k = sorted(
            (r["obstacles"], r["build_ms"])
            for r in rows
            if r["grid"] == n0 and r["distinct_rates"] == distinct
        )
        left.plot([a for a, _ in by_n], [b for _, b in by_n], style, label=label)
        right.plot([a for a, _ in by_k], [b for _, b in by_k], style, label=label)
    left.set(
        xscale="log",
        yscale="log",
        xlabel="grid side n (n x n cells)",
        ylabel="build ms",
        title=f"field build, {k0} obstacles",
    )
    right.set(
        xscale="log",
        yscale="log",
        xlabel="obstacles",
        ylabel="build ms",
        title=f"field build, {n0}x{n0}",
    )
    for ax in (left, right):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True

"""Shortest paths on a static 8-connected map: the MovingAI kind of query, prepared once.

``StaticMap(walls)`` pads the map once; each ``path(start, goal)`` is one Jump Point Search
with octile costs (exact: the same length as A*), with or without corner cutting. This is the
call the benchmarks time against other grid path finders.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from caplan.field import NEVER
from caplan.search.astar import H_OCTILE
from caplan.search.cells import _BUDGET, _NO_ARRAY, _jps_corner_rule, _run_cells
from caplan.search.moves import moore_moves
from caplan.search.padded import padded_grid

__all__ = ["StaticMap", "StaticPath", "moore_moves", "shortest_path"]

IntArray = npt.NDArray[np.int64]
BoolGrid = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class StaticPath:
    cells: IntArray | None  # (n, 2) of (x, y), start first; None when unreachable
    length: float  # inf when unreachable
    expanded: int


class StaticMap:
    """A walls grid (True = blocked, shape (H, W)) ready for many queries."""

    def __init__(self, walls: BoolGrid, *, corner_cutting: bool = False) -> None:
        walls = np.asarray(walls, dtype=np.bool_)
        if walls.ndim != 2:
            raise ValueError(f"walls must be a 2-D bool array, got shape {walls.shape}")
        self.walls = walls
        self.moves = moore_moves(corner_cutting)
        occupancy = np.where(walls, np.int64(0), NEVER).astype(np.int64)
        self._grid = padded_grid(occupancy, self.moves)
        self._rule = _jps_corner_rule(self.moves)

    def path(
        self,
        start: tuple[int, int],
        goal: tuple[int, int],
        *,
        method: Literal["jps", "astar"] = "jps",
    ) -> StaticPath:
        """Least-length path from ``start`` to ``goal`` (cells as (x, y))."""
        height, width = self.walls.shape
        for name, (x, y) in (("start", start), ("goal", goal)):
            if not (0 <= x < width and 0 <= y < height):
                raise ValueError(f"{name} [{x}, {y}] is outside the {width}x{height} map")
        if self.walls[start[1], start[0]] or self.walls[goal[1], goal[0]]:
            return StaticPath(None, float("inf"), 0)
        found = _run_cells(
            self._grid,
            self.moves,
            H_OCTILE,
            1.0,
            _NO_ARRAY,
            start,
            goal,
            self._rule if method == "jps" else None,
            flowing=False,
            horizon=0,
            t0=0,
            max_time=2**62,
            deadline=None,
            budget=_BUDGET,
        )
        return StaticPath(found.path, found.cost, found.expanded)


def shortest_path(
    walls: BoolGrid, start: tuple[int, int], goal: tuple[int, int], *, corner_cutting: bool = False
) -> StaticPath:
    """One query on a map used once (``StaticMap`` for many)."""
    return StaticMap(walls, corner_cutting=corner_cutting).path(start, goal)

"""Shortest paths on a static 8-connected map: the MovingAI kind of query, prepared once.

``StaticMap(walls)`` prepares the map once: a byte per cell, the buffers every query reuses,
and a few landmarks' distance tables (differential heuristics, ``caplan.search.compact``).
Each ``path(start, goal)`` is then one compiled call: Jump Point Search or A* (picked per map
from how its walls lie), octile costs, exact (the same length as a plain A*), with or without
corner cutting. This is the call the benchmarks time against other grid path finders.

Preparing costs a Dijkstra over the map per landmark (1000 x 1000: about 1 s and 32 MB for
the default 4); ``landmarks=0`` skips them, as ``shortest_path`` (one query) does.
"""

from __future__ import annotations

import operator
import threading
from collections.abc import Callable
from typing import Literal, NamedTuple

import numpy as np
import numpy.typing as npt

from caplan._jit import implementation
from caplan.search.compact import (
    BUFFER_ROWS,
    FLOAT_ROWS,
    free_grid,
    landmark_table,
    static_query,
)
from caplan.search.moves import moore_moves

__all__ = ["StaticMap", "StaticPath", "moore_moves", "shortest_path"]

IntArray = npt.NDArray[np.int64]
BoolGrid = npt.NDArray[np.bool_]

_MAX_LANDMARKS = 16
_DEFAULT_LANDMARKS = 4  # more cost memory and a cache miss more per cell for little gain
_LANDMARK_BYTES = 64 << 20  # the default landmark table stays under this (1000 x 1000: 4)
_SCATTERED = 0.5  # share of walls with at most one wall beside them: scattered walls
_DENSE = 0.1  # and a wall density above this: A* instead of JPS
_MAX_GEN = 2**30 - 2  # the state marks are 2 gen and 2 gen + 1, in int32
_INF = float("inf")


class StaticPath(NamedTuple):
    """One query's answer (a named tuple: immutable, and cheap to make on tiny maps)."""

    cells: IntArray | None  # (n, 2) of (x, y), start first; None when unreachable
    length: float  # inf when unreachable
    expanded: int


class StaticMap:
    """A walls grid (True = blocked, shape (H, W)) ready for many queries.

    The map keeps its grid as one byte per cell and owns every buffer a query uses, so a query
    is one compiled call. ``landmarks`` differential-heuristic landmarks are computed here (one
    Dijkstra over the map each; None picks a number from the map's size, 0 turns them off).
    ``method`` "auto" takes A* or Jump Point Search for this map from its structure (see
    ``_prefers_jps``). Queries on one map run one at a time (a lock guards the buffers).
    """

    def __init__(
        self, walls: BoolGrid, *, corner_cutting: bool = False, landmarks: int | None = None
    ) -> None:
        walls = np.asarray(walls, dtype=np.bool_)
        if walls.ndim != 2:
            raise ValueError(f"walls must be a 2-D bool array, got shape {walls.shape}")
        if landmarks is not None and not 0 <= landmarks <= _MAX_LANDMARKS:
            raise ValueError(f"landmarks must be 0..{_MAX_LANDMARKS} or None, got {landmarks}")
        self.walls = walls
        self.corner_cutting = corner_cutting
        self.moves = moore_moves(corner_cutting)
        self._height, self._width = walls.shape
        self._free, self._pwidth = free_grid(walls)
        cells = self._free.shape[0]
        self._ibuf = np.zeros((BUFFER_ROWS, cells), dtype=np.int32)
        self._fbuf = np.zeros(FLOAT_ROWS * cells, dtype=np.float64)
        self._lock = threading.Lock()
        self._query: Callable[..., tuple[IntArray | None, float, int]] | None = None
        self._gen = 1
        count = _landmark_count(walls) if landmarks is None else landmarks
        self._lm, self._gen = landmark_table(
            self._free, self._pwidth, corner_cutting, count, self._ibuf[0], self._gen
        )
        self.landmarks = count
        self.prefers_jps = _prefers_jps(walls)
        cut, jps = int(corner_cutting), 2  # the kernel's flag bits
        self._flags = {
            "auto": cut | (jps if self.prefers_jps else 0),
            "jps": cut | jps,
            "astar": cut,
        }

    def path(
        self,
        start: tuple[int, int],
        goal: tuple[int, int],
        *,
        method: Literal["auto", "jps", "astar"] = "auto",
    ) -> StaticPath:
        """Least-length path from ``start`` to ``goal`` (cells as (x, y))."""
        width, height = self._width, self._height
        sx, sy = start
        gx, gy = goal
        if not (type(sx) is int and type(sy) is int and type(gx) is int and type(gy) is int):
            # Integers of any kind, as Python ints: the kernel's argument types stay those of
            # its first call (see ``_query``).
            sx, sy, gx, gy = (operator.index(v) for v in (sx, sy, gx, gy))
        if not (0 <= sx < width and 0 <= sy < height):
            raise ValueError(f"start [{sx}, {sy}] is outside the {width}x{height} map")
        if not (0 <= gx < width and 0 <= gy < height):
            raise ValueError(f"goal [{gx}, {gy}] is outside the {width}x{height} map")
        flags = self._flags[method] if method in self._flags else _bad_method(method)
        pwidth = self._pwidth
        with self._lock:
            gen = self._gen
            self._gen = gen + 1
            if gen >= _MAX_GEN:  # stale marks could match again: clear them
                self._ibuf[0] = 0
                gen = 1
                self._gen = 2
            args = (
                self._free,
                pwidth,
                flags,
                (sy + 1) * pwidth + sx + 1,
                (gy + 1) * pwidth + gx + 1,
                self._lm,
                self.landmarks,
                self._ibuf,
                self._fbuf,
                gen,
            )
            query = self._query
            if query is None:  # every argument's type is fixed: choose the kernel once
                query = self._query = implementation(static_query, *args)
            cells, length, expanded = query(*args)
        if length == _INF:
            return StaticPath(None, _INF, expanded)
        return StaticPath(cells, length, expanded)


def _bad_method(method: str) -> int:
    raise ValueError(f"method must be 'auto', 'jps' or 'astar', got {method!r}")


def _landmark_count(walls: BoolGrid) -> int:
    """``_DEFAULT_LANDMARKS``, fewer where their table would pass ``_LANDMARK_BYTES``."""
    fits = _LANDMARK_BYTES // (8 * max(1, (walls.shape[0] + 2) * (walls.shape[1] + 2)))
    return int(min(_DEFAULT_LANDMARKS, fits))


def _prefers_jps(walls: BoolGrid) -> bool:
    """Whether Jump Point Search should beat A* here.

    JPS pays a scan per jump: it wins where walls form lines and rooms (long free runs, few
    jump points) and loses where walls are scattered cells, which make nearly every cell a
    jump point. Scattered: most walls have at most one wall among their four neighbours, and
    walls are not rare (a few scattered walls leave runs long)."""
    if walls.size == 0 or not walls.any():
        return True
    padded = np.pad(walls, 1)
    neighbours = (
        padded[:-2, 1:-1].astype(np.int8) + padded[2:, 1:-1] + padded[1:-1, :-2] + padded[1:-1, 2:]
    )
    lone = float(np.count_nonzero(neighbours[walls] <= 1)) / float(np.count_nonzero(walls))
    density = float(np.count_nonzero(walls)) / float(walls.size)
    return not (lone > _SCATTERED and density > _DENSE)


def shortest_path(
    walls: BoolGrid, start: tuple[int, int], goal: tuple[int, int], *, corner_cutting: bool = False
) -> StaticPath:
    """One query on a map used once (``StaticMap`` for many): no landmarks, they would cost
    more than they save."""
    return StaticMap(walls, corner_cutting=corner_cutting, landmarks=0).path(start, goal)

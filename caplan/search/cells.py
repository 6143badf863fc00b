"""One A* core over flat arrays, in two time modes, plus the (cell, time) label search.

``search_cells`` is the A* every planner stands on. A cell ``q`` entered at time ``t`` is blocked
when ``T[q] <= limit``, where ``limit`` is

* the horizon, fixed for the whole search (``flowing=False``): the paper's A* on the map predicted
  at ``t + Ts``. Obstacles only grow, so a cell free at the horizon is free at every earlier time
  and the robot may take any prefix of the path safely. For the 8-connected robot this static
  search runs as Jump Point Search (``caplan.search.jps``), exact with and without corner cutting;
* the arrival time ``t0 + steps`` itself (``flowing=True``): the time-flowing search of the
  earliest-arrival planner.

``search_labels`` keeps labels (cell, arrival time, length) for the shortest path in time.

The compiled loops (``caplan.search.astar``, ``caplan.search.jps``) work on the field padded with
a blocked border (``caplan.search.padded``, built once per version of the field and shared) and on
per-thread buffers reused from search to search, so setting up a search costs nothing per cell.
They are resumable: they stop after ``budget`` expansions and are called again by the Python
loop, which checks the deadline between calls.
That is how planning stays cooperative without the compiled loop ever reading a clock.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

import numpy as np
import numpy.typing as npt

from caplan.errors import PlanningTimeout
from caplan.field import UNIT_MOORE
from caplan.search.astar import (
    H_ARRAY,
    H_CHEBYSHEV,
    H_EUCLIDEAN,
    H_MANHATTAN,
    H_OCTILE,
    H_ZERO,
    astar_cells,
    label_search,
    trace_labels,
    trace_path,
)
from caplan.search.jps import direct_corner, jps_cells
from caplan.search.moves import Moves
from caplan.search.padded import PaddedGrid, padded_grid

__all__ = ["KERNEL_NORMS", "KernelHeuristic", "SearchOutcome", "search_cells", "search_labels"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
Method = Literal["auto", "astar", "jps"]

_PAUSED, _FOUND, _EXHAUSTED = 0, 1, 2
_BUDGET = 1 << 16  # expansions between deadline checks (a few milliseconds)
_NO_ARRAY = np.zeros(1, dtype=np.float64)
_SQRT2 = float(np.sqrt(2.0))


@dataclass(frozen=True)
class KernelHeuristic:
    """A norm the kernels compute themselves (no (cells,) array per goal), times ``scale``."""

    kind: int  # one of caplan.search.astar.H_*
    scale: float = 1.0

    @classmethod
    def named(cls, norm: str, scale: float = 1.0) -> KernelHeuristic | None:
        """The kernel form of the norm called ``norm`` (see ``KERNEL_NORMS``), or None."""
        kind = KERNEL_NORMS.get(norm)
        return None if kind is None else cls(kind, float(scale))


KERNEL_NORMS: dict[str, int] = {
    "octile": H_OCTILE,
    "euclidean": H_EUCLIDEAN,
    "chebyshev": H_CHEBYSHEV,
    "manhattan": H_MANHATTAN,
    "zero": H_ZERO,
}
"""The norms the kernels compute themselves, by the name a heuristic's ``kernel_form`` gives."""


@dataclass(frozen=True)
class SearchOutcome:
    path: IntArray | None  # (n, 2) of (x, y), one cell per time step, start first
    expanded: int
    time_cut: bool  # the search gave up on labels beyond max_time


class _Workspace:
    """Per-thread buffers; a cell's entries count only where ``seen == gen`` (or ``done``)."""

    def __init__(self) -> None:
        self.cells = 0
        self.gen = 0
        self.seen = np.zeros(0, dtype=np.int32)
        self.done = np.zeros(0, dtype=np.int32)
        self.g = np.zeros(0)
        self.steps = np.zeros(0, dtype=np.int64)
        self.parent = np.zeros(0, dtype=np.int32)
        self.k1 = np.zeros(1024)
        self.k2 = np.zeros(1024)
        self.items = np.zeros(1024, dtype=np.int64)
        self.lab_cell = np.zeros(1024, dtype=np.int64)
        self.lab_time = np.zeros(1024, dtype=np.int64)
        self.lab_len = np.zeros(1024)
        self.lab_parent = np.zeros(1024, dtype=np.int64)

    def begin(self, cells: int) -> int:
        if cells > self.cells:
            self.cells = cells
            self.seen = np.zeros(cells, dtype=np.int32)
            self.done = np.zeros(cells, dtype=np.int32)
            self.g = np.empty(cells)
            self.steps = np.empty(cells, dtype=np.int64)
            self.parent = np.empty(cells, dtype=np.int32)
            self.gen = 0
        self.gen += 1
        if self.gen >= 2**31 - 1:
            self.seen[:] = 0
            self.done[:] = 0
            self.gen = 1
        return self.gen

    def heap(self, need: int) -> None:
        if len(self.k1) < need:
            size = max(need, 2 * len(self.k1))
            self.k1 = _grown(self.k1, size)
            self.k2 = _grown(self.k2, size)
            self.items = _grown(self.items, size)

    def labels(self, need: int) -> None:
        if len(self.lab_cell) < need:
            size = max(need, 2 * len(self.lab_cell))
            self.lab_cell = _grown(self.lab_cell, size)
            self.lab_time = _grown(self.lab_time, size)
            self.lab_len = _grown(self.lab_len, size)
            self.lab_parent = _grown(self.lab_parent, size)


_Arr = TypeVar("_Arr", bound=npt.NDArray[Any])


def _grown(arr: _Arr, size: int) -> _Arr:
    out = np.empty(size, dtype=arr.dtype)
    out[: len(arr)] = arr
    return out  # type: ignore[return-value]


_local = threading.local()


def _workspace() -> _Workspace:
    ws: _Workspace | None = getattr(_local, "ws", None)
    if ws is None:
        ws = _Workspace()
        _local.ws = ws
    return ws


def _heuristic(h: FloatArray | KernelHeuristic) -> tuple[int, float, FloatArray]:
    if isinstance(h, KernelHeuristic):
        return h.kind, h.scale, _NO_ARRAY
    return H_ARRAY, 1.0, np.ascontiguousarray(h, dtype=np.float64).reshape(-1)


_RULES: dict[int, tuple[Moves, bool | None]] = {}


def _jps_corner_rule(moves: Moves) -> bool | None:
    """Corner cutting allowed (True) / not (False) if JPS fits these moves, else None."""
    known = _RULES.get(id(moves))
    if known is not None and known[0] is moves:
        return known[1]
    rule = _corner_rule(moves)
    if len(_RULES) > 64:
        _RULES.clear()
    _RULES[id(moves)] = (moves, rule)
    return rule


def _corner_rule(moves: Moves) -> bool | None:
    if (
        len(moves.dx) != 8
        or set(zip(moves.dx.tolist(), moves.dy.tolist(), strict=True)) != UNIT_MOORE
    ):
        return None
    diagonal = (moves.dx != 0) & (moves.dy != 0)
    expect = np.where(diagonal, np.sqrt(2.0), 1.0)
    if not np.allclose(moves.length, expect, rtol=0, atol=1e-12):
        return None
    checked = moves.check_corners[diagonal]
    if checked.all():
        return False
    if not checked.any():
        return True
    return None


def _padded(occupancy: IntArray | PaddedGrid, moves: Moves) -> PaddedGrid:
    if isinstance(occupancy, PaddedGrid):
        if not occupancy.fits(moves):
            raise ValueError("this PaddedGrid was built for other moves")
        return occupancy
    return padded_grid(occupancy, moves)


def _drive(run_once: Callable[[], int], deadline: float | None) -> int:
    """Call a resumable kernel until it stops pausing, checking the deadline between calls."""
    while True:
        status = run_once()
        if status != _PAUSED:
            return status
        PlanningTimeout.check(deadline)


@dataclass(frozen=True)
class _Found:
    path: IntArray | None
    cost: float  # the search's own g at the goal (length, or steps' tie-break length)
    expanded: int
    time_cut: bool


def _run_cells(
    grid: PaddedGrid,
    moves: Moves,
    hkind: int,
    hscale: float,
    harr: FloatArray,
    start: tuple[int, int],
    goal: tuple[int, int],
    corner_rule: bool | None,
    *,
    flowing: bool,
    horizon: int,
    t0: int,
    max_time: int,
    deadline: float | None,
    budget: int,
) -> _Found:
    ws = _workspace()
    gen = ws.begin(grid.occ.size)
    s = grid.flat(start)
    goal_idx = grid.flat(goal)
    ws.g[s] = 0.0
    ws.steps[s] = 0
    ws.parent[s] = -1
    ws.seen[s] = gen
    ws.k1[0], ws.k2[0], ws.items[0] = 0.0, 0.0, s
    if corner_rule is not None:
        # A free path as long as the octile distance is shortest: take it without a search
        # (open maps, where JPS would scan every row beside the diagonal).
        bend = direct_corner(grid.occ, grid.pwidth, s, goal_idx, horizon, corner_rule)
        if bend >= 0:
            if bend in (s, goal_idx):  # one straight or one diagonal run
                ws.parent[goal_idx] = s
            else:
                ws.parent[goal_idx] = bend
                ws.parent[bend] = s
            path = trace_path(ws.parent, s, goal_idx, grid.pwidth, grid.pad)
            ax, ay = abs(goal[0] - start[0]), abs(goal[1] - start[1])
            length = min(ax, ay) * _SQRT2 + abs(ax - ay)  # the octile distance
            return _Found(path, length, 0, False)
    meta = np.array([1, 0, -1, 0], dtype=np.int64)
    n_moves = 8 if corner_rule is not None else len(moves.dx)

    def run_once() -> int:
        ws.heap(int(meta[0]) + budget * n_moves + 1)
        if corner_rule is not None:
            return jps_cells(
                grid.occ,
                grid.pwidth,
                grid.pad,
                grid.width,
                corner_rule,
                hkind,
                hscale,
                harr,
                goal[0],
                goal[1],
                horizon,
                goal_idx,
                gen,
                ws.seen,
                ws.done,
                ws.g,
                ws.parent,
                ws.k1,
                ws.k2,
                ws.items,
                meta,
                budget,
            )
        return astar_cells(
            grid.occ,
            grid.pwidth,
            grid.pad,
            grid.width,
            grid.steps,
            moves.dx,
            moves.dy,
            moves.length,
            grid.side_a,
            grid.side_b,
            moves.check_corners,
            hkind,
            hscale,
            harr,
            goal[0],
            goal[1],
            flowing,
            horizon,
            t0,
            max_time,
            goal_idx,
            gen,
            ws.seen,
            ws.done,
            ws.g,
            ws.steps,
            ws.parent,
            ws.k1,
            ws.k2,
            ws.items,
            meta,
            budget,
        )

    status = _drive(run_once, deadline)
    expanded, time_cut = int(meta[1]), bool(meta[3])
    if status != _FOUND:
        return _Found(None, float("inf"), expanded, time_cut)
    if corner_rule is not None or grid.pad == 1:
        path = trace_path(ws.parent, s, goal_idx, grid.pwidth, grid.pad)
    else:  # longer moves: a link is one move, not a run of unit steps to fill in
        path = _trace_moves(ws.parent, s, goal_idx, grid)
    return _Found(path, float(ws.g[goal_idx]), expanded, time_cut)


def _trace_moves(parent: npt.NDArray[Any], s: int, goal: int, grid: PaddedGrid) -> IntArray:
    chain = [goal]
    while chain[-1] != s:
        chain.append(int(parent[chain[-1]]))
    return grid.xy(chain)


def search_cells(
    occupancy: IntArray | PaddedGrid,
    moves: Moves,
    h: FloatArray | KernelHeuristic,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    flowing: bool,
    horizon: int = 0,
    t0: int = 0,
    max_time: int = 2**62,
    deadline: float | None = None,
    budget: int = _BUDGET,
    method: Method = "auto",
) -> SearchOutcome:
    """A* from ``start`` to ``goal`` on the occupancy-time field (see the module docstring).

    Frozen mode minimises path length; flowing mode minimises arrival time (ties: length).
    ``h`` is the heuristic: an array over the grid, or a ``KernelHeuristic``. ``method``
    "auto" takes JPS for a frozen search with the 8-connected robot, A* otherwise; "jps" where
    JPS does not fit raises ``ValueError``.
    """
    grid = _padded(occupancy, moves)
    hkind, hscale, harr = _heuristic(h)
    corner_rule = None if flowing or method == "astar" else _jps_corner_rule(moves)
    if method == "jps" and corner_rule is None:
        raise ValueError("jump point search needs a frozen search with the 8 unit moves")
    found = _run_cells(
        grid,
        moves,
        hkind,
        hscale,
        harr,
        start,
        goal,
        corner_rule,
        flowing=flowing,
        horizon=horizon,
        t0=t0,
        max_time=max_time,
        deadline=deadline,
        budget=budget,
    )
    return SearchOutcome(found.path, found.expanded, found.time_cut)


def search_labels(
    occupancy: IntArray | PaddedGrid,
    moves: Moves,
    h: FloatArray | KernelHeuristic,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    t0: int,
    max_time: int,
    deadline: float | None = None,
    budget: int = _BUDGET,
) -> SearchOutcome:
    """Least path length to ``goal`` through time, entering cells only while they are free.

    Labels are (cell, arrival time, length). The heap orders them by length + h, so with a
    consistent heuristic the labels settled at one cell come in order of length; a new one is
    worth keeping only if it arrives earlier than every label settled there before, which makes
    one number per cell (the earliest settled time) the whole Pareto test. Waiting is allowed by
    the model but never needed: a cell free at t is free at every earlier time, so arriving
    earlier at the same length is never worse.
    """
    grid = _padded(occupancy, moves)
    width = grid.width
    hkind, hscale, harr = _heuristic(h)
    ws = _workspace()
    gen = ws.begin(grid.occ.size)
    s = grid.flat(start)
    goal_idx = grid.flat(goal)
    ws.heap(16)
    ws.labels(16)
    ws.lab_cell[0], ws.lab_time[0], ws.lab_len[0], ws.lab_parent[0] = s, t0, 0.0, -1
    ws.k1[0], ws.k2[0], ws.items[0] = 0.0, float(t0), 0
    meta = np.array([1, 0, -1, 0, 1], dtype=np.int64)
    n_moves = len(moves.dx)

    def run_once() -> int:
        ws.heap(int(meta[0]) + budget * n_moves + 1)
        ws.labels(int(meta[4]) + budget * n_moves + 1)
        return label_search(
            grid.occ,
            grid.pwidth,
            grid.pad,
            width,
            grid.steps,
            moves.dx,
            moves.dy,
            moves.length,
            grid.side_a,
            grid.side_b,
            moves.check_corners,
            hkind,
            hscale,
            harr,
            goal[0],
            goal[1],
            max_time,
            goal_idx,
            gen,
            ws.seen,
            ws.steps,
            ws.lab_cell,
            ws.lab_time,
            ws.lab_len,
            ws.lab_parent,
            ws.k1,
            ws.k2,
            ws.items,
            meta,
            budget,
        )

    status = _drive(run_once, deadline)
    expanded, time_cut = int(meta[1]), bool(meta[3])
    if status != _FOUND:
        return SearchOutcome(None, expanded, time_cut)
    path = trace_labels(ws.lab_cell, ws.lab_parent, int(meta[2]), grid.pwidth, grid.pad)
    return SearchOutcome(path, expanded, time_cut)

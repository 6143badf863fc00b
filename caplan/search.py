"""One A* core over flat arrays, in two time modes, plus the (cell, time) label search.

``search_cells`` is the A* every planner stands on. A cell ``q`` entered at time ``t`` is blocked
when ``T[q] <= limit``, where ``limit`` is

* the horizon, fixed for the whole search (``flowing=False``): the paper's A* on the map predicted
  at ``t + Ts``. Obstacles only grow, so a cell free at the horizon is free at every earlier time
  and the robot may take any prefix of the path safely;
* the arrival time ``t0 + steps`` itself (``flowing=True``): the time-flowing search of the
  earliest-arrival planner.

``search_labels`` keeps labels (cell, arrival time, length) for the shortest path in time.

Both kernels are resumable: they stop after ``budget`` expansions and are called again by the
Python loop, which checks the deadline between calls. That is how planning stays cooperative
without the compiled loop ever reading a clock.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from caplan._jit import njit
from caplan.errors import PlanningTimeout
from caplan.world import Moves

__all__ = ["SearchOutcome", "search_cells", "search_labels"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]

_BIG = np.int64(2**62)
_PAUSED, _FOUND, _EXHAUSTED = 0, 1, 2
_BUDGET = 1 << 16  # expansions between deadline checks (a few milliseconds)


@njit
def _heap_push(k1, k2, items, meta, a, b, item):  # type: ignore[no-untyped-def]
    """Push onto the binary heap in (k1, k2, items); meta[0] is its size."""
    i = meta[0]
    meta[0] = i + 1
    while i > 0:
        up = (i - 1) >> 1
        if k1[up] < a or (k1[up] == a and k2[up] <= b):
            break
        k1[i] = k1[up]
        k2[i] = k2[up]
        items[i] = items[up]
        i = up
    k1[i] = a
    k2[i] = b
    items[i] = item


@njit
def _heap_pop(k1, k2, items, meta):  # type: ignore[no-untyped-def]
    top = items[0]
    n = meta[0] - 1
    meta[0] = n
    if n > 0:
        a = k1[n]
        b = k2[n]
        it = items[n]
        i = 0
        while True:
            child = 2 * i + 1
            if child >= n:
                break
            right = child + 1
            if right < n and (k1[right] < k1[child] or (k1[right] == k1[child] and k2[right] < k2[child])):
                child = right
            if k1[child] < a or (k1[child] == a and k2[child] < b):
                k1[i] = k1[child]
                k2[i] = k2[child]
                items[i] = items[child]
                i = child
            else:
                break
        k1[i] = a
        k2[i] = b
        items[i] = it
    return top


@njit
def _astar_cells(occ, width, height, dx, dy, cost, corners, h, flowing, horizon, t0, max_time,
                 goal, g, steps, parent, closed, k1, k2, items, meta, budget):  # type: ignore[no-untyped-def]
    """meta: heap size, expanded, found cell (-1), cut by max_time (0/1)."""
    n_moves = dx.shape[0]
    done = 0
    while meta[0] > 0:
        if done >= budget:
            return 0
        c = _heap_pop(k1, k2, items, meta)
        if closed[c]:
            continue
        closed[c] = True
        meta[1] += 1
        done += 1
        if c == goal:
            meta[2] = c
            return 1
        cy = c // width
        cx = c - cy * width
        s_next = steps[c] + 1
        t_next = t0 + s_next
        if flowing and t_next > max_time:
            meta[3] = 1
            continue
        limit = t_next if flowing else horizon
        for k in range(n_moves):
            nx = cx + dx[k]
            ny = cy + dy[k]
            if nx < 0 or nx >= width or ny < 0 or ny >= height:
                continue
            q = ny * width + nx
            if closed[q] or occ[q] <= limit:
                continue
            if corners[k] and (occ[cy * width + nx] <= limit or occ[ny * width + cx] <= limit):
                continue
            ng = g[c] + cost[k]
            if flowing:
                if s_next < steps[q] or (s_next == steps[q] and ng < g[q] - 1e-12):
                    steps[q] = s_next
                    g[q] = ng
                    parent[q] = c
                    _heap_push(k1, k2, items, meta, s_next + h[q], ng, q)
            elif ng < g[q] - 1e-12:
                steps[q] = s_next
                g[q] = ng
                parent[q] = c
                _heap_push(k1, k2, items, meta, ng + h[q], h[q], q)
    return 2


@njit
def _label_search(occ, width, height, dx, dy, cost, corners, h, t0, max_time, goal, best_time,
                  lab_cell, lab_time, lab_len, lab_parent, k1, k2, items, meta, budget):  # type: ignore[no-untyped-def]
    """meta: heap size, expanded, found label (-1), cut by max_time, labels used."""
    n_moves = dx.shape[0]
    done = 0
    while meta[0] > 0:
        if done >= budget:
            return 0
        lab = _heap_pop(k1, k2, items, meta)
        c = lab_cell[lab]
        t = lab_time[lab]
        if t >= best_time[c]:
            continue  # an earlier-settled label here is no longer and no later: dominated
        best_time[c] = t
        meta[1] += 1
        done += 1
        if c == goal:
            meta[2] = lab
            return 1
        tn = t + 1
        if tn > max_time:
            meta[3] = 1
            continue
        cy = c // width
        cx = c - cy * width
        for k in range(n_moves):
            nx = cx + dx[k]
            ny = cy + dy[k]
            if nx < 0 or nx >= width or ny < 0 or ny >= height:
                continue
            q = ny * width + nx
            if tn >= best_time[q] or occ[q] <= tn:
                continue
            if corners[k] and (occ[cy * width + nx] <= tn or occ[ny * width + cx] <= tn):
                continue
            nl = lab_len[lab] + cost[k]
            m = meta[4]
            meta[4] = m + 1
            lab_cell[m] = q
            lab_time[m] = tn
            lab_len[m] = nl
            lab_parent[m] = lab
            _heap_push(k1, k2, items, meta, nl + h[q], float(tn), m)
    return 2


@dataclass(frozen=True)
class SearchOutcome:
    path: IntArray | None  # (n, 2) of (x, y), one cell per time step, start first
    expanded: int
    time_cut: bool  # the search gave up on labels beyond max_time


def _grow(arr: npt.NDArray[np.generic], need: int) -> npt.NDArray[np.generic]:
    if len(arr) >= need:
        return arr
    out = np.empty(max(need, 2 * len(arr)), dtype=arr.dtype)
    out[: len(arr)] = arr
    return out


def _check_deadline(deadline: float | None) -> None:
    if deadline is not None and time.monotonic() > deadline:
        raise PlanningTimeout("planning did not finish within the deadline")


def _cells_to_xy(cells: list[int], width: int) -> IntArray:
    flat = np.asarray(cells[::-1], dtype=np.int64)
    return np.stack([flat % width, flat // width], axis=1)


def search_cells(
    occupancy: IntArray,
    moves: Moves,
    h: FloatArray,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    flowing: bool,
    horizon: int = 0,
    t0: int = 0,
    max_time: int = 2**62,
    deadline: float | None = None,
    budget: int = _BUDGET,
) -> SearchOutcome:
    """A* from ``start`` to ``goal`` on the occupancy-time field (see the module docstring).

    Frozen mode minimises path length; flowing mode minimises arrival time (ties: length).
    """
    height, width = occupancy.shape
    occ = np.ascontiguousarray(occupancy.ravel())
    n = occ.size
    g = np.full(n, np.inf)
    steps = np.full(n, _BIG, dtype=np.int64)
    parent = np.full(n, -1, dtype=np.int64)
    closed = np.zeros(n, dtype=np.bool_)
    s = start[1] * width + start[0]
    goal_idx = goal[1] * width + goal[0]
    cap = 1024
    k1, k2 = np.empty(cap), np.empty(cap)
    items = np.empty(cap, dtype=np.int64)
    meta = np.array([0, 0, -1, 0], dtype=np.int64)
    g[s], steps[s] = 0.0, 0
    k1[0], k2[0], items[0], meta[0] = h[s], 0.0, s, 1
    n_moves = len(moves.dx)
    while True:
        need = int(meta[0]) + budget * n_moves + 1
        k1, k2, items = _grow(k1, need), _grow(k2, need), _grow(items, need)  # type: ignore[assignment]
        status = _astar_cells(occ, width, height, moves.dx, moves.dy, moves.length,
                              moves.check_corners, h, flowing, horizon, t0, max_time, goal_idx,
                              g, steps, parent, closed, k1, k2, items, meta, budget)
        if status != _PAUSED:
            break
        _check_deadline(deadline)
    expanded, time_cut = int(meta[1]), bool(meta[3])
    if status != _FOUND:
        return SearchOutcome(None, expanded, time_cut)
    chain = [goal_idx]
    while chain[-1] != s:
        chain.append(int(parent[chain[-1]]))
    return SearchOutcome(_cells_to_xy(chain, width), expanded, time_cut)


def search_labels(
    occupancy: IntArray,
    moves: Moves,
    h: FloatArray,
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
    height, width = occupancy.shape
    occ = np.ascontiguousarray(occupancy.ravel())
    n = occ.size
    best_time = np.full(n, _BIG, dtype=np.int64)
    cap = 1024
    lab_cell = np.empty(cap, dtype=np.int64)
    lab_time = np.empty(cap, dtype=np.int64)
    lab_len = np.empty(cap)
    lab_parent = np.empty(cap, dtype=np.int64)
    k1, k2 = np.empty(cap), np.empty(cap)
    items = np.empty(cap, dtype=np.int64)
    s = start[1] * width + start[0]
    goal_idx = goal[1] * width + goal[0]
    lab_cell[0], lab_time[0], lab_len[0], lab_parent[0] = s, t0, 0.0, -1
    k1[0], k2[0], items[0] = h[s], float(t0), 0
    meta = np.array([1, 0, -1, 0, 1], dtype=np.int64)
    n_moves = len(moves.dx)
    while True:
        need = int(max(meta[0], meta[4])) + budget * n_moves + 1
        k1, k2, items = _grow(k1, need), _grow(k2, need), _grow(items, need)  # type: ignore[assignment]
        lab_cell, lab_time = _grow(lab_cell, need), _grow(lab_time, need)  # type: ignore[assignment]
        lab_len, lab_parent = _grow(lab_len, need), _grow(lab_parent, need)  # type: ignore[assignment]
        status = _label_search(occ, width, height, moves.dx, moves.dy, moves.length,
                               moves.check_corners, h, t0, max_time, goal_idx, best_time,
                               lab_cell, lab_time, lab_len, lab_parent, k1, k2, items, meta,
                               budget)
        if status != _PAUSED:
            break
        _check_deadline(deadline)
    expanded, time_cut = int(meta[1]), bool(meta[3])
    if status != _FOUND:
        return SearchOutcome(None, expanded, time_cut)
    chain: list[int] = []
    lab = int(meta[2])
    while lab >= 0:
        chain.append(int(lab_cell[lab]))
        lab = int(lab_parent[lab])
    return SearchOutcome(_cells_to_xy(chain, width), expanded, time_cut)

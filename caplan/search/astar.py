"""Compiled A* loops over a padded flat grid: cells, (cell, time) labels, and their heap.

Conventions shared by every kernel here and in ``caplan.search.jps``:

* ``occ`` is the occupancy time T, padded with a border of ``T = 0`` as wide as the longest
  move, so a neighbour index never leaves the array and the border is never free;
* per-cell state lives in a reusable ``Workspace``: a cell's entries are valid only where
  ``seen[c] == gen`` (closed where ``done[c] == gen``), so a new search costs O(1) to set up;
* the heuristic is either an array (``hkind == 0``, flat over the unpadded grid) or one of the
  built-in norms computed on the fly (``H_*``), times ``hscale``;
* ``meta`` holds the heap size, the expansion count, the found cell or label (-1), whether the
  search cut labels at ``max_time``, and (labels) the number of labels used.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from caplan._jit import njit

__all__ = [
    "H_ARRAY",
    "H_CHEBYSHEV",
    "H_EUCLIDEAN",
    "H_MANHATTAN",
    "H_OCTILE",
    "H_ZERO",
    "astar_cells",
    "heap_pop",
    "heap_push",
    "heuristic_at",
    "label_search",
    "settle_next",
    "trace_labels",
    "trace_path",
]

IntArray = npt.NDArray[np.int64]
I32Array = npt.NDArray[np.int32]
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

H_ARRAY, H_OCTILE, H_EUCLIDEAN, H_CHEBYSHEV, H_MANHATTAN, H_ZERO = 0, 1, 2, 3, 4, 5
_DIAGONAL_EXTRA = math.sqrt(2.0) - 2.0


@njit
def heuristic_at(
    hkind: int, hscale: float, harr: FloatArray, width: int, x: int, y: int, gx: int, gy: int
) -> float:
    """The estimate at unpadded (x, y); the same arithmetic as the built-in plugins."""
    if hkind == 0:
        return float(harr[y * width + x])
    ax = float(abs(x - gx))
    ay = float(abs(y - gy))
    if hkind == 1:
        v = ax + ay + _DIAGONAL_EXTRA * min(ax, ay)
    elif hkind == 2:
        v = math.hypot(ax, ay)
    elif hkind == 3:
        v = max(ax, ay)
    elif hkind == 4:
        v = ax + ay
    else:
        v = 0.0
    return v * hscale


@njit
def heap_push(
    k1: FloatArray, k2: FloatArray, items: IntArray, meta: IntArray, a: float, b: float, item: int
) -> None:
    """Push onto the binary heap in (k1, k2, items), ordered by (k1, k2); meta[0] is its size."""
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
def heap_pop(k1: FloatArray, k2: FloatArray, items: IntArray, meta: IntArray) -> int:
    top: int = items[0]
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
            if right < n and (
                k1[right] < k1[child] or (k1[right] == k1[child] and k2[right] < k2[child])
            ):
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
def settle_next(
    k1: FloatArray, k2: FloatArray, items: IntArray, meta: IntArray, done: I32Array, gen: int
) -> int:
    """Pop the best cell not settled yet, mark it settled and count it; -1 once the heap is empty.

    The opening move of every cell search here (A* and JPS): a cell may sit in the heap several
    times, and only its first pop counts.
    """
    while meta[0] > 0:
        c: int = heap_pop(k1, k2, items, meta)
        if done[c] != gen:
            done[c] = gen
            meta[1] += 1
            return c
    return -1


@njit
def astar_cells(
    occ: IntArray,
    pwidth: int,
    pad: int,
    width: int,
    steps_k: IntArray,
    dx: IntArray,
    dy: IntArray,
    cost: FloatArray,
    side_a: IntArray,
    side_b: IntArray,
    check: BoolArray,
    hkind: int,
    hscale: float,
    harr: FloatArray,
    gx: int,
    gy: int,
    flowing: bool,
    horizon: int,
    t0: int,
    max_time: int,
    goal: int,
    gen: int,
    seen: I32Array,
    done: I32Array,
    g: FloatArray,
    steps: IntArray,
    parent: I32Array,
    k1: FloatArray,
    k2: FloatArray,
    items: IntArray,
    meta: IntArray,
    budget: int,
) -> int:
    """A* over cells; returns 0 paused (budget spent), 1 found, 2 exhausted.

    A cell q entered at time t is blocked when ``occ[q] <= limit``: the fixed ``horizon``, or
    (``flowing``) the arrival time itself. ``side_a``/``side_b`` are the flat offsets of the
    two cells a unit diagonal passes (checked where ``check``).
    """
    n_moves = steps_k.shape[0]
    for _ in range(budget):
        c = settle_next(k1, k2, items, meta, done, gen)
        if c < 0:
            return 2
        if c == goal:
            meta[2] = c
            return 1
        s_next = steps[c] + 1
        if flowing and t0 + s_next > max_time:
            meta[3] = 1
            continue
        limit = t0 + s_next if flowing else horizon
        cy = c // pwidth - pad
        cx = c - (cy + pad) * pwidth - pad
        gc = g[c]
        for k in range(n_moves):
            q = c + steps_k[k]
            if occ[q] <= limit or done[q] == gen:
                continue
            if check[k] and (occ[c + side_a[k]] <= limit or occ[c + side_b[k]] <= limit):
                continue
            ng = gc + cost[k]
            fresh = seen[q] != gen
            if flowing:
                if fresh or s_next < steps[q] or (s_next == steps[q] and ng < g[q] - 1e-12):
                    seen[q] = gen
                    steps[q] = s_next
                    g[q] = ng
                    parent[q] = c
                    h = heuristic_at(hkind, hscale, harr, width, cx + dx[k], cy + dy[k], gx, gy)
                    heap_push(k1, k2, items, meta, s_next + h, ng, q)
            elif fresh or ng < g[q] - 1e-12:
                seen[q] = gen
                steps[q] = s_next
                g[q] = ng
                parent[q] = c
                h = heuristic_at(hkind, hscale, harr, width, cx + dx[k], cy + dy[k], gx, gy)
                heap_push(k1, k2, items, meta, ng + h, h, q)
    return 0 if meta[0] > 0 else 2  # the budget is spent: paused, or nothing left


@njit
def label_search(
    occ: IntArray,
    pwidth: int,
    pad: int,
    width: int,
    steps_k: IntArray,
    dx: IntArray,
    dy: IntArray,
    cost: FloatArray,
    side_a: IntArray,
    side_b: IntArray,
    check: BoolArray,
    hkind: int,
    hscale: float,
    harr: FloatArray,
    gx: int,
    gy: int,
    max_time: int,
    goal: int,
    gen: int,
    seen: I32Array,
    best_time: IntArray,
    lab_cell: IntArray,
    lab_time: IntArray,
    lab_len: FloatArray,
    lab_parent: IntArray,
    k1: FloatArray,
    k2: FloatArray,
    items: IntArray,
    meta: IntArray,
    budget: int,
) -> int:
    """Least length through time over (cell, time, length) labels; 0 paused, 1 found, 2 none.

    A label is settled at a cell only if it arrives earlier than every label settled there
    before (they all came no longer, the heap being ordered by length + h): one earliest time
    per cell (valid where ``seen[c] == gen``) is the whole dominance test.
    """
    n_moves = steps_k.shape[0]
    done_now = 0
    while meta[0] > 0:
        if done_now >= budget:
            return 0
        lab = heap_pop(k1, k2, items, meta)
        c = lab_cell[lab]
        t = lab_time[lab]
        if seen[c] == gen and t >= best_time[c]:
            continue
        seen[c] = gen
        best_time[c] = t
        meta[1] += 1
        done_now += 1
        if c == goal:
            meta[2] = lab
            return 1
        tn = t + 1
        if tn > max_time:
            meta[3] = 1
            continue
        cy = c // pwidth - pad
        cx = c - (cy + pad) * pwidth - pad
        for k in range(n_moves):
            q = c + steps_k[k]
            if occ[q] <= tn or (seen[q] == gen and tn >= best_time[q]):
                continue
            if check[k] and (occ[c + side_a[k]] <= tn or occ[c + side_b[k]] <= tn):
                continue
            nl = lab_len[lab] + cost[k]
            m = meta[4]
            meta[4] = m + 1
            lab_cell[m] = q
            lab_time[m] = tn
            lab_len[m] = nl
            lab_parent[m] = lab
            h = heuristic_at(hkind, hscale, harr, width, cx + dx[k], cy + dy[k], gx, gy)
            heap_push(k1, k2, items, meta, nl + h, float(tn), m)
    return 2


@njit
def trace_labels(
    lab_cell: IntArray, lab_parent: IntArray, last: int, pwidth: int, pad: int
) -> IntArray:
    """The (n, 2) cells (x, y) of the labels from the root to ``last`` along ``lab_parent``.

    Compiled because a path of 10^6 labels took over a second as a Python loop that never
    looked at the deadline.
    """
    n = 0
    lab = last
    while lab >= 0:
        n += 1
        lab = lab_parent[lab]
    out = np.empty((n, 2), dtype=np.int64)
    lab = last
    for i in range(n - 1, -1, -1):
        c = lab_cell[lab]
        out[i, 0] = c % pwidth - pad
        out[i, 1] = c // pwidth - pad
        lab = lab_parent[lab]
    return out


@njit
def trace_path(parent: I32Array, s: int, goal: int, pwidth: int, pad: int) -> IntArray:
    """The (n, 2) cells (x, y) from ``s`` to ``goal`` along ``parent`` links.

    Links may span several cells on one straight or diagonal line (jump points); the cells in
    between are filled in, so the path has one cell per step.
    """
    n = 1
    c = goal
    while c != s:
        p = parent[c]
        cy = c // pwidth
        py = p // pwidth
        n += max(abs((c - cy * pwidth) - (p - py * pwidth)), abs(cy - py))
        c = p
    out = np.empty((n, 2), dtype=np.int64)
    i = n - 1
    c = goal
    cy = c // pwidth
    cx = c - cy * pwidth
    out[i, 0] = cx - pad
    out[i, 1] = cy - pad
    while c != s:
        p = parent[c]
        py = p // pwidth
        px = p - py * pwidth
        sx = int(px > cx) - int(px < cx)
        sy = int(py > cy) - int(py < cy)
        k = max(abs(px - cx), abs(py - cy))
        for j in range(1, k + 1):
            out[i - j, 0] = cx + j * sx - pad
            out[i - j, 1] = cy + j * sy - pad
        i -= k
        c = p
        cx = px
        cy = py
    return out

"""Compact kernels for ``StaticMap``: one call per query on a byte grid, buffers owned by the map.

The planners' kernels (``caplan.search.astar``, ``caplan.search.jps``) read an int64 occupancy
time per cell and take twenty-odd arguments per call, so that one code serves every time mode.
A static map needs none of that: here the grid is one byte per cell (``free``: 1 free, 0 blocked,
padded with a blocked border one cell wide), every per-search array lives in two buffers the
map allocates once (``ibuf`` int32, ``fbuf`` float64), and one call runs the shortcut, the
search and the path's tracing.

The open list is an indexed binary heap (one entry per cell, decrease-key in place) ordered by
f, then by smaller h, that is toward larger g on equal f. The heuristic is the octile distance,
or, with landmarks (``landmark_table``), the larger of it and the differential bounds
``|d(L, goal) - d(L, c)|``: each is consistent, so their maximum is, and the search stays exact.
Landmark distances also tell components apart: a cell some landmark reaches while it does not
reach the goal cannot reach the goal, so it is never pushed.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from caplan._jit import njit
from caplan.search.astar import trace_path

__all__ = [
    "BUFFER_ROWS",
    "FLOAT_ROWS",
    "distances_from",
    "free_grid",
    "landmark_table",
    "static_query",
]

IntArray = npt.NDArray[np.int64]
I32Array = npt.NDArray[np.int32]
FloatArray = npt.NDArray[np.float64]
ByteArray = npt.NDArray[np.uint8]
BoolGrid = npt.NDArray[np.bool_]
# what the heuristic reads: goal x, y (padded), landmark table, its width, the landmarks that
# reach the goal and their distances to it
Heur = tuple[int, int, FloatArray, int, IntArray, FloatArray]
# the search's arrays: state, parent, heap items, heap positions, g, heap keys
Bufs = tuple[I32Array, I32Array, I32Array, I32Array, FloatArray, FloatArray]

BUFFER_ROWS = 4  # ibuf rows: state, parent, heap items, heap position
FLOAT_ROWS = 3  # fbuf per cell: g, and the heap's two keys (f, h) side by side
_SQRT2 = math.sqrt(2.0)
_DIAG = math.sqrt(2.0) - 1.0
_INF = math.inf
_EPS = 1e-12  # an improvement smaller than this is rounding, not a shorter path
# A straight run stops after this many cells as if at a jump point (exact: the stop is expanded
# in the same direction), which bounds a diagonal run's side scans across open space.
_MAX_RUN = 64


def free_grid(walls: BoolGrid) -> tuple[ByteArray, int]:
    """``walls`` (H, W) as the flat byte grid the kernels read (1 = free), and its row length."""
    height, width = walls.shape
    free = np.zeros((height + 2, width + 2), dtype=np.uint8)
    free[1:-1, 1:-1] = ~walls
    return free.reshape(-1), width + 2


# -- the open list: an indexed binary heap over (f, h) -------------------------------------------


@njit
def _sift_up(
    keys: FloatArray, items: I32Array, pos: I32Array, i: int, f: float, h: float, c: int
) -> None:
    while i > 0:
        up = (i - 1) >> 1
        uf = keys[2 * up]
        if uf < f or (uf == f and keys[2 * up + 1] <= h):
            break
        keys[2 * i] = uf
        keys[2 * i + 1] = keys[2 * up + 1]
        moved = items[up]
        items[i] = moved
        pos[moved] = i
        i = up
    keys[2 * i] = f
    keys[2 * i + 1] = h
    items[i] = c
    pos[c] = i


@njit
def _pop(keys: FloatArray, items: I32Array, pos: I32Array, n: int) -> int:
    """Remove and return the heap's best cell; ``n`` is its size before the pop."""
    top = int(items[0])
    n -= 1
    if n > 0:
        f = keys[2 * n]
        h = keys[2 * n + 1]
        c = items[n]
        i = 0
        while True:
            child = 2 * i + 1
            if child >= n:
                break
            right = child + 1
            if right < n and (
                keys[2 * right] < keys[2 * child]
                or (
                    keys[2 * right] == keys[2 * child] and keys[2 * right + 1] < keys[2 * child + 1]
                )
            ):
                child = right
            cf = keys[2 * child]
            if cf < f or (cf == f and keys[2 * child + 1] < h):
                keys[2 * i] = cf
                keys[2 * i + 1] = keys[2 * child + 1]
                moved = items[child]
                items[i] = moved
                pos[moved] = i
                i = child
            else:
                break
        keys[2 * i] = f
        keys[2 * i + 1] = h
        items[i] = c
        pos[c] = i
    return top


# -- the heuristic -------------------------------------------------------------------------------


@njit
def _h(c: int, pwidth: int, heur: Heur) -> float:
    """max(octile, landmark bounds) at flat cell c; inf where c cannot reach the goal."""
    gx, gy, lm, k, act, lg = heur
    cy = c // pwidth
    cx = c - cy * pwidth
    ax = abs(cx - gx)
    ay = abs(cy - gy)
    h = ay + _DIAG * ax if ax < ay else ax + _DIAG * ay
    base = c * k
    for j in range(act.shape[0]):
        dc = lm[base + act[j]]
        if dc == _INF:
            return _INF
        v = abs(lg[j] - dc)
        if v > h:
            h = v
    return h


@njit
def _offer(
    q: int, ng: float, c: int, n: int, open_: int, pwidth: int, heur: Heur, bufs: Bufs
) -> int:
    """Put q on the open list at g = ng via c if that is new or shorter; the heap's new size.

    The caller has checked that q is not closed."""
    state, parent, items, pos, g, keys = bufs
    if state[q] == open_:
        if ng >= g[q] - _EPS:
            return n
        g[q] = ng
        parent[q] = c
        h = _h(q, pwidth, heur)
        _sift_up(keys, items, pos, pos[q], ng + h, h, q)
        return n
    h = _h(q, pwidth, heur)
    if h == _INF:
        return n
    state[q] = open_
    g[q] = ng
    parent[q] = c
    _sift_up(keys, items, pos, n, ng + h, h, q)
    return n + 1


# -- A* over the 8 unit moves ----------------------------------------------------------------------


@njit
def _astar(
    free: ByteArray,
    pwidth: int,
    cutting: bool,
    goal: int,
    heur: Heur,
    bufs: Bufs,
    open_: int,
    n: int,
) -> tuple[bool, int]:
    """A* from the cells on the heap (``n`` of them); (goal reached, cells expanded)."""
    state, _, items, pos, g, keys = bufs
    closed = open_ + 1
    expanded = 0
    while n > 0:
        c = _pop(keys, items, pos, n)
        n -= 1
        state[c] = closed
        expanded += 1
        if c == goal:
            return True, expanded
        gc = g[c]
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                if dx == 0 and dy == 0:
                    continue
                q = c + dy * pwidth + dx
                if free[q] == 0 or state[q] == closed:
                    continue
                if dx != 0 and dy != 0:
                    if not cutting and (free[c + dx] == 0 or free[c + dy * pwidth] == 0):
                        continue
                    ng = gc + _SQRT2
                else:
                    ng = gc + 1.0
                if state[q] == open_ and ng >= g[q] - _EPS:
                    continue  # no shorter: the common case, decided without a call
                n = _offer(q, ng, c, n, open_, pwidth, heur, bufs)
    return False, expanded


# -- Jump Point Search (the rules of caplan.search.jps, on the byte grid) --------------------------


@njit
def _jump_straight(free: ByteArray, c: int, step: int, side: int, cutting: bool, goal: int) -> int:
    """From c along ``step`` (straight; ``side`` perpendicular to it): a jump point or -1."""
    x = c
    run = 0
    while True:
        x += step
        if free[x] == 0:
            return -1
        run += 1
        if x == goal or run >= _MAX_RUN:
            return x
        if cutting:
            if (free[x + side] == 0 and free[x + step + side] != 0) or (
                free[x - side] == 0 and free[x + step - side] != 0
            ):
                return x
        elif (free[x - step + side] == 0 and free[x + side] != 0) or (
            free[x - step - side] == 0 and free[x - side] != 0
        ):
            return x


@njit
def _jump_diagonal(free: ByteArray, c: int, sx: int, sy: int, cutting: bool, goal: int) -> int:
    """From c along ``sx + sy`` (sx = +-1, sy = +-pwidth): a jump point or -1."""
    x = c
    step = sx + sy
    while True:
        if free[x + step] == 0:
            return -1
        if not cutting and (free[x + sx] == 0 or free[x + sy] == 0):
            return -1
        x += step
        if x == goal:
            return x
        if cutting and (
            (free[x - sx] == 0 and free[x - sx + sy] != 0)
            or (free[x - sy] == 0 and free[x + sx - sy] != 0)
        ):
            return x
        if (
            _jump_straight(free, x, sx, sy, cutting, goal) >= 0
            or _jump_straight(free, x, sy, sx, cutting, goal) >= 0
        ):
            return x


@njit
def _jump_relax(
    free: ByteArray,
    c: int,
    ddx: int,
    ddy: int,
    pwidth: int,
    cutting: bool,
    goal: int,
    heur: Heur,
    bufs: Bufs,
    open_: int,
    n: int,
) -> int:
    """Jump from c in direction (ddx, ddy) and offer the jump point found; the heap's size."""
    state = bufs[0]
    g = bufs[4]
    sx = ddx
    sy = ddy * pwidth
    if ddx != 0 and ddy != 0:
        jp = _jump_diagonal(free, c, sx, sy, cutting, goal)
        unit = _SQRT2
    elif ddx != 0:
        jp = _jump_straight(free, c, sx, pwidth, cutting, goal)
        unit = 1.0
    else:
        jp = _jump_straight(free, c, sy, 1, cutting, goal)
        unit = 1.0
    if jp < 0 or state[jp] == open_ + 1:
        return n
    cy = c // pwidth
    jy = jp // pwidth
    steps = max(abs((jp - jy * pwidth) - (c - cy * pwidth)), abs(jy - cy))
    ng = g[c] + steps * unit
    if state[jp] == open_ and ng >= g[jp] - _EPS:
        return n
    return _offer(jp, ng, c, n, open_, pwidth, heur, bufs)


@njit
def _jps(
    free: ByteArray,
    pwidth: int,
    cutting: bool,
    goal: int,
    heur: Heur,
    bufs: Bufs,
    open_: int,
    n: int,
) -> tuple[bool, int]:
    """JPS from the cells on the heap; (goal reached, jump points expanded). Start: parent -1."""
    state, parent, items, pos, _, keys = bufs
    closed = open_ + 1
    expanded = 0
    while n > 0:
        c = _pop(keys, items, pos, n)
        n -= 1
        state[c] = closed
        expanded += 1
        if c == goal:
            return True, expanded
        p = parent[c]
        if p < 0:
            for ddy in range(-1, 2):
                for ddx in range(-1, 2):
                    if ddx != 0 or ddy != 0:
                        n = _jump_relax(
                            free, c, ddx, ddy, pwidth, cutting, goal, heur, bufs, open_, n
                        )
            continue
        cy = c // pwidth
        cx = c - cy * pwidth
        py = p // pwidth
        px = p - py * pwidth
        ddx = int(cx > px) - int(cx < px)
        ddy = int(cy > py) - int(cy < py)
        if ddx != 0 and ddy != 0:
            sx = ddx
            sy = ddy * pwidth
            # natural successors: both straight parts and the diagonal itself
            for ex, ey in ((ddx, 0), (0, ddy), (ddx, ddy)):
                n = _jump_relax(free, c, ex, ey, pwidth, cutting, goal, heur, bufs, open_, n)
            if cutting:
                if free[c - sx] == 0 and free[c - sx + sy] != 0:
                    n = _jump_relax(free, c, -ddx, ddy, pwidth, cutting, goal, heur, bufs, open_, n)
                if free[c - sy] == 0 and free[c + sx - sy] != 0:
                    n = _jump_relax(free, c, ddx, -ddy, pwidth, cutting, goal, heur, bufs, open_, n)
            continue
        n = _jump_relax(free, c, ddx, ddy, pwidth, cutting, goal, heur, bufs, open_, n)
        step = ddx + ddy * pwidth
        for sign in (-1, 1):
            ox = sign if ddx == 0 else 0
            oy = sign if ddy == 0 else 0
            side = ox + oy * pwidth
            if cutting:
                if free[c + side] == 0 and free[c + step + side] != 0:
                    n = _jump_relax(
                        free, c, ddx + ox, ddy + oy, pwidth, cutting, goal, heur, bufs, open_, n
                    )
            elif free[c - step + side] == 0 and free[c + side] != 0:
                n = _jump_relax(free, c, ox, oy, pwidth, cutting, goal, heur, bufs, open_, n)
                n = _jump_relax(
                    free, c, ddx + ox, ddy + oy, pwidth, cutting, goal, heur, bufs, open_, n
                )
    return False, expanded


# -- the octile shortcut ---------------------------------------------------------------------------


@njit
def _walk(free: ByteArray, x: int, step: int, n: int, sx: int, sy: int, cutting: bool) -> int:
    """Cell after ``n`` moves of ``step`` from x, or -1 if one is not allowed (``sx``/``sy``:
    the cells a diagonal passes, 0 for a straight run)."""
    for _ in range(n):
        if free[x + step] == 0:
            return -1
        if sx != 0 and not cutting and (free[x + sx] == 0 or free[x + sy] == 0):
            return -1
        x += step
    return x


@njit
def _direct_bend(free: ByteArray, pwidth: int, s: int, goal: int, cutting: bool) -> int:
    """The bend of a free path as long as the octile distance (diagonal then straight, or the
    other way round), or -1. Nothing on any map is shorter than such a path."""
    sy_ = s // pwidth
    gy_ = goal // pwidth
    dx = (goal - gy_ * pwidth) - (s - sy_ * pwidth)
    dy = gy_ - sy_
    ux = int(dx > 0) - int(dx < 0)
    uy = int(dy > 0) - int(dy < 0)
    diag = min(abs(dx), abs(dy))
    rest = max(abs(dx), abs(dy)) - diag
    dstep = ux + uy * pwidth
    straight = ux if abs(dx) > abs(dy) else uy * pwidth
    bend = _walk(free, s, dstep, diag, ux, uy * pwidth, cutting)
    if bend >= 0 and _walk(free, bend, straight, rest, 0, 0, cutting) >= 0:
        return bend
    bend = _walk(free, s, straight, rest, 0, 0, cutting)
    if bend >= 0 and _walk(free, bend, dstep, diag, ux, uy * pwidth, cutting) >= 0:
        return bend
    return -1


# -- one query -------------------------------------------------------------------------------------


@njit
def static_query(
    free: ByteArray,
    pwidth: int,
    flags: int,
    s: int,
    goal: int,
    lm: FloatArray,
    k: int,
    ibuf: I32Array,
    fbuf: FloatArray,
    gen: int,
) -> tuple[IntArray, float, int]:
    """Shortest path from flat cell s to flat cell goal: ((n, 2) cells (x, y), length, expanded).

    ``flags``: 1 corner cutting allowed, 2 Jump Point Search (else A*). ``ibuf`` (4, cells)
    and ``fbuf`` (3 cells) are the map's buffers; ``gen`` (>= 1, new per query) makes their old
    entries stale. No path: an empty (0, 2) array and length inf.
    """
    if free[s] == 0 or free[goal] == 0:
        return np.empty((0, 2), dtype=np.int64), _INF, 0
    cutting = (flags & 1) != 0
    cells = free.shape[0]
    state = ibuf[0]
    parent = ibuf[1]
    items = ibuf[2]
    pos = ibuf[3]
    g = fbuf[:cells]
    keys = fbuf[cells:]
    pad = 1
    gy = goal // pwidth
    gx = goal - gy * pwidth
    bend = _direct_bend(free, pwidth, s, goal, cutting)
    if bend >= 0:  # a path as long as the octile distance: the shortest, no search needed
        if bend in (s, goal):
            parent[goal] = s
        else:
            parent[goal] = bend
            parent[bend] = s
        sy = s // pwidth
        ax = abs(gx - (s - sy * pwidth))
        ay = abs(gy - sy)
        length = ay + _DIAG * ax if ax < ay else ax + _DIAG * ay
        return trace_path(parent, s, goal, pwidth, pad), length, 0
    # the landmarks that reach the goal; one that reaches only one end: no path
    act = np.empty(k, dtype=np.int64)
    lg = np.empty(k, dtype=np.float64)
    na = 0
    for i in range(k):
        dg = lm[goal * k + i]
        ds = lm[s * k + i]
        if (dg == _INF) != (ds == _INF):
            return np.empty((0, 2), dtype=np.int64), _INF, 0
        if dg != _INF:
            act[na] = i
            lg[na] = dg
            na += 1
    act = act[:na]
    lg = lg[:na]
    open_ = 2 * gen
    state[s] = open_
    g[s] = 0.0
    parent[s] = -1
    heur = (gx, gy, lm, k, act, lg)
    bufs = (state, parent, items, pos, g, keys)
    h = _h(s, pwidth, heur)
    _sift_up(keys, items, pos, 0, h, h, s)
    if flags & 2:
        found, expanded = _jps(free, pwidth, cutting, goal, heur, bufs, open_, 1)
    else:
        found, expanded = _astar(free, pwidth, cutting, goal, heur, bufs, open_, 1)
    if not found:
        return np.empty((0, 2), dtype=np.int64), _INF, expanded
    return trace_path(parent, s, goal, pwidth, pad), g[goal], expanded


# -- landmarks -------------------------------------------------------------------------------------


@njit
def distances_from(
    free: ByteArray,
    pwidth: int,
    cutting: bool,
    src: int,
    out: FloatArray,
    state: I32Array,
    gen: int,
) -> None:
    """Dijkstra from flat cell ``src`` over the whole grid: ``out[c]`` = shortest length, inf
    where unreachable (``out`` is overwritten).

    The queue is three buckets of width 1 (Dial's buckets): a cell in the lowest bucket,
    [k, k + 1), is final, since any other cell of that bucket adds a move of length >= 1; and a
    move from it lands in bucket k + 1 or k + 2, so a ring of three is enough and a bucket's
    cells are settled in any order, each in O(1).
    """
    closed = 2 * gen + 1
    out[:] = _INF
    out[src] = 0.0
    buckets = np.empty((3, 1024), dtype=np.int32)
    sizes = np.zeros(3, dtype=np.int64)
    buckets[0, 0] = src
    sizes[0] = 1
    k = 0
    while sizes[0] + sizes[1] + sizes[2] > 0:
        b = k % 3
        i = 0
        while i < sizes[b]:  # nothing joins bucket b while it is being emptied
            c = buckets[b, i]
            i += 1
            if state[c] == closed:
                continue  # a stale copy: c was settled from a lower bucket
            state[c] = closed
            dc = out[c]
            for dy in range(-1, 2):
                for dx in range(-1, 2):
                    if dx == 0 and dy == 0:
                        continue
                    q = c + dy * pwidth + dx
                    if free[q] == 0 or state[q] == closed:
                        continue
                    if dx != 0 and dy != 0:
                        if not cutting and (free[c + dx] == 0 or free[c + dy * pwidth] == 0):
                            continue
                        nd = dc + _SQRT2
                    else:
                        nd = dc + 1.0
                    if nd < out[q] - _EPS:
                        out[q] = nd
                        to = int(nd) % 3
                        if sizes[to] == buckets.shape[1]:  # full: double every bucket
                            grown = np.empty((3, 2 * buckets.shape[1]), dtype=np.int32)
                            grown[:, : buckets.shape[1]] = buckets
                            buckets = grown
                        buckets[to, sizes[to]] = q
                        sizes[to] += 1
        sizes[b] = 0
        k += 1


def landmark_table(
    free: ByteArray, pwidth: int, cutting: bool, count: int, state: I32Array, gen: int
) -> tuple[FloatArray, int]:
    """Distances from ``count`` landmarks, flat (cells, count), and the next unused ``gen``.

    Landmarks are picked farthest-first inside the map's main component: the first is the
    cell farthest from a seed cell, each next one the cell farthest from all chosen so far, so
    they sit on the rim, where differential bounds are tightest. Cells of other components get
    inf from every landmark (the queries there use the octile bound alone).
    """
    cells = free.shape[0]
    table = np.empty((cells, count), dtype=np.float64)
    if count == 0 or not free.any():
        return table.reshape(-1), gen
    dist = np.empty(cells, dtype=np.float64)
    gen = _main_component(free, pwidth, cutting, dist, state, gen)
    nearest = np.where(np.isfinite(dist), np.inf, -np.inf)  # -inf: outside the component
    src = int(np.argmax(np.where(np.isfinite(dist), dist, -1.0)))
    for i in range(count):
        distances_from(free, pwidth, cutting, src, dist, state, gen)
        gen += 1
        table[:, i] = dist
        nearest = np.minimum(nearest, dist)
        src = int(np.argmax(nearest))
    return table.reshape(-1), gen


_SEED_TRIES = 16  # components tried when looking for the main one (pockets come first often)


def _main_component(
    free: ByteArray, pwidth: int, cutting: bool, dist: FloatArray, state: I32Array, gen: int
) -> int:
    """Fill ``dist`` from a seed in the largest component found (one holding at least half the
    free cells, or the largest of the first few tried); the next unused ``gen``."""
    total = int(np.count_nonzero(free))
    unseen = free.astype(np.bool_)
    best_seed, best_size = -1, -1
    for _ in range(_SEED_TRIES):
        left = np.flatnonzero(unseen)
        if left.size == 0:
            break
        seed = int(left[0])
        distances_from(free, pwidth, cutting, seed, dist, state, gen)
        gen += 1
        reached = np.isfinite(dist)
        size = int(np.count_nonzero(reached))
        if size * 2 >= total:
            return gen
        if size > best_size:
            best_seed, best_size = seed, size
        unseen &= ~reached
    distances_from(free, pwidth, cutting, best_seed, dist, state, gen)
    return gen + 1

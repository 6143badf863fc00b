"""Compiled loops of the occupancy-time field: one multi-source spread over a padded grid.

The field of a group of obstacles that share neighbourhood, rate r = p / q, wall rule and extent
is ``T(c) = min_i a_i + ceil(d_i(c) / r) = ceil(min_i (a_i * p + d_i(c) * q) / p)`` (a_i is an
integer and ceil is monotone). The inner minimum is a shortest path from many sources with start
keys ``a_i * p`` over edges of cost ``q``: a breadth-first search whose FIFO queue is merged with
the sources sorted by key, so every cell is settled once, in order of its key. One pass per group
replaces one distance transform per obstacle.

Grids are padded with a blocked border as wide as the longest offset, so the loops never test
bounds; callers see (H, W) arrays only.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from caplan._jit import njit

__all__ = ["NEVER", "padded_values", "ring_spread", "spread_keys", "spread_min_into", "sweep_keys"]

IntArray = npt.NDArray[np.int64]
BoolGrid = npt.NDArray[np.bool_]
I32Array = npt.NDArray[np.int32]

NEVER = np.int64(2**62)
"""Occupancy time of a cell that is never occupied (and 'unreached' for distances)."""


def padded_values(
    passable: BoolGrid | None, shape: tuple[int, int], pad: int, border: int
) -> IntArray:
    """A flat padded value grid: ``NEVER`` on open cells, ``-1`` on blocked ones, ``border``
    on the border (``-1`` for ``spread_keys``, ``NEVER`` for ``sweep_keys``)."""
    height, width = shape
    out = np.full((height + 2 * pad, width + 2 * pad), border, dtype=np.int64)
    inner = out[pad : pad + height, pad : pad + width]
    if passable is None:
        inner[...] = NEVER
    else:
        inner[...] = np.where(passable, NEVER, np.int64(-1))
    return out.reshape(-1)


@njit
def spread_keys(
    value: IntArray, steps: IntArray, src: IntArray, src_key: IntArray, edge: int, hop_limit: int
) -> IntArray:
    """Least ``key + hops * edge`` from the sources to every open cell, into ``value``.

    ``value`` comes in as ``NEVER`` on open cells and ``-1`` on blocked ones (the border too),
    so one comparison tests both. ``src`` (padded flat indices) must be sorted by ``src_key``;
    ``steps`` are flat index offsets; ``hop_limit`` < 0 means none (a limit only means something
    when all keys are equal: it counts hops from whichever source settled the cell).
    """
    n = value.shape[0]
    queue = np.empty(n, dtype=np.int64)
    head = 0
    tail = 0
    si = 0
    ns = src.shape[0]
    n_steps = steps.shape[0]
    base = src_key[0] if ns > 0 else 0
    while True:
        if head < tail and (si >= ns or value[queue[head]] <= src_key[si]):
            c = queue[head]
            head += 1
            vc = value[c]  # a source may have lowered it since; spreading again is harmless
        elif si < ns:
            c = src[si]
            vc = src_key[si]
            si += 1
            if value[c] <= vc:
                continue  # blocked (-1) or already as good
            value[c] = vc
        else:
            break
        if hop_limit >= 0 and (vc - base) // edge >= hop_limit:
            continue
        vn = vc + edge
        for k in range(n_steps):
            nb = c + steps[k]
            if value[nb] > vn:
                value[nb] = vn
                queue[tail] = nb
                tail += 1
    return value


@njit
def _take_row(a: IntArray, b: IntArray, diagonal: bool, edge: int) -> None:
    """a[x] = min(a[x], b[x+1] + edge) (and b[x], b[x+2] when ``diagonal``); vectorises."""
    n = a.shape[0]
    if diagonal:
        for x in range(n):
            a[x] = min(a[x], min(min(b[x], b[x + 1]), b[x + 2]) + edge)
    else:
        for x in range(n):
            a[x] = min(a[x], b[x + 1] + edge)


@njit
def sweep_keys(
    value: IntArray, pad: int, pwidth: int, height: int, width: int, diagonal: bool, edge: int
) -> IntArray:
    """Two raster passes: ``value`` = least ``key + steps * edge`` for a unit neighbourhood.

    Exact through walls for Moore (``diagonal``) and von Neumann range 1: a least path between
    two cells can be taken monotone in x and y and its moves reordered into those that go
    forward in raster order, then those that go back, without leaving the box the two cells
    span. ``value`` holds the keys at the sources and ``NEVER`` elsewhere, border included (the
    border only feeds ``NEVER + edge``, never a minimum). Each row first takes the row before it
    (independent cells, so the loop vectorises), then runs along itself.
    """
    for y in range(height):
        row = (y + pad) * pwidth + pad
        a = value[row : row + width]
        _take_row(a, value[row - pwidth - 1 : row - pwidth + width + 1], diagonal, edge)
        for x in range(1, width):
            a[x] = min(a[x], a[x - 1] + edge)
    for y in range(height - 1, -1, -1):
        row = (y + pad) * pwidth + pad
        a = value[row : row + width]
        _take_row(a, value[row + pwidth - 1 : row + pwidth + width + 1], diagonal, edge)
        for x in range(width - 2, -1, -1):
            a[x] = min(a[x], a[x + 1] + edge)
    return value


@njit
def spread_min_into(
    value: IntArray,
    pad: int,
    pwidth: int,
    height: int,
    width: int,
    p: int,
    vmax: int,
    field: IntArray,
) -> IntArray:
    """field = min(field, ceil(value / p)) over the unpadded cells with 0 <= value <= vmax."""
    inv = 1.0 / p
    exact_float = vmax < 2**52  # below this the float quotient is off by at most one
    for y in range(height):
        row = (y + pad) * pwidth + pad
        out = y * width
        for x in range(width):
            v = value[row + x]
            if v < 0 or v > vmax:
                continue
            if p == 1:
                t = v
            elif exact_float:
                t = np.int64(v * inv)
                if t * p < v:
                    t += 1
                elif (t - 1) * p >= v:
                    t -= 1
            else:
                t = (v + p - 1) // p
            if t < field[out + x]:
                field[out + x] = t
    return field


@njit
def _ring_cell(
    field: IntArray, owner: I32Array, i: int, t: int, me: int, ahead: IntArray, mine: int
) -> int:
    """Lower field[c] to t (owned by obstacle ``me``); 1 if this obstacle may still matter
    beyond c: it is first here, ties, or the one ahead is not provably as fast (rank)."""
    v = field[i]
    if t < v:
        field[i] = t
        owner[i] = me
        return 1
    if v >= t:
        return 1
    return 1 if ahead[owner[i]] < mine else 0


@njit
def ring_spread(
    field: IntArray,
    owner: I32Array,
    height: int,
    width: int,
    sx: int,
    sy: int,
    appears: int,
    p: int,
    q: int,
    diagonal: bool,
    me: int,
    ahead: IntArray,
    mine: int,
    budget: int,
) -> int:
    """One single-cell obstacle through walls, ring by ring: field = min(field, a + ceil(k / r)).

    Ring k is the square (``diagonal``: Moore) or diamond (von Neumann) at distance k from the
    seed, where the obstacle arrives at ``a + ceil(k q / p)``. The spread ends after a ring
    where every cell is at least one step earlier already, each by an obstacle at least as
    fast in this obstacle's metric (``ahead[owner] >= mine``: ranks of exact rates): past that
    ring those obstacles stay ahead. ``owner`` records who set each cell. Returns the rings
    done, or -1 once more than ``budget`` cells are visited (rings are scattered writes: past a
    point a whole-grid sweep is cheaper; what was written is right and stays).
    """
    visited = 0
    reach = max(sx, width - 1 - sx, sy, height - 1 - sy)
    if not diagonal:
        reach = max(sx, width - 1 - sx) + max(sy, height - 1 - sy)
    for k in range(reach + 1):
        t = appears + (k * q + p - 1) // p
        live = 0
        if diagonal:
            x0 = max(0, sx - k)
            x1 = min(width - 1, sx + k)
            for y in (sy - k, sy + k):
                if 0 <= y < height:
                    row = y * width
                    for x in range(x0, x1 + 1):
                        live |= _ring_cell(field, owner, row + x, t, me, ahead, mine)
                if k == 0:
                    break
            y0 = max(0, sy - k + 1)
            y1 = min(height - 1, sy + k - 1)
            for x in (sx - k, sx + k):
                if k > 0 and 0 <= x < width:
                    for y in range(y0, y1 + 1):
                        live |= _ring_cell(field, owner, y * width + x, t, me, ahead, mine)
        else:
            for dy in range(-k, k + 1):
                y = sy + dy
                if not 0 <= y < height:
                    continue
                dx = k - abs(dy)
                if 0 <= sx - dx < width:
                    live |= _ring_cell(field, owner, y * width + sx - dx, t, me, ahead, mine)
                if dx > 0 and sx + dx < width:
                    live |= _ring_cell(field, owner, y * width + sx + dx, t, me, ahead, mine)
        if live == 0:
            return k + 1
        visited += 8 * k + 1 if diagonal else 4 * k + 1
        if visited > budget:
            return -1
    return reach + 1

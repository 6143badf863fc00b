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

__all__ = [
    "NEVER",
    "front_tiles",
    "padded_values",
    "spread_keys",
    "spread_min_into",
    "sweep_keys",
]

IntArray = npt.NDArray[np.int64]
BoolGrid = npt.NDArray[np.bool_]
FloatArray = npt.NDArray[np.float64]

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
def _hops(dx: int, dy: int, diagonal: bool) -> int:
    return max(dx, dy) if diagonal else dx + dy


@njit
def _tile_max(field: IntArray, width: int, y0: int, y1: int, x0: int, x1: int) -> int:
    top = 0
    for y in range(y0, y1):
        row = y * width
        for x in range(x0, x1):
            v = field[row + x]
            if v > top:
                top = v
    return top


# Tiles are grouped into blocks of this many a side: a block's candidates are a tile's only ones.
_TILES_PER_BLOCK = 8

# Float bounds on exact times: a relative slack far above float64 rounding keeps them safe.
_SLACK = 1e-9


@njit
def _front_candidates(
    xs: IntArray,
    ys: IntArray,
    diagonal: npt.NDArray[np.bool_],
    appears: IntArray,
    per_hop: FloatArray,
    box: tuple[int, int, int, int],
    top: int,
    among: IntArray,
    n_among: int,
    low: FloatArray,
    out: IntArray,
) -> int:
    """The fronts of ``among[:n_among]`` that may set some cell of the box (y0, y1, x0, x1
    inclusive) into ``out``; returns how many. A front is left out when its earliest time in
    the box is no earlier than the latest time of another front there (that one beats it in
    every cell) or than the box's latest value already (``top``). Float bounds with slack."""
    y0, y1, x0, x1 = box
    best = top * (1.0 + _SLACK) + 1.0
    for k in range(n_among):
        i = among[k]
        sx = xs[i]
        sy = ys[i]
        near = _hops(max(max(x0 - sx, sx - x1), 0), max(max(y0 - sy, sy - y1), 0), diagonal[i])
        far = _hops(max(abs(sx - x0), abs(sx - x1)), max(abs(sy - y0), abs(sy - y1)), diagonal[i])
        # ceil(d q / p) lies in [d q / p, d q / p + 1).
        low[k] = (appears[i] + near * per_hop[i]) * (1.0 - _SLACK) - 1.0
        best = min(best, (appears[i] + far * per_hop[i]) * (1.0 + _SLACK) + 1.0)
    kept = 0
    for k in range(n_among):
        if low[k] < best:
            out[kept] = among[k]
            kept += 1
    return kept


@njit
def _front_into_tile(
    field: IntArray,
    width: int,
    box: tuple[int, int, int, int],
    sx: int,
    sy: int,
    diagonal: bool,
    appears: int,
    p: int,
    q: int,
    times: IntArray,
) -> None:
    """field = min(field, appears + ceil(d q / p)) over the box (y0, y1, x0, x1 exclusive);
    ``times[d]`` holds that value when it is not empty (a gather instead of a division)."""
    y0, y1, x0, x1 = box
    tabled = times.shape[0] > 0
    for y in range(y0, y1):
        dy = abs(y - sy)
        row = y * width
        for x in range(x0, x1):
            d = _hops(abs(x - sx), dy, diagonal)
            t = times[d] if tabled else appears + (d * q + p - 1) // p
            if t < field[row + x]:
                field[row + x] = t


@njit
def front_tiles(
    field: IntArray,
    height: int,
    width: int,
    xs: IntArray,
    ys: IntArray,
    diagonal: npt.NDArray[np.bool_],
    appears: IntArray,
    p: IntArray,
    q: IntArray,
    table: IntArray,
    tile: int,
) -> IntArray:
    """field = min(field, a_i + ceil(d_i / r_i)) for single-cell fronts through walls.

    Front i starts at (xs[i], ys[i]); d_i is the Chebyshev distance (``diagonal``: unit Moore)
    or the Manhattan one (unit von Neumann): through walls the hop count has this closed form.
    The grid is cut into square tiles; in each, a front is evaluated cell by cell only if its
    earliest time in the tile can be earlier than another front's latest time there and than
    the latest value already in the tile. Every other front is beaten (or tied) in every cell of
    the tile by one that is evaluated, so the minimum is exact. Blocks of tiles are screened the
    same way first: what cannot matter in a block cannot matter in any tile of it. ``table``
    (fronts x hops) holds a_i + ceil(d q_i / p_i) when small; with no columns the kernel divides.
    """
    n = xs.shape[0]
    low = np.empty(n, dtype=np.float64)
    every = np.arange(n)
    coarse = np.empty(n, dtype=np.int64)  # candidates of the block of tiles
    fine = np.empty(n, dtype=np.int64)  # candidates of one tile
    per_hop = q.astype(np.float64) / p.astype(np.float64)
    block = tile * _TILES_PER_BLOCK
    for by0 in range(0, height, block):
        by1 = min(height, by0 + block)
        for bx0 in range(0, width, block):
            bx1 = min(width, bx0 + block)
            top = _tile_max(field, width, by0, by1, bx0, bx1)
            box = (by0, by1 - 1, bx0, bx1 - 1)
            m = _front_candidates(
                xs, ys, diagonal, appears, per_hop, box, top, every, n, low, coarse
            )
            for y0 in range(by0, by1, tile):
                y1 = min(by1, y0 + tile)
                for x0 in range(bx0, bx1, tile):
                    x1 = min(bx1, x0 + tile)
                    top = _tile_max(field, width, y0, y1, x0, x1)
                    box = (y0, y1 - 1, x0, x1 - 1)
                    k = _front_candidates(
                        xs, ys, diagonal, appears, per_hop, box, top, coarse, m, low, fine
                    )
                    for c in range(k):
                        i = fine[c]
                        _front_into_tile(
                            field,
                            width,
                            (y0, y1, x0, x1),
                            xs[i],
                            ys[i],
                            diagonal[i],
                            appears[i],
                            p[i],
                            q[i],
                            table[i],
                        )
    return field

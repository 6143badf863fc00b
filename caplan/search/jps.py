"""Jump Point Search: exact A* on a static 8-connected grid with octile costs, far fewer pops.

A cell is free when ``occ[c] > horizon`` (the predicted map of the frozen search, or a static
map with T = 0 on walls). JPS expands only jump points: from each one it runs straight or
diagonally until it meets a cell with a *forced* neighbour, one that no path of equal length
avoiding the current cell reaches. Which neighbours are forced depends on the corner rule:

* corner cutting allowed (a diagonal needs only its target free): moving straight, a blocked
  side cell with a free cell diagonally ahead of it; moving diagonally, a blocked cell behind a
  side with a free cell beyond it (Harabor & Grastien's original rules);
* corner cutting forbidden (a diagonal needs both cells it passes free): arriving diagonally
  means both those cells are free, so diagonals force nothing; moving straight, a blocked cell
  diagonally behind with a free cell beside forces that side cell and the diagonal past it.

A diagonal run also stops where either of its straight runs would find a jump point, and a straight
run stops after ``_MAX_RUN`` cells (open grids would otherwise cost a scan per row). Paths come
back one cell per step, interpolated between jump points; their length equals A*'s.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from caplan._jit import njit
from caplan.search.astar import heap_push, heuristic_at, settle_next

__all__ = ["direct_corner", "jps_cells"]

IntArray = npt.NDArray[np.int64]
I32Array = npt.NDArray[np.int32]
FloatArray = npt.NDArray[np.float64]

_SQRT2 = math.sqrt(2.0)
# A straight run stops after this many cells as if it had met a jump point. Stopping early is
# always exact (the stop is expanded with the same direction, so the run goes on from there);
# it bounds the work of a diagonal run across open space, which otherwise scans every row.
_MAX_RUN = 64


@njit
def _jump_straight(
    occ: IntArray, c: int, step: int, side: int, horizon: int, cutting: bool, goal: int
) -> int:
    """From c along ``step`` (straight; ``side`` is perpendicular to it): a jump point or -1."""
    x = c
    run = 0
    while True:
        x += step
        if occ[x] <= horizon:
            return -1
        run += 1
        if x == goal or run >= _MAX_RUN:
            return x
        if cutting:
            if (
                occ[x + side] <= horizon < occ[x + step + side]
                or occ[x - side] <= horizon < occ[x + step - side]
            ):
                return x
        elif (
            occ[x - step + side] <= horizon < occ[x + side]
            or occ[x - step - side] <= horizon < occ[x - side]
        ):
            return x


@njit
def _jump_diagonal(
    occ: IntArray, c: int, sx: int, sy: int, horizon: int, cutting: bool, goal: int
) -> int:
    """From c along ``sx + sy`` (sx = +-1, sy = +-pwidth): a jump point or -1."""
    x = c
    step = sx + sy
    while True:
        if occ[x + step] <= horizon:
            return -1
        if not cutting and (occ[x + sx] <= horizon or occ[x + sy] <= horizon):
            return -1
        x += step
        if x == goal:
            return x
        if cutting and (
            occ[x - sx] <= horizon < occ[x - sx + sy] or occ[x - sy] <= horizon < occ[x + sx - sy]
        ):
            return x
        if (
            _jump_straight(occ, x, sx, sy, horizon, cutting, goal) >= 0
            or _jump_straight(occ, x, sy, sx, horizon, cutting, goal) >= 0
        ):
            return x


@njit
def _relax(
    occ: IntArray,
    c: int,
    ddx: int,
    ddy: int,
    pwidth: int,
    pad: int,
    width: int,
    horizon: int,
    cutting: bool,
    goal: int,
    hkind: int,
    hscale: float,
    harr: FloatArray,
    gx: int,
    gy: int,
    gen: int,
    seen: I32Array,
    done: I32Array,
    g: FloatArray,
    parent: I32Array,
    k1: FloatArray,
    k2: FloatArray,
    items: IntArray,
    meta: IntArray,
) -> None:
    sx = ddx
    sy = ddy * pwidth
    if ddx != 0 and ddy != 0:
        jp = _jump_diagonal(occ, c, sx, sy, horizon, cutting, goal)
        unit = _SQRT2
    elif ddx != 0:
        jp = _jump_straight(occ, c, sx, pwidth, horizon, cutting, goal)
        unit = 1.0
    else:
        jp = _jump_straight(occ, c, sy, 1, horizon, cutting, goal)
        unit = 1.0
    if jp < 0 or done[jp] == gen:
        return
    cy = c // pwidth
    jy = jp // pwidth
    jx = jp - jy * pwidth
    n = max(abs(jx - (c - cy * pwidth)), abs(jy - cy))
    ng = g[c] + n * unit
    if seen[jp] != gen or ng < g[jp] - 1e-12:
        seen[jp] = gen
        g[jp] = ng
        parent[jp] = c
        h = heuristic_at(hkind, hscale, harr, width, jx - pad, jy - pad, gx, gy)
        heap_push(k1, k2, items, meta, ng + h, h, jp)


@njit
def jps_cells(
    occ: IntArray,
    pwidth: int,
    pad: int,
    width: int,
    cutting: bool,
    hkind: int,
    hscale: float,
    harr: FloatArray,
    gx: int,
    gy: int,
    horizon: int,
    goal: int,
    gen: int,
    seen: I32Array,
    done: I32Array,
    g: FloatArray,
    parent: I32Array,
    k1: FloatArray,
    k2: FloatArray,
    items: IntArray,
    meta: IntArray,
    budget: int,
) -> int:
    """JPS from the cells on the heap; returns 0 paused, 1 found, 2 exhausted (as astar_cells).

    ``parent`` links jump points; the start has parent -1.
    """
    for _ in range(budget):
        c = settle_next(k1, k2, items, meta, done, gen)
        if c < 0:
            return 2
        if c == goal:
            meta[2] = c
            return 1
        p = parent[c]
        if p < 0:
            for ddy in range(-1, 2):
                for ddx in range(-1, 2):
                    if ddx != 0 or ddy != 0:
                        _relax(
                            occ,
                            c,
                            ddx,
                            ddy,
                            pwidth,
                            pad,
                            width,
                            horizon,
                            cutting,
                            goal,
                            hkind,
                            hscale,
                            harr,
                            gx,
                            gy,
                            gen,
                            seen,
                            done,
                            g,
                            parent,
                            k1,
                            k2,
                            items,
                            meta,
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
            _relax(
                occ,
                c,
                ddx,
                0,
                pwidth,
                pad,
                width,
                horizon,
                cutting,
                goal,
                hkind,
                hscale,
                harr,
                gx,
                gy,
                gen,
                seen,
                done,
                g,
                parent,
                k1,
                k2,
                items,
                meta,
            )
            _relax(
                occ,
                c,
                0,
                ddy,
                pwidth,
                pad,
                width,
                horizon,
                cutting,
                goal,
                hkind,
                hscale,
                harr,
                gx,
                gy,
                gen,
                seen,
                done,
                g,
                parent,
                k1,
                k2,
                items,
                meta,
            )
            _relax(
                occ,
                c,
                ddx,
                ddy,
                pwidth,
                pad,
                width,
                horizon,
                cutting,
                goal,
                hkind,
                hscale,
                harr,
                gx,
                gy,
                gen,
                seen,
                done,
                g,
                parent,
                k1,
                k2,
                items,
                meta,
            )
            if cutting:
                if occ[c - sx] <= horizon < occ[c - sx + sy]:
                    _relax(
                        occ,
                        c,
                        -ddx,
                        ddy,
                        pwidth,
                        pad,
                        width,
                        horizon,
                        cutting,
                        goal,
                        hkind,
                        hscale,
                        harr,
                        gx,
                        gy,
                        gen,
                        seen,
                        done,
                        g,
                        parent,
                        k1,
                        k2,
                        items,
                        meta,
                    )
                if occ[c - sy] <= horizon < occ[c + sx - sy]:
                    _relax(
                        occ,
                        c,
                        ddx,
                        -ddy,
                        pwidth,
                        pad,
                        width,
                        horizon,
                        cutting,
                        goal,
                        hkind,
                        hscale,
                        harr,
                        gx,
                        gy,
                        gen,
                        seen,
                        done,
                        g,
                        parent,
                        k1,
                        k2,
                        items,
                        meta,
                    )
            continue
        _relax(
            occ,
            c,
            ddx,
            ddy,
            pwidth,
            pad,
            width,
            horizon,
            cutting,
            goal,
            hkind,
            hscale,
            harr,
            gx,
            gy,
            gen,
            seen,
            done,
            g,
            parent,
            k1,
            k2,
            items,
            meta,
        )
        step = ddx + ddy * pwidth
        for sign in (-1, 1):
            # the two sides, as (dx, dy) and as a flat offset
            ox = sign if ddx == 0 else 0
            oy = sign if ddy == 0 else 0
            side = ox + oy * pwidth
            if cutting:
                if occ[c + side] <= horizon < occ[c + step + side]:
                    _relax(
                        occ,
                        c,
                        ddx + ox,
                        ddy + oy,
                        pwidth,
                        pad,
                        width,
                        horizon,
                        cutting,
                        goal,
                        hkind,
                        hscale,
                        harr,
                        gx,
                        gy,
                        gen,
                        seen,
                        done,
                        g,
                        parent,
                        k1,
                        k2,
                        items,
                        meta,
                    )
            elif occ[c - step + side] <= horizon < occ[c + side]:
                _relax(
                    occ,
                    c,
                    ox,
                    oy,
                    pwidth,
                    pad,
                    width,
                    horizon,
                    cutting,
                    goal,
                    hkind,
                    hscale,
                    harr,
                    gx,
                    gy,
                    gen,
                    seen,
                    done,
                    g,
                    parent,
                    k1,
                    k2,
                    items,
                    meta,
                )
                _relax(
                    occ,
                    c,
                    ddx + ox,
                    ddy + oy,
                    pwidth,
                    pad,
                    width,
                    horizon,
                    cutting,
                    goal,
                    hkind,
                    hscale,
                    harr,
                    gx,
                    gy,
                    gen,
                    seen,
                    done,
                    g,
                    parent,
                    k1,
                    k2,
                    items,
                    meta,
                )
    return 0 if meta[0] > 0 else 2  # the budget is spent: paused, or nothing left


@njit
def _walk(
    occ: IntArray, x: int, step: int, n: int, sx: int, sy: int, horizon: int, cutting: bool
) -> int:
    """Cell reached after ``n`` moves of ``step`` from x, or -1 if one is not allowed.

    ``sx``/``sy`` are the two cells a diagonal passes (0 for a straight step)."""
    for _ in range(n):
        if occ[x + step] <= horizon:
            return -1
        if sx != 0 and not cutting and (occ[x + sx] <= horizon or occ[x + sy] <= horizon):
            return -1
        x += step
    return x


@njit
def direct_corner(
    occ: IntArray, pwidth: int, s: int, goal: int, horizon: int, cutting: bool
) -> int:
    """The bend of a free path as long as the octile distance (diagonal run then straight run,
    or the other way round), or -1. Such a path is shortest: nothing is shorter on any map."""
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
    # Diagonal first, then straight.
    bend = _walk(occ, s, dstep, diag, ux, uy * pwidth, horizon, cutting)
    if bend >= 0 and _walk(occ, bend, straight, rest, 0, 0, horizon, cutting) >= 0:
        return bend
    bend = _walk(occ, s, straight, rest, 0, 0, horizon, cutting)
    if bend >= 0 and _walk(occ, bend, dstep, diag, ux, uy * pwidth, horizon, cutting) >= 0:
        return bend
    return -1

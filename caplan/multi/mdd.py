"""Multi-valued decision diagrams: every (cell, time) on some cheapest path of one agent.

CBS uses them to tell a conflict's kind (Boyarski et al., IJCAI 2015): a conflict is cardinal
for an agent when every cheapest path of that agent passes through it, which is when the
diagram has that one cell at that time (both cells of the move, for a swap).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from caplan._jit import JIT_ENABLED, njit
from caplan.multi.reservations import INF, TIME_SPAN, Reservations
from caplan.multi.space import Space

__all__ = ["build_mdd", "mdd_singletons", "successors"]


def successors(space: Space, table: Reservations, c: int, t: int) -> list[int]:
    """Cells the agent may stand on at ``t + 1`` coming from ``c`` at ``t`` (waiting included)."""
    out = []
    t1 = t + 1
    if space.free_at(c, t1) and not table.vertex_reserved(c, t1):
        out.append(c)
    for k, step in enumerate(space.steps):
        q = c + step
        if (
            space.move_ok(c, k, t1)
            and not table.vertex_reserved(q, t1)
            and not table.swap_blocked(c, q, t)
        ):
            out.append(q)
    return out


def build_mdd(
    space: Space,
    table: Reservations,
    start: int,
    goals: Sequence[int],
    heuristic: Sequence[int],
    *,
    stay: bool,
    t0: int,
    arrival: int,
) -> list[frozenset[int]]:
    """Level ``t - t0`` holds the cells at ``t`` on some path arriving at ``arrival``.

    Forward from the start, keeping cells from which a goal is still reachable in time
    (``t + h <= arrival``), then backward from the goals that can be arrived at ``arrival``.
    """
    goal_set = set(goals)
    forward: list[set[int]] = [{start}]
    for t in range(t0, arrival):
        level = set()
        for c in forward[-1]:
            if not stay and c in goal_set:
                continue  # with leave the agent would already be gone
            for q in successors(space, table, c, t):
                if t + 1 + heuristic[q] <= arrival:
                    level.add(q)
        forward.append(level)
    last = {c for c in forward[-1] if c in goal_set and (not stay or table.can_stay(c, arrival))}
    backward: list[frozenset[int]] = [frozenset(last)]
    for i in range(len(forward) - 2, -1, -1):
        t = t0 + i
        after = backward[-1]
        keep = frozenset(
            c
            for c in forward[i]
            if (stay or c not in goal_set)
            and any(q in after for q in successors(space, table, c, t))
        )
        backward.append(keep)
    backward.reverse()
    return backward


def mdd_singletons(
    space: Space,
    table: Reservations,
    start: int,
    goals: Sequence[int],
    heuristic: npt.NDArray[np.int64],
    *,
    stay: bool,
    t0: int,
    arrival: int,
) -> npt.NDArray[np.int64]:
    """Per level of ``build_mdd``: its one cell when it holds exactly one, else -1.

    That is all CBS asks of a diagram; compiled when the reservations pack, else taken from
    ``build_mdd`` (the twin the tests hold it equal to).
    """
    packed = table.packed(space.occ.shape[0]) if JIT_ENABLED else None
    if packed is None or arrival >= TIME_SPAN - 2 or t0 < 0:
        levels = build_mdd(
            space,
            table,
            start,
            goals,
            [int(v) for v in heuristic],
            stay=stay,
            t0=t0,
            arrival=arrival,
        )
        return np.array([next(iter(lv)) if len(lv) == 1 else -1 for lv in levels], np.int64)
    return _singletons(
        space.occ,
        np.asarray(space.steps, dtype=np.int64),
        np.asarray(space.side_a, dtype=np.int64),
        np.asarray(space.side_b, dtype=np.int64),
        np.asarray(space.check, dtype=np.bool_),
        heuristic,
        np.unique(np.asarray(goals, dtype=np.int64)),
        packed.vertex,
        packed.edge,
        packed.edge_to,
        packed.stay,
        start,
        t0,
        arrival,
        stay,
    )


@njit
def _has(keys: npt.NDArray[np.int64], key: int) -> bool:
    lo = 0
    hi = keys.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if keys[mid] < key:
            lo = mid + 1
        else:
            hi = mid
    return bool(lo < keys.shape[0] and keys[lo] == key)


@njit
def _step_ok(
    occ: npt.NDArray[np.int64],
    steps: npt.NDArray[np.int64],
    side_a: npt.NDArray[np.int64],
    side_b: npt.NDArray[np.int64],
    check: npt.NDArray[np.bool_],
    vertex: npt.NDArray[np.int64],
    edge: npt.NDArray[np.int64],
    edge_to: npt.NDArray[np.int64],
    stay_at: npt.NDArray[np.int64],
    c: int,
    k: int,
    t: int,
) -> int:
    """The cell reached from ``c`` at ``t`` by move ``k`` (-1: a wait), or -2 if not allowed."""
    t1 = t + 1
    q = c if k < 0 else c + steps[k]
    if t1 >= occ[q] or stay_at[q] <= t1 or _has(vertex, q * TIME_SPAN + t1):
        return -2
    if k >= 0:
        if check[k] and (t1 >= occ[c + side_a[k]] or t1 >= occ[c + side_b[k]]):
            return -2
        key = q * TIME_SPAN + t
        lo = 0
        hi = edge.shape[0]
        while lo < hi:
            mid = (lo + hi) >> 1
            if edge[mid] < key:
                lo = mid + 1
            else:
                hi = mid
        while lo < edge.shape[0] and edge[lo] == key:
            if edge_to[lo] == c:
                return -2
            lo += 1
    return q


@njit
def _singletons(
    occ: npt.NDArray[np.int64],
    steps: npt.NDArray[np.int64],
    side_a: npt.NDArray[np.int64],
    side_b: npt.NDArray[np.int64],
    check: npt.NDArray[np.bool_],
    h: npt.NDArray[np.int64],
    goals: npt.NDArray[np.int64],
    vertex: npt.NDArray[np.int64],
    edge: npt.NDArray[np.int64],
    edge_to: npt.NDArray[np.int64],
    stay_at: npt.NDArray[np.int64],
    start: int,
    t0: int,
    arrival: int,
    stay: bool,
) -> npt.NDArray[np.int64]:
    levels = arrival - t0
    offsets = np.zeros(levels + 2, dtype=np.int64)
    cells = np.empty(1024, dtype=np.int64)
    seen = np.full(occ.shape[0], -1, dtype=np.int64)  # the last level a cell was added to
    cells[0] = start
    offsets[1] = 1
    n = 1
    for lvl in range(levels):  # forward: cells from which a goal is still reachable in time
        t = t0 + lvl
        for i in range(offsets[lvl], offsets[lvl + 1]):
            c = cells[i]
            if not stay and _has(goals, c):
                continue  # with leave the agent would already be gone
            for k in range(-1, steps.shape[0]):
                q = _step_ok(
                    occ, steps, side_a, side_b, check, vertex, edge, edge_to, stay_at, c, k, t
                )
                if q < 0 or t + 1 + h[q] > arrival or seen[q] == lvl + 1:
                    continue
                seen[q] = lvl + 1
                if n == cells.shape[0]:
                    bigger = np.empty(2 * n, dtype=np.int64)
                    bigger[:n] = cells
                    cells = bigger
                cells[n] = q
                n += 1
        offsets[lvl + 2] = n
    only = np.full(levels + 1, -1, dtype=np.int64)
    keep = np.full(occ.shape[0], -1, dtype=np.int64)  # the level a cell is kept at
    width = 0
    for i in range(offsets[levels], offsets[levels + 1]):  # the goals it can arrive on
        c = cells[i]
        if not _has(goals, c):
            continue
        if stay:
            if stay_at[c] < INF:
                continue
            lo = 0
            hi = vertex.shape[0]
            while lo < hi:
                mid = (lo + hi) >> 1
                if vertex[mid] < c * TIME_SPAN + arrival:
                    lo = mid + 1
                else:
                    hi = mid
            if lo < vertex.shape[0] and vertex[lo] < (c + 1) * TIME_SPAN:
                continue
        keep[c] = levels
        width += 1
        only[levels] = c
    if width != 1:
        only[levels] = -1
    for lvl in range(levels - 1, -1, -1):  # backward: cells with a successor kept
        t = t0 + lvl
        width = 0
        for i in range(offsets[lvl], offsets[lvl + 1]):
            c = cells[i]
            if not stay and _has(goals, c):
                continue
            kept = False
            for k in range(-1, steps.shape[0]):
                q = _step_ok(
                    occ, steps, side_a, side_b, check, vertex, edge, edge_to, stay_at, c, k, t
                )
                if q >= 0 and keep[q] == lvl + 1:
                    kept = True
                    break
            if not kept:
                continue
            width += 1
            only[lvl] = c
            # marked once the level is done: until then keep[] must still say level lvl + 1
            cells[i] = -1 - c
        for i in range(offsets[lvl], offsets[lvl + 1]):
            if cells[i] < 0:
                cells[i] = -1 - cells[i]
                keep[cells[i]] = lvl
        if width != 1:
            only[lvl] = -1
    return only

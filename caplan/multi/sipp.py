"""Safe-interval path planning (Phillips and Likhachev, ICRA 2011) among hazards and agents.

A state is a cell and one of its safe intervals (``caplan.multi.reservations``); its value is
the earliest time the agent can stand there. Arriving earlier in an interval is never worse,
since the agent may wait until any later time of it, so one number per state is enough and
A* on these states gives the earliest arrival, waits included.

From a state ``(c, [lo, hi])`` reached at ``t`` the agent may leave at any ``d`` in
``[t, hi]`` and arrive at ``d + 1``. A move to ``q`` lands in each safe interval of ``q`` that
meets ``[t + 1, hi + 1]``, at the earliest time there that also keeps the side cells of a unit
diagonal free (hazards only: other agents never count for the corner rule) and does not swap
with a reserved move.

Goals: with ``stay`` the agent must be able to stay on the goal for ever from its arrival (no
reservation on it at or after that time; hazards bind only until the arrival), and may pass
over the goal before; with ``leave`` the first goal it stands on is its exit.
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from caplan._jit import JIT_ENABLED
from caplan.multi import _sipp_jit as jit
from caplan.multi.reservations import INF, TIME_SPAN, Reservations
from caplan.multi.space import Space

__all__ = ["SippResult", "Workspace", "sipp", "sipp_reference"]

Workspace = jit.Workspace
_CLOCK_EVERY = 512  # expansions between deadline checks (pure Python)
_PAUSE_EVERY = 8192  # expansions between deadline checks (compiled)


@dataclass(frozen=True)
class SippResult:
    path: list[int] | None  # flat cells at t0, t0 + 1, ..., the arrival
    arrival: int | None
    expanded: int
    cut: bool  # stopped by the deadline or the expansion budget, not by the search space


def sipp(
    space: Space,
    start: int,
    goals: Sequence[int],
    reservations: Reservations,
    *,
    stay: bool,
    t0: int = 0,
    max_time: int = 10_000,
    heuristic: Sequence[int] | npt.NDArray[np.int64] | None = None,
    deadline: float | None = None,
    max_expansions: int | None = None,
    workspace: jit.Workspace | None = None,
) -> SippResult:
    """The earliest arrival from ``start`` (at ``t0``) on any of ``goals``; ``path=None`` if none.

    ``heuristic`` is a consistent lower bound on the steps left per flat cell (default
    ``space.distances(goals, t0)``); arrivals never pass ``max_time``. Runs compiled
    (``caplan.multi._sipp_jit``) unless numba is off or a time is too large to pack; then
    ``sipp_reference``, the same search in Python, which gives the same answer.
    ``workspace``: arrays to reuse from one search to the next (one per thread).
    """
    table = reservations.packed(space.occ.shape[0]) if JIT_ENABLED else None
    if table is None or not 0 <= t0 < TIME_SPAN or max_time >= TIME_SPAN - 2:
        h_list = None if heuristic is None else [int(v) for v in heuristic]
        return sipp_reference(
            space,
            start,
            goals,
            reservations,
            stay=stay,
            t0=t0,
            max_time=max_time,
            heuristic=h_list,
            deadline=deadline,
            max_expansions=max_expansions,
        )
    if heuristic is None:
        h = space.distance_array(goals, t0)
    else:
        h = np.asarray(heuristic, dtype=np.int64)
    ws = workspace if workspace is not None else jit.Workspace()
    ws.begin(table.vertex.shape[0] + space.occ.shape[0])
    arrays = ws.arrays_of(space)
    targets = np.array(sorted(set(goals)), dtype=np.int64)
    budget = -1 if max_expansions is None else max_expansions
    pause = _PAUSE_EVERY if deadline is not None else INF
    fresh = True
    while True:
        code = jit.run_search(
            ws, arrays, h, targets, table, start, t0, max_time, stay, budget, pause, fresh
        )
        if code != jit.PAUSED:
            break
        if deadline is not None and time.monotonic() > deadline:
            return SippResult(None, None, ws.expanded, True)
        fresh = False
        pause += _PAUSE_EVERY
    if code == jit.FOUND:
        path = jit.trace_path(ws)
        return SippResult(path, t0 + len(path) - 1, ws.expanded, False)
    return SippResult(None, None, ws.expanded, ws.cut)


def sipp_reference(
    space: Space,
    start: int,
    goals: Sequence[int],
    reservations: Reservations,
    *,
    stay: bool,
    t0: int = 0,
    max_time: int = 10_000,
    heuristic: Sequence[int] | None = None,
    deadline: float | None = None,
    max_expansions: int | None = None,
) -> SippResult:
    """``sipp`` in pure Python: the compiled search's twin, and its stand-in without numba."""
    occ = space.occ_list
    h = heuristic if heuristic is not None else space.distances(goals, t0)
    goal_set = set(goals)
    start_iv = reservations.interval_at(start, t0, occ[start])
    if start_iv is None or h[start] >= INF:
        return SippResult(None, None, 0, False)
    # States: parallel lists; a state's key is (cell, lo of its interval).
    cell_of = [start]
    time_of = [t0]
    lo_of = [start_iv[0]]
    hi_of = [start_iv[1]]
    parent = [-1]
    best = {(start, start_iv[0]): t0}
    heap = [(t0 + h[start], -t0, 0)]
    steps, check, side_a, side_b = space.steps, space.check, space.side_a, space.side_b
    swap = reservations.swap_blocked
    times_of, stays = reservations.raw()
    expanded = 0
    while heap:
        _, neg_t, s = heapq.heappop(heap)
        c, t = cell_of[s], -neg_t
        if best[(c, lo_of[s])] < t:
            continue  # a stale entry: the state was reached earlier since
        if c in goal_set and (not stay or reservations.can_stay(c, t)):
            return SippResult(_trace(s, cell_of, time_of, parent), t, expanded, False)
        expanded += 1
        if max_expansions is not None and expanded > max_expansions:
            return SippResult(None, None, expanded, True)
        if deadline is not None and expanded % _CLOCK_EVERY == 0 and time.monotonic() > deadline:
            return SippResult(None, None, expanded, True)
        last_departure = hi_of[s]
        for k in range(len(steps)):
            q = c + steps[k]
            occ_q = occ[q]
            # the latest arrival: before the cell burns, within the wait here and max_time
            upper = last_departure + 1
            if max_time < upper:
                upper = max_time
            if occ_q - 1 < upper:
                upper = occ_q - 1
            if check[k]:
                side = min(occ[c + side_a[k]], occ[c + side_b[k]]) - 1
                if side < upper:
                    upper = side
            if upper <= t or h[q] >= INF:
                continue
            if not times_of.get(q) and q not in stays:
                # no reservation on q (the common case): its one interval is [0, T(q))
                found = [(0, occ_q - 1, t + 1)]
            else:
                found = list(reservations.intervals_between(q, t + 1, upper, occ_q))
            for lo, hi, a in found:
                end = upper if upper < hi else hi
                while a <= end and swap(c, q, a - 1):
                    a += 1
                if a > end:
                    continue
                key = (q, lo)
                if best.get(key, INF) <= a:
                    continue
                best[key] = a
                cell_of.append(q)
                time_of.append(a)
                lo_of.append(lo)
                hi_of.append(hi)
                parent.append(s)
                heapq.heappush(heap, (a + h[q], -a, len(cell_of) - 1))
    return SippResult(None, None, expanded, False)


def _trace(s: int, cell_of: list[int], time_of: list[int], parent: list[int]) -> list[int]:
    """One cell per time step: each link waits on the parent's cell, then moves."""
    out: list[int] = []
    while s >= 0:
        p = parent[s]
        if p < 0:
            out.append(cell_of[s])
            break
        out.append(cell_of[s])
        out.extend([cell_of[p]] * (time_of[s] - time_of[p] - 1))
        s = p
    out.reverse()
    return out

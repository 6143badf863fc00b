"""The compiled safe-interval search: ``caplan.multi.sipp`` on packed reservations.

The same search as the pure-Python ``sipp`` (which stays as its twin, held equal by the
tests): states created in the same order, popped in the same order (least ``t + h``, then the
latest ``t``, then the oldest state), so it returns the same path, arrival and expansion count.

Reservations come as ``caplan.multi.reservations.Packed`` arrays. A cell ``q``'s reserved
times are the keys ``q * TIME_SPAN + t`` of the sorted array ``vertex``; its safe intervals lie
between consecutive reserved times, and interval ``j`` (the one just below key ``j``, or after
the cell's last key) is named ``j + q``: unique over the space, dense, a plain array index.

The search can stop after a number of expansions and go on later from where it stopped
(``Workspace`` holds everything), so the caller can look at its clock in between (compiled code
does not read the clock) or give it more room. The hot loop is one function with its helpers
written out inline: a call that passes arrays costs two atomic reference counts per array,
which was most of the time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from caplan._jit import njit
from caplan.multi.reservations import INF, TIME_SPAN, Packed
from caplan.multi.space import Space

__all__ = [
    "FOUND",
    "GROW",
    "NONE",
    "PAUSED",
    "Workspace",
    "run_search",
    "space_arrays",
    "trace_path",
]

IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

NONE = 0  # no path: the search space is exhausted, or the budget ran out (``Workspace.cut``)
FOUND = 1
PAUSED = 2  # the expansions asked for are done: call again to go on
GROW = 3  # the state arrays may overflow on the next expansion: grow them, call again

# Indices into Workspace.scalars.
_N_STATES, _HEAP_SIZE, _EXPANDED, _GOAL, _STAMP, _CUT = range(6)
# Columns of Workspace.states.
_CELL, _TIME, _HI, _NAME, _PARENT, _PRIORITY = range(6)
_START_CAPACITY = 1024
_LOW32 = 0xFFFFFFFF


@dataclass
class Workspace:
    """The search's arrays, kept between calls (a planner reuses one for all its searches).

    ``states``: one row per state (cell, time, last time of its interval, interval name,
    parent, heap priority); ``heap``: state rows; ``best``: per interval name, the search's
    stamp (high 32 bits) and the best arrival (low 32 bits), so a new search needs no reset.
    """

    scalars: IntArray = field(default_factory=lambda: np.zeros(6, dtype=np.int64))
    states: IntArray = field(default_factory=lambda: np.empty((_START_CAPACITY, 6), np.int64))
    heap: IntArray = field(default_factory=lambda: np.empty(_START_CAPACITY, np.int64))
    best: IntArray = field(default_factory=lambda: np.zeros(0, np.int64))
    space: Space | None = None  # the space ``arrays`` were made for
    arrays: tuple[IntArray, IntArray, IntArray, IntArray, BoolArray] | None = None

    def arrays_of(self, space: Space) -> tuple[IntArray, IntArray, IntArray, IntArray, BoolArray]:
        """``space_arrays(space)``, made once per space."""
        if self.arrays is None or self.space is not space:
            self.space, self.arrays = space, space_arrays(space)
        return self.arrays

    def begin(self, intervals: int) -> None:
        """A new search over ``intervals`` interval names: forget the last one's bests."""
        if self.best.shape[0] < intervals or self.scalars[_STAMP] >= 2**30:
            self.best = np.zeros(max(intervals, 2 * self.best.shape[0]), dtype=np.int64)
            self.scalars[_STAMP] = 0
        self.scalars[_STAMP] += 1
        self.scalars[_N_STATES] = 0
        self.scalars[_HEAP_SIZE] = 0
        self.scalars[_EXPANDED] = 0
        self.scalars[_GOAL] = -1
        self.scalars[_CUT] = 0

    def grow(self, room: int) -> None:
        """Room for at least ``room`` states."""
        size = max(room, 2 * self.states.shape[0])
        states = np.empty((size, 6), dtype=np.int64)
        states[: self.states.shape[0]] = self.states
        heap = np.empty(size, dtype=np.int64)
        heap[: self.heap.shape[0]] = self.heap
        self.states, self.heap = states, heap

    @property
    def expanded(self) -> int:
        return int(self.scalars[_EXPANDED])

    @property
    def cut(self) -> bool:
        return bool(self.scalars[_CUT])

    @property
    def goal_state(self) -> int:
        return int(self.scalars[_GOAL])


def run_search(
    ws: Workspace,
    space_arrays: tuple[IntArray, IntArray, IntArray, IntArray, BoolArray],
    h: IntArray,
    goals: IntArray,
    table: Packed,
    start: int,
    t0: int,
    max_time: int,
    stay: bool,
    max_expansions: int,
    pause_at: int,
    fresh: bool,
) -> int:
    """Search (``fresh``) or go on with the search in ``ws``; NONE, FOUND or PAUSED.

    ``goals`` sorted and unique; ``max_expansions`` < 0 for no budget; the search pauses once
    it has expanded ``pause_at`` states. Growing the workspace is done here.
    """
    occ, steps, side_a, side_b, check = space_arrays
    room = steps.shape[0] * (table.widest + 1) + 1  # new states one expansion can make
    while True:
        code = _search(
            occ,
            steps,
            side_a,
            side_b,
            check,
            h,
            goals,
            table.vertex,
            table.edge,
            table.edge_to,
            table.stay,
            table.vertex_start,
            table.edge_start,
            start,
            t0,
            max_time,
            stay,
            max_expansions,
            pause_at,
            fresh,
            room,
            ws.scalars,
            ws.states,
            ws.heap,
            ws.best,
        )
        if code != GROW:
            return int(code)
        ws.grow(int(ws.scalars[_N_STATES]) + room)
        fresh = False


def trace_path(ws: Workspace) -> list[int]:
    """The goal state's path, one cell per time step."""
    path: list[int] = _trace(ws.goal_state, ws.states).tolist()
    return path


def space_arrays(space: Space) -> tuple[IntArray, IntArray, IntArray, IntArray, BoolArray]:
    return (
        space.occ,
        np.asarray(space.steps, dtype=np.int64),
        np.asarray(space.side_a, dtype=np.int64),
        np.asarray(space.side_b, dtype=np.int64),
        np.asarray(space.check, dtype=np.bool_),
    )


@njit
def _search(
    occ: IntArray,
    steps: IntArray,
    side_a: IntArray,
    side_b: IntArray,
    check: BoolArray,
    h: IntArray,
    goals: IntArray,
    vertex: IntArray,
    edge: IntArray,
    edge_to: IntArray,
    stay_at: IntArray,
    vstart: IntArray,
    estart: IntArray,
    start: int,
    t0: int,
    max_time: int,
    stay: bool,
    max_expansions: int,
    pause_at: int,
    fresh: bool,
    room: int,
    sc: IntArray,
    states: IntArray,
    heap: IntArray,
    best: IntArray,
) -> int:
    n_keys = vertex.shape[0]
    n_edges = edge.shape[0]
    indexed = vstart.shape[0] > 0
    edges_indexed = estart.shape[0] > 0
    stamp = sc[_STAMP] << 32
    if fresh:
        top = min(occ[start], stay_at[start])
        if t0 >= top or h[start] >= INF:
            return NONE
        base = start * TIME_SPAN
        lo = vstart[start] if indexed else 0
        hi = vstart[start + 1] if indexed else n_keys
        while lo < hi:  # the first key >= (start, t0)
            mid = (lo + hi) >> 1
            if vertex[mid] < base + t0:
                lo = mid + 1
            else:
                hi = mid
        j = lo
        if j < n_keys and vertex[j] == base + t0:
            return NONE
        nxt = vertex[j] - base if j < n_keys and vertex[j] < base + TIME_SPAN else INF
        states[0, _CELL] = start
        states[0, _TIME] = t0
        states[0, _HI] = min(nxt, top) - 1
        states[0, _NAME] = j + start
        states[0, _PARENT] = -1
        # heap order: least f, then the latest time, then the oldest state (lowest row)
        states[0, _PRIORITY] = ((t0 + h[start]) << 32) | (_LOW32 - t0)
        best[j + start] = stamp | t0
        heap[0] = 0
        sc[_N_STATES] = 1
        sc[_HEAP_SIZE] = 1
    n = sc[_N_STATES]
    size = sc[_HEAP_SIZE]
    expanded = sc[_EXPANDED]
    capacity = states.shape[0]
    n_moves = steps.shape[0]
    n_goals = goals.shape[0]
    code = NONE
    while size > 0:
        if expanded >= pause_at:
            code = PAUSED
            break
        if n + room > capacity:
            code = GROW
            break
        # pop the first state
        s = heap[0]
        size -= 1
        if size > 0:
            last = heap[size]
            key = states[last, _PRIORITY]
            i = 0
            while True:
                kid = 2 * i + 1
                if kid >= size:
                    break
                a_row = heap[kid]
                ka = states[a_row, _PRIORITY]
                if kid + 1 < size:
                    b_row = heap[kid + 1]
                    kb = states[b_row, _PRIORITY]
                    if kb < ka or (kb == ka and b_row < a_row):
                        kid += 1
                        a_row = b_row
                        ka = kb
                if ka < key or (ka == key and a_row < last):
                    heap[i] = a_row
                    i = kid
                else:
                    break
            heap[i] = last
        c = states[s, _CELL]
        t = states[s, _TIME]
        if best[states[s, _NAME]] & _LOW32 < t:
            continue  # a stale entry: the state was reached earlier since
        # a goal: any of them (leave), or one nothing is reserved on from t on (stay)
        lo = 0
        hi = n_goals
        while lo < hi:
            mid = (lo + hi) >> 1
            if goals[mid] < c:
                lo = mid + 1
            else:
                hi = mid
        if lo < n_goals and goals[lo] == c:
            done = True
            if stay:
                if stay_at[c] < INF:
                    done = False
                else:
                    lo = vstart[c] if indexed else 0
                    hi = vstart[c + 1] if indexed else n_keys
                    while lo < hi:
                        mid = (lo + hi) >> 1
                        if vertex[mid] < c * TIME_SPAN + t:
                            lo = mid + 1
                        else:
                            hi = mid
                    done = lo == n_keys or vertex[lo] >= (c + 1) * TIME_SPAN
            if done:
                sc[_GOAL] = s
                code = FOUND
                break
        expanded += 1
        if max_expansions >= 0 and expanded > max_expansions:
            sc[_CUT] = 1
            break
        last_departure = states[s, _HI]
        for k in range(n_moves):
            q = c + steps[k]
            occ_q = occ[q]
            # the latest arrival: before q burns, within the wait here and max_time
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
            top = min(occ_q, stay_at[q])
            end = min(top, upper + 1)
            base = q * TIME_SPAN
            a = t + 1
            lo = vstart[q] if indexed else 0
            hi = vstart[q + 1] if indexed else n_keys
            while lo < hi:  # the first key >= (q, a)
                mid = (lo + hi) >> 1
                if vertex[mid] < base + a:
                    lo = mid + 1
                else:
                    hi = mid
            j = lo
            # each safe interval of q meeting [t + 1, upper], in time order
            while a < end:
                while j < n_keys and vertex[j] == base + a:  # a is reserved: step past the run
                    a += 1
                    j += 1
                if a >= end:
                    break
                nxt = vertex[j] - base if j < n_keys and vertex[j] < base + TIME_SPAN else INF
                interval_hi = min(nxt, top) - 1
                arrive = a
                last = upper if upper < interval_hi else interval_hi
                name = j + q
                known = best[name]
                known = known & _LOW32 if known >> 32 == sc[_STAMP] else INF
                # wait out moves that would swap with a reserved q -> c (never if it cannot win)
                while n_edges > 0 and arrive < known and arrive <= last:
                    key = base + arrive - 1
                    lo = estart[q] if edges_indexed else 0
                    hi = estart[q + 1] if edges_indexed else n_edges
                    while lo < hi:
                        mid = (lo + hi) >> 1
                        if edge[mid] < key:
                            lo = mid + 1
                        else:
                            hi = mid
                    blocked = False
                    while lo < n_edges and edge[lo] == key:
                        if edge_to[lo] == c:
                            blocked = True
                            break
                        lo += 1
                    if not blocked:
                        break
                    arrive += 1
                if arrive <= last and arrive < known:
                    best[name] = stamp | arrive
                    states[n, _CELL] = q
                    states[n, _TIME] = arrive
                    states[n, _HI] = interval_hi
                    states[n, _NAME] = name
                    states[n, _PARENT] = s
                    key = ((arrive + h[q]) << 32) | (_LOW32 - arrive)
                    states[n, _PRIORITY] = key
                    i = size  # push: sift the new state up
                    while i > 0:
                        up = (i - 1) >> 1
                        other = heap[up]
                        k_other = states[other, _PRIORITY]
                        if key < k_other:  # the new state is the youngest: ties stay below
                            heap[i] = other
                            i = up
                        else:
                            break
                    heap[i] = n
                    size += 1
                    n += 1
                if nxt >= INF:
                    break
                a = nxt + 1
                j += 1
    sc[_N_STATES] = n
    sc[_HEAP_SIZE] = size
    sc[_EXPANDED] = expanded
    return code


@njit
def _trace(goal: int, states: IntArray) -> IntArray:
    """One cell per time step: each link waits on the parent's cell, then moves."""
    s = goal
    while states[s, _PARENT] >= 0:
        s = states[s, _PARENT]
    out = np.empty(states[goal, _TIME] - states[s, _TIME] + 1, dtype=np.int64)
    s = goal
    i = out.shape[0] - 1
    while s >= 0:
        p = states[s, _PARENT]
        out[i] = states[s, _CELL]
        i -= 1
        if p < 0:
            break
        for _ in range(states[s, _TIME] - states[p, _TIME] - 1):
            out[i] = states[p, _CELL]
            i -= 1
        s = p
    return out

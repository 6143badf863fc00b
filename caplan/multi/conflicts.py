"""Vertex and swap conflicts between agents' trajectories (SPEC section 11).

A track is where one agent stands from its ``start_time`` on, one cell per step. After its last
cell an agent either stays there for ever (``stays``: ``at_goal`` ``stay``, or an agent with no
path left on its start) or is gone (``leave``: it went through the exit). Two agents conflict
when they stand on one cell at one time (vertex), or swap cells between ``t`` and ``t + 1``
(edge). A vertex conflict that lasts several steps (two agents parked on one cell) is reported once,
at its first time.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, replace
from typing import Generic, TypeVar

import numpy as np
import numpy.typing as npt

from caplan._jit import njit

__all__ = ["Conflict", "Track", "find_conflicts", "pair_conflicts", "track_conflicts"]

C = TypeVar("C", bound=Hashable)


@dataclass(frozen=True)
class Track(Generic[C]):
    cells: Sequence[C]
    start_time: int
    stays: bool

    @property
    def end_time(self) -> int:
        return self.start_time + len(self.cells) - 1

    def at(self, t: int) -> C | None:
        """The cell at ``t``, or None when the agent is not there (before, or gone)."""
        i = t - self.start_time
        if i < 0 or not self.cells:
            return None
        if i < len(self.cells):
            return self.cells[i]
        return self.cells[-1] if self.stays else None


@dataclass(frozen=True)
class Conflict(Generic[C]):
    time: int
    agents: tuple[int, int]  # a < b
    cell: C | None = None  # vertex conflict: both on it at ``time``
    edge: tuple[C, C] | None = None  # swap: agent a moves edge[0] -> edge[1] from ``time``


def pair_conflicts(a: int, ta: Track[C], b: int, tb: Track[C]) -> list[Conflict[C]]:
    """Every conflict between two tracks, in time order (``a < b`` expected)."""
    if not set(ta.cells).intersection(tb.cells):
        return []  # no cell in common: neither kind can happen
    first = max(ta.start_time, tb.start_time)
    last = max(ta.end_time, tb.end_time)  # after both ends nothing moves
    out: list[Conflict[C]] = []
    met_on: C | None = None  # the cell both stood on at t - 1
    for t in range(first, last + 1):
        pa, pb = ta.at(t), tb.at(t)
        here = pa if pa is not None and pa == pb else None
        if here is not None and here != met_on:
            out.append(Conflict(t, (a, b), cell=here))
        met_on = here
        if t < last and pa is not None and pb is not None and pa != pb:
            na, nb = ta.at(t + 1), tb.at(t + 1)
            if na == pb and nb == pa:
                out.append(Conflict(t, (a, b), edge=(pa, pb)))
    return out


def find_conflicts(tracks: Sequence[Track[C]]) -> list[Conflict[C]]:
    """Every conflict among the tracks, ordered by time then agents.

    Conflicts are between pairs, so only the agents that share a (cell, time) or a move with
    another need the exact sweep; on integer cells a vectorised pass finds those first.
    """
    if not tracks:
        return []
    suspects = _suspects(tracks)
    if suspects is None:
        return _sweep(tracks)
    if not suspects:
        return []
    found = _sweep([tracks[i] for i in suspects])
    out = [replace(k, agents=(suspects[k.agents[0]], suspects[k.agents[1]])) for k in found]
    out.sort(key=lambda k: (k.time, k.agents, k.edge is not None))
    return out


def _suspects(tracks: Sequence[Track[C]]) -> list[int] | None:
    """The agents that may be in a conflict, ascending; None when cells are not integers."""
    first = min(tr.start_time for tr in tracks)
    last = max(tr.end_time for tr in tracks)
    cells: list[npt.NDArray[np.int64]] = []
    for tr in tracks:
        arr = np.asarray(tr.cells)
        if arr.ndim != 1 or arr.dtype.kind not in "iu" or (arr.size and arr.min() < 0):
            return None
        cells.append(arr.astype(np.int64))
    top = 1 + max((int(a.max()) for a in cells if a.size), default=0)
    span = last - first + 2
    if span * top * top >= 2**62:
        return None
    vkeys, vown, ekeys, eown = [], [], [], []
    for i, (tr, arr) in enumerate(zip(tracks, cells, strict=True)):
        if not arr.size:
            continue
        if tr.stays and tr.end_time < last:  # it stands on its last cell until the end
            arr = np.concatenate([arr, np.full(last - tr.end_time, arr[-1], dtype=np.int64)])
        times = tr.start_time - first + np.arange(arr.shape[0], dtype=np.int64)
        vkeys.append(times * top + arr)
        vown.append(np.full(arr.shape[0], i, dtype=np.int64))
        moved = np.flatnonzero(arr[1:] != arr[:-1])
        lo = np.minimum(arr[moved], arr[moved + 1])
        hi = np.maximum(arr[moved], arr[moved + 1])
        ekeys.append((times[moved] * top + lo) * top + hi)
        eown.append(np.full(moved.shape[0], i, dtype=np.int64))
    if not vkeys:
        return []
    hit = _shared(np.concatenate(vkeys), np.concatenate(vown))
    hit |= _shared(np.concatenate(ekeys), np.concatenate(eown))
    return sorted(hit)


def _shared(keys: npt.NDArray[np.int64], owners: npt.NDArray[np.int64]) -> set[int]:
    """Owners of keys that occur more than once."""
    order = np.argsort(keys, kind="stable")
    k = keys[order]
    same = np.flatnonzero(k[1:] == k[:-1])
    if not same.size:
        return set()
    o = owners[order]
    return set(o[same].tolist()) | set(o[same + 1].tolist())


def _sweep(tracks: Sequence[Track[C]]) -> list[Conflict[C]]:
    """Every conflict among the tracks, ordered by time then agents: one sweep over time."""
    first = min(tr.start_time for tr in tracks)
    last = max(tr.end_time for tr in tracks)  # after every end nothing moves
    out: list[Conflict[C]] = []
    before: set[tuple[int, int, C]] = set()  # vertex conflicts going on at t - 1
    here_now: dict[C, list[int]] = _positions(tracks, first)
    for t in range(first, last + 1):
        going: set[tuple[int, int, C]] = set()
        for c, agents in here_now.items():
            for x in range(len(agents)):
                for y in range(x + 1, len(agents)):
                    key = (min(agents[x], agents[y]), max(agents[x], agents[y]), c)
                    going.add(key)
                    if key not in before:
                        out.append(Conflict(t, (key[0], key[1]), cell=c))
        before = going
        if t == last:
            break
        out.extend(_swaps(tracks, here_now, t))
        here_now = _positions(tracks, t + 1)
    out.sort(key=lambda k: (k.time, k.agents, k.edge is not None))
    return out


def _positions(tracks: Sequence[Track[C]], t: int) -> dict[C, list[int]]:
    where: dict[C, list[int]] = defaultdict(list)
    for i, tr in enumerate(tracks):
        c = tr.at(t)
        if c is not None:
            where[c].append(i)
    return where


def _swaps(
    tracks: Sequence[Track[C]],
    now: dict[C, list[int]],
    t: int,
) -> list[Conflict[C]]:
    """Agents a, b with a on p and b on q at t, a on q and b on p at t + 1 (p != q)."""
    out: list[Conflict[C]] = []
    for p, agents in now.items():
        for a in agents:
            q = tracks[a].at(t + 1)
            if q is None or q == p:
                continue
            for b in now.get(q, ()):
                if b > a and tracks[b].at(t + 1) == p:
                    out.append(Conflict(t, (a, b), edge=(p, q)))
                elif b < a and tracks[b].at(t + 1) == p:
                    out.append(Conflict(t, (b, a), edge=(q, p)))
    return _unique(out)


def _unique(items: list[Conflict[C]]) -> list[Conflict[C]]:
    seen: set[tuple[int, tuple[int, int]]] = set()
    out = []
    for k in items:
        if (k.time, k.agents) not in seen:
            seen.add((k.time, k.agents))
            out.append(k)
    return out


def track_conflicts(
    agent: int,
    mine: npt.NDArray[np.int64],
    others: Sequence[int],
    paths: Sequence[npt.NDArray[np.int64]],
    stays: bool,
) -> list[Conflict[int]]:
    """``pair_conflicts`` of ``agent`` with each of ``others`` in turn (all from one time 0).

    Compiled: the tracks are integer cells that all start at the same time, as in CBS.
    ``paths[o]`` is agent ``o``'s path; the result lists the pairs in the order of ``others``.
    """
    if not others:
        return []
    offsets = np.zeros(len(others) + 1, dtype=np.int64)
    np.cumsum([paths[o].shape[0] for o in others], out=offsets[1:])
    flat = np.concatenate([paths[o] for o in others])
    rows = _track_kernel(mine, flat, offsets, stays)
    out: list[Conflict[int]] = []
    for which, t, kind, x, y in rows.tolist():
        other = others[which]
        pair = (agent, other) if agent < other else (other, agent)
        if kind == 0:
            out.append(Conflict(t, pair, cell=x))
        elif agent < other:
            out.append(Conflict(t, pair, edge=(x, y)))
        else:
            out.append(Conflict(t, pair, edge=(y, x)))
    return out


@njit
def _track_kernel(
    mine: npt.NDArray[np.int64],
    flat: npt.NDArray[np.int64],
    offsets: npt.NDArray[np.int64],
    stays: bool,
) -> npt.NDArray[np.int64]:
    """Rows (other, t, kind, x, y): kind 0 vertex on x; 1 swap, ``mine`` moving x -> y."""
    rows = np.empty((16, 5), dtype=np.int64)
    n = 0
    la = mine.shape[0]
    for o in range(offsets.shape[0] - 1):
        b0 = offsets[o]
        lb = offsets[o + 1] - b0
        if la == 0 or lb == 0:
            continue
        last = max(la, lb) - 1
        met_on = -1
        for t in range(last + 1):
            pa = mine[t] if t < la else (mine[la - 1] if stays else -1)
            pb = flat[b0 + t] if t < lb else (flat[b0 + lb - 1] if stays else -1)
            here = pa if pa >= 0 and pa == pb else -1
            if here >= 0 and here != met_on:
                if n == rows.shape[0]:
                    bigger = np.empty((2 * n, 5), dtype=np.int64)
                    bigger[:n] = rows
                    rows = bigger
                rows[n, 0] = o
                rows[n, 1] = t
                rows[n, 2] = 0
                rows[n, 3] = here
                rows[n, 4] = -1
                n += 1
            met_on = here
            if t < last and pa >= 0 and pb >= 0 and pa != pb:
                t1 = t + 1
                na = mine[t1] if t1 < la else (mine[la - 1] if stays else -1)
                nb = flat[b0 + t1] if t1 < lb else (flat[b0 + lb - 1] if stays else -1)
                if na == pb and nb == pa:
                    if n == rows.shape[0]:
                        bigger = np.empty((2 * n, 5), dtype=np.int64)
                        bigger[:n] = rows
                        rows = bigger
                    rows[n, 0] = o
                    rows[n, 1] = t
                    rows[n, 2] = 1
                    rows[n, 3] = pa
                    rows[n, 4] = pb
                    n += 1
    return rows[:n]

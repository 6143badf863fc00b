"""Reservations: where other agents stand and move, so a search can keep out of their way.

Three kinds, all on the flat cells of a ``caplan.multi.space.Space``:

* a vertex ``(cell, t)``: some agent stands on ``cell`` at ``t``;
* an edge ``(a, b, t)``: some agent moves ``a -> b`` between ``t`` and ``t + 1``, so moving
  ``b -> a`` then would swap with it (SPEC section 11: a swap is a conflict);
* a stay ``(cell, t)``: some agent stands on ``cell`` from ``t`` on, for ever (an agent that
  stays on its goal, or one with no path left on its start).

A cell's safe intervals are the maximal runs of time at which it is free of hazards
(``t < T(c)``) and of reservations: ``[0, T(c))`` cut at every reserved time.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right, insort
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from caplan._jit import njit

__all__ = ["INF", "TIME_SPAN", "Packed", "Reservations"]

INF = 2**62
"""Later than any time a search reaches; the same value as ``caplan.field.NEVER``."""

TIME_SPAN = 2**31
"""Packed keys are ``cell * TIME_SPAN + t``: times in ``[0, TIME_SPAN)`` pack, others do not."""

IntArray = npt.NDArray[np.int64]
# A pending change: ("v", cell, t), ("e", a, b, t), ("s", cell, t) or ("track", cells, t0, stays).
_Op = tuple[object, ...]


@dataclass(frozen=True)
class Packed:
    """The reservations as sorted arrays, for the compiled searches (read only).

    ``vertex``: ``cell * TIME_SPAN + t`` of every reserved vertex, sorted and unique;
    ``edge``: ``a * TIME_SPAN + t`` of every reserved move ``a -> edge_to`` at ``t``, sorted;
    ``stay``: per flat cell, when a stay for ever begins there (``INF``: none);
    ``vertex_start``, ``edge_start``: where each cell's keys begin (``[cell]`` to
    ``[cell + 1]``), so a search finds them without a binary search over all; empty when
    there are few keys (a binary search is then as quick); ``widest``: the most keys of any
    one cell (at most, when not indexed), which bounds the intervals a search meets per cell.
    """

    vertex: IntArray
    edge: IntArray
    edge_to: IntArray
    stay: IntArray
    vertex_start: IntArray
    edge_start: IntArray
    widest: int


class Reservations:
    """Vertex, edge and stay reservations; cheap to copy and to extend.

    Two forms are kept, each brought up to date only when it is read: dictionaries for the
    pure-Python searches and sorted arrays (``packed``) for the compiled ones, so a planner
    that only uses one form never pays for the other. Copies share both until they change.
    """

    def __init__(self) -> None:
        self._times: dict[int, list[int]] = {}  # cell -> sorted reserved times
        self._edges: set[tuple[int, int, int]] = set()  # (from, to, departure)
        self._stay: dict[int, int] = {}  # cell -> first time of a stay for ever
        self._shared = False  # the dictionaries are also another copy's: copy before writing
        self._dict_todo: list[_Op] = []
        self._pack_todo: list[_Op] = []
        self._vkeys = np.empty(0, dtype=np.int64)  # never written in place: copies share them
        self._ekeys = np.empty(0, dtype=np.int64)
        self._eto = np.empty(0, dtype=np.int64)
        self._pstay: dict[int, int] = {}
        self._dense: IntArray | None = None  # _pstay as an array, for the last size asked
        self._starts: tuple[int, IntArray, IntArray, int] | None = None  # cells, row starts
        self._packable = True  # every time so far fits in [0, TIME_SPAN)

    def copy(self) -> Reservations:
        out = Reservations()
        out._times, out._edges, out._stay = self._times, self._edges, self._stay
        out._shared = self._shared = True
        out._dict_todo = list(self._dict_todo)
        out._pack_todo = list(self._pack_todo)
        out._vkeys, out._ekeys, out._eto = self._vkeys, self._ekeys, self._eto
        out._pstay = dict(self._pstay)
        out._dense = self._dense
        out._starts = self._starts
        out._packable = self._packable
        return out

    def _change(self, op: _Op) -> None:
        self._dict_todo.append(op)
        self._pack_todo.append(op)

    def reserve_vertex(self, cell: int, t: int) -> None:
        self._change(("v", cell, t))

    def reserve_edge(self, a: int, b: int, t: int) -> None:
        self._change(("e", a, b, t))

    def reserve_stay(self, cell: int, t: int) -> None:
        self._change(("s", cell, t))

    def reserve_track(self, cells: Sequence[int], t0: int, stays: bool) -> None:
        """An agent at ``cells[i]`` at time ``t0 + i``; with ``stays`` it remains on the last."""
        if cells:
            self._change(("track", list(cells), t0, stays))

    # The dictionaries ----------------------------------------------------------------------

    def _dicts(self) -> None:
        """Apply the pending changes to the dictionaries (copying them first if shared)."""
        if not self._dict_todo:
            return
        if self._shared:
            self._times = {c: list(ts) for c, ts in self._times.items()}
            self._edges = set(self._edges)
            self._stay = dict(self._stay)
            self._shared = False
        for op in self._dict_todo:
            if op[0] == "v":
                self._add_vertex(op[1], op[2])  # type: ignore[arg-type]
            elif op[0] == "e":
                self._edges.add((op[1], op[2], op[3]))  # type: ignore[arg-type]
            elif op[0] == "s":
                self._add_stay(op[1], op[2])  # type: ignore[arg-type]
            else:
                self._add_track(op[1], op[2], op[3])  # type: ignore[arg-type]
        self._dict_todo = []

    def _add_vertex(self, cell: int, t: int) -> None:
        times = self._times.setdefault(cell, [])
        i = bisect_left(times, t)
        if i == len(times) or times[i] != t:
            insort(times, t)

    def _add_stay(self, cell: int, t: int) -> None:
        self._stay[cell] = min(t, self._stay.get(cell, INF))

    def _add_track(self, cells: list[int], t0: int, stays: bool) -> None:
        for i, c in enumerate(cells):
            self._add_vertex(c, t0 + i)
            if i + 1 < len(cells) and cells[i + 1] != c:
                self._edges.add((c, cells[i + 1], t0 + i))
        if stays:
            self._add_stay(cells[-1], t0 + len(cells) - 1)

    # The arrays ----------------------------------------------------------------------------

    def packed(self, cells: int) -> Packed | None:
        """The sorted arrays for a space of ``cells`` flat cells; None if a time does not pack."""
        if self._pack_todo:
            self._pack()
        if not self._packable:
            return None
        dense = self._dense
        if dense is None or dense.shape[0] != cells:
            dense = np.full(cells, INF, dtype=np.int64)
            for c, t in self._pstay.items():
                if 0 <= c < cells:
                    dense[c] = t
            dense.flags.writeable = False
            self._dense = dense
        if self._starts is None or self._starts[0] != cells:
            vstart = _row_starts(self._vkeys, cells)
            widest = int(np.diff(vstart).max()) if vstart.size > 1 else self._vkeys.shape[0]
            self._starts = (cells, vstart, _row_starts(self._ekeys, cells), widest)
        _, vstart, estart, widest = self._starts
        return Packed(self._vkeys, self._ekeys, self._eto, dense, vstart, estart, widest)

    def _pack(self) -> None:
        # single changes as Python ints (numpy per scalar costs more), tracks as arrays
        vsingle: list[int] = []
        esingle: list[int] = []
        eto_single: list[int] = []
        vparts: list[IntArray] = []
        eparts: list[tuple[IntArray, IntArray]] = []
        stays: list[tuple[int, int]] = []
        fits = True
        for op in self._pack_todo:
            kind = op[0]
            if kind == "v":
                c, t = int(op[1]), int(op[2])  # type: ignore[call-overload]
                fits = fits and 0 <= c < TIME_SPAN and 0 <= t < TIME_SPAN
                vsingle.append(c * TIME_SPAN + t)
            elif kind == "e":
                a, b, t = int(op[1]), int(op[2]), int(op[3])  # type: ignore[call-overload]
                fits = fits and 0 <= a < TIME_SPAN and 0 <= t < TIME_SPAN
                esingle.append(a * TIME_SPAN + t)
                eto_single.append(b)
            elif kind == "s":
                stays.append((int(op[1]), int(op[2])))  # type: ignore[call-overload]
            else:
                cells = np.asarray(op[1], dtype=np.int64)
                times = op[2] + np.arange(cells.shape[0], dtype=np.int64)  # type: ignore[operator]
                keys = _keys(cells, times)
                fits = fits and not (keys.size and keys[0] < 0)
                vparts.append(keys)
                moved = np.flatnonzero(cells[1:] != cells[:-1])
                eparts.append((_keys(cells[moved], times[moved]), cells[moved + 1]))
                if op[3]:
                    stays.append((int(cells[-1]), int(times[-1])))
        self._pack_todo = []
        self._add_packed_stays(stays)
        if not fits:
            self._packable = False
        if not self._packable:
            return
        new_v = np.empty(0, dtype=np.int64)
        new_e = np.empty(0, dtype=np.int64)
        if vparts or vsingle:
            new_v = np.sort(np.concatenate([np.array(vsingle, dtype=np.int64), *vparts]))
            self._vkeys, new_v = _insert_keys(self._vkeys, new_v)
        if eparts or esingle:
            keys = np.concatenate([np.array(esingle, dtype=np.int64), *(k for k, _ in eparts)])
            to = np.concatenate([np.array(eto_single, dtype=np.int64), *(b for _, b in eparts)])
            order = np.argsort(keys, kind="stable")
            new_e = keys[order]
            self._ekeys, self._eto = _insert_pairs(self._ekeys, self._eto, new_e, to[order])
        self._starts = self._moved_starts(new_v, new_e)

    def _moved_starts(
        self, new_v: IntArray, new_e: IntArray
    ) -> tuple[int, IntArray, IntArray, int] | None:
        """The row starts after inserting these keys: shifted, not rebuilt, when indexed."""
        if self._starts is None:
            return None
        cells, vstart, estart, _ = self._starts
        if vstart.size == 0 and self._vkeys.shape[0] >= _INDEXED:
            return None  # newly big enough to index: build afresh
        if estart.size == 0 and self._ekeys.shape[0] >= _INDEXED:
            return None
        if vstart.size:
            vstart = _shifted(vstart, new_v)
        if estart.size:
            estart = _shifted(estart, new_e)
        widest = int(np.diff(vstart).max()) if vstart.size > 1 else self._vkeys.shape[0]
        return (cells, vstart, estart, widest)

    def _add_packed_stays(self, stays: list[tuple[int, int]]) -> None:
        changed = []
        for c, t in stays:
            if t < self._pstay.get(c, INF):
                self._pstay[c] = t
                changed.append(c)
        dense = self._dense
        if changed and dense is not None:  # shared with copies: write a new one
            dense = dense.copy()
            for c in changed:
                if 0 <= c < dense.shape[0]:
                    dense[c] = self._pstay[c]
            dense.flags.writeable = False
            self._dense = dense

    # Queries -------------------------------------------------------------------------------

    def vertex_reserved(self, cell: int, t: int) -> bool:
        self._dicts()
        if self._stay.get(cell, INF) <= t:
            return True
        times = self._times.get(cell)
        if not times:
            return False
        i = bisect_left(times, t)
        return i < len(times) and times[i] == t

    def swap_blocked(self, a: int, b: int, t: int) -> bool:
        """Moving ``a -> b`` between ``t`` and ``t + 1`` swaps with a reserved move."""
        self._dicts()
        return (b, a, t) in self._edges

    def stay_from(self, cell: int) -> int:
        """When a stay for ever begins on ``cell`` (``INF``: none)."""
        self._dicts()
        return self._stay.get(cell, INF)

    def can_stay(self, cell: int, t: int) -> bool:
        """Nothing is reserved on ``cell`` at ``t`` or at any time after it."""
        self._dicts()
        if cell in self._stay:
            return False
        times = self._times.get(cell)
        return not times or times[-1] < t

    def interval_at(self, cell: int, t: int, occ_t: int) -> tuple[int, int] | None:
        """The safe interval ``(lo, hi)`` (inclusive) holding ``t``; ``None`` if ``t`` is not safe.

        ``occ_t`` is the cell's T: it is free of hazards while ``t < occ_t``.
        """
        self._dicts()
        end = min(occ_t, self._stay.get(cell, INF))  # first unsafe time at the top
        if t >= end:
            return None
        times = self._times.get(cell)
        if not times:
            return (0, end - 1)
        i = bisect_right(times, t)
        if i > 0 and times[i - 1] == t:
            return None
        lo = times[i - 1] + 1 if i > 0 else 0
        hi = min(times[i] if i < len(times) else INF, end) - 1
        return (lo, hi)

    def intervals_between(
        self, cell: int, first: int, last: int, occ_t: int
    ) -> Iterator[tuple[int, int, int]]:
        """Each safe interval meeting ``[first, last]`` as ``(lo, hi, earliest)``, in time order.

        ``earliest`` is the first safe time of the interval that is ``>= first``.
        """
        self._dicts()
        end = min(occ_t, self._stay.get(cell, INF), last + 1)
        times = self._times.get(cell)
        if not times:
            if first < end:
                yield (0, min(occ_t, self._stay.get(cell, INF)) - 1, first)
            return
        top = min(occ_t, self._stay.get(cell, INF))
        t = first
        i = bisect_left(times, t)
        n = len(times)
        while t < end:
            while i < n and times[i] == t:  # t itself is reserved: step past the run
                t += 1
                i += 1
            if t >= end:
                return
            lo = times[i - 1] + 1 if i > 0 else 0
            nxt = times[i] if i < n else INF
            hi = min(nxt, top) - 1
            yield (lo, hi, t)
            t = nxt + 1
            i += 1

    def raw(self) -> tuple[dict[int, list[int]], dict[int, int]]:
        """The per-cell reserved times and the stays, for hot loops (read only)."""
        self._dicts()
        return self._times, self._stay

    def vertices(self) -> Iterator[tuple[int, int]]:
        self._dicts()
        for c, ts in self._times.items():
            for t in ts:
                yield c, t

    def edges(self) -> Iterator[tuple[int, int, int]]:
        self._dicts()
        return iter(self._edges)

    def stays(self) -> Iterator[tuple[int, int]]:
        self._dicts()
        return iter(self._stay.items())


def _keys(cells: Sequence[int] | IntArray, times: Sequence[int] | IntArray) -> IntArray:
    """Packed keys; a time outside ``[0, TIME_SPAN)`` gives a key of -1 (does not pack)."""
    c = np.asarray(cells, dtype=np.int64)
    t = np.asarray(times, dtype=np.int64)
    bad = (t < 0) | (t >= TIME_SPAN) | (c < 0) | (c >= TIME_SPAN)
    keys = c * TIME_SPAN + t
    if bad.any():
        return np.full(1, -1, dtype=np.int64)
    return keys


_INDEXED = 2048  # keys from which a search is given each cell's first key


def _row_starts(keys: IntArray, cells: int) -> IntArray:
    if keys.shape[0] < _INDEXED:
        return np.empty(0, dtype=np.int64)
    return _starts_of(keys, cells)


@njit
def _starts_of(keys: IntArray, cells: int) -> IntArray:
    """``out[c]``: the first index of a key of cell ``c`` or later (``out[cells]`` = size)."""
    out = np.empty(cells + 1, dtype=np.int64)
    j = 0
    n = keys.shape[0]
    for c in range(cells + 1):
        while j < n and keys[j] < c * TIME_SPAN:
            j += 1
        out[c] = j
    return out


@njit
def _shifted(starts: IntArray, new: IntArray) -> IntArray:
    """Row starts after inserting the sorted keys ``new``: each moves by the new keys below it."""
    out = np.empty_like(starts)
    j = 0
    for c in range(starts.shape[0]):
        while j < new.shape[0] and new[j] < c * TIME_SPAN:
            j += 1
        out[c] = starts[c] + j
    return out


@njit
def _insert_keys(old: IntArray, new: IntArray) -> tuple[IntArray, IntArray]:
    """``old`` (sorted, unique) with the keys of ``new`` (sorted) it lacks; and those keys."""
    out = np.empty(old.shape[0] + new.shape[0], dtype=np.int64)
    added = np.empty(new.shape[0], dtype=np.int64)
    done = 0  # old keys copied so far
    k = 0
    m = 0
    for i in range(new.shape[0]):
        if m > 0 and added[m - 1] == new[i]:
            continue
        lo = done
        hi = old.shape[0]
        while lo < hi:
            mid = (lo + hi) >> 1
            if old[mid] < new[i]:
                lo = mid + 1
            else:
                hi = mid
        out[k : k + lo - done] = old[done:lo]  # block copies: memcpy speed
        k += lo - done
        done = lo
        if lo < old.shape[0] and old[lo] == new[i]:
            continue
        out[k] = new[i]
        k += 1
        added[m] = new[i]
        m += 1
    out[k : k + old.shape[0] - done] = old[done:]
    k += old.shape[0] - done
    return out[:k], added[:m]


@njit
def _insert_pairs(
    old: IntArray, old_to: IntArray, new: IntArray, new_to: IntArray
) -> tuple[IntArray, IntArray]:
    """Key-sorted (key, to) lists merged: ``new`` goes after equal keys of ``old``."""
    n = old.shape[0] + new.shape[0]
    keys = np.empty(n, dtype=np.int64)
    to = np.empty(n, dtype=np.int64)
    done = 0
    k = 0
    for i in range(new.shape[0]):
        lo = done
        hi = old.shape[0]
        while lo < hi:
            mid = (lo + hi) >> 1
            if old[mid] <= new[i]:
                lo = mid + 1
            else:
                hi = mid
        keys[k : k + lo - done] = old[done:lo]
        to[k : k + lo - done] = old_to[done:lo]
        k += lo - done
        done = lo
        keys[k] = new[i]
        to[k] = new_to[i]
        k += 1
    keys[k:] = old[done:]
    to[k:] = old_to[done:]
    return keys, to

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

__all__ = ["INF", "Reservations"]

INF = 2**62
"""Later than any time a search reaches; the same value as ``caplan.field.NEVER``."""


class Reservations:
    """Vertex, edge and stay reservations; cheap to copy and to extend."""

    def __init__(self) -> None:
        self._times: dict[int, list[int]] = {}  # cell -> sorted reserved times
        self._edges: set[tuple[int, int, int]] = set()  # (from, to, departure)
        self._stay: dict[int, int] = {}  # cell -> first time of a stay for ever

    def copy(self) -> Reservations:
        out = Reservations()
        out._times = {c: list(ts) for c, ts in self._times.items()}
        out._edges = set(self._edges)
        out._stay = dict(self._stay)
        return out

    def reserve_vertex(self, cell: int, t: int) -> None:
        times = self._times.setdefault(cell, [])
        i = bisect_left(times, t)
        if i == len(times) or times[i] != t:
            insort(times, t)

    def reserve_edge(self, a: int, b: int, t: int) -> None:
        self._edges.add((a, b, t))

    def reserve_stay(self, cell: int, t: int) -> None:
        self._stay[cell] = min(t, self._stay.get(cell, INF))

    def reserve_track(self, cells: Sequence[int], t0: int, stays: bool) -> None:
        """An agent at ``cells[i]`` at time ``t0 + i``; with ``stays`` it remains on the last."""
        for i, c in enumerate(cells):
            self.reserve_vertex(c, t0 + i)
            if i + 1 < len(cells) and cells[i + 1] != c:
                self.reserve_edge(c, cells[i + 1], t0 + i)
        if stays and cells:
            self.reserve_stay(cells[-1], t0 + len(cells) - 1)

    # Queries -------------------------------------------------------------------------------

    def vertex_reserved(self, cell: int, t: int) -> bool:
        if self._stay.get(cell, INF) <= t:
            return True
        times = self._times.get(cell)
        if not times:
            return False
        i = bisect_left(times, t)
        return i < len(times) and times[i] == t

    def swap_blocked(self, a: int, b: int, t: int) -> bool:
        """Moving ``a -> b`` between ``t`` and ``t + 1`` swaps with a reserved move."""
        return (b, a, t) in self._edges

    def stay_from(self, cell: int) -> int:
        """When a stay for ever begins on ``cell`` (``INF``: none)."""
        return self._stay.get(cell, INF)

    def can_stay(self, cell: int, t: int) -> bool:
        """Nothing is reserved on ``cell`` at ``t`` or at any time after it."""
        if cell in self._stay:
            return False
        times = self._times.get(cell)
        return not times or times[-1] < t

    def interval_at(self, cell: int, t: int, occ_t: int) -> tuple[int, int] | None:
        """The safe interval ``(lo, hi)`` (inclusive) holding ``t``; ``None`` if ``t`` is not safe.

        ``occ_t`` is the cell's T: it is free of hazards while ``t < occ_t``.
        """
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
        return self._times, self._stay

    def vertices(self) -> Iterator[tuple[int, int]]:
        for c, ts in self._times.items():
            for t in ts:
                yield c, t

    def edges(self) -> Iterator[tuple[int, int, int]]:
        return iter(self._edges)

    def stays(self) -> Iterator[tuple[int, int]]:
        return iter(self._stay.items())

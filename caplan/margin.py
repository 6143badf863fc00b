"""Safety margins (SPEC section 9): planning on T - m, and the path with the largest margin.

The robot keeps a margin m when it stands on c at t only if ``t + m < T(c)`` (and the same for
the side cells of a unit diagonal). That is the plain rule of SPEC section 3 on the field
``T - m``; the time-flowing search can even read it without a shifted copy of the field, since
``T(c) - m <= t`` is ``T(c) <= t + m``: start the clock m steps later (``t0 + m``) and stop it
m steps later (``max_time + m``). The path's cells and moves are the same; only the times it
compares against T are shifted.

The margin of a path is the least ``T(c) - t - 1`` over the pairs it is checked on (cells
never occupied count as unbounded). A path with margin >= m exists exactly when the
earliest-arrival search on T - m finds one, and that is monotone in m (a path with margin
m + 1 has margin m). ``max_margin_search`` therefore bisects m with the search as its test,
between bounds the start and the grid give, then returns the earliest arrival at the best m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from caplan.field import NEVER
from caplan.search import KernelHeuristic, Moves, PaddedGrid, padded_grid, search_cells
from caplan.verify import min_margin

__all__ = ["MarginSearch", "max_margin_search", "shift_field"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


def shift_field(field: IntArray, margin: int) -> IntArray:
    """T - m: everything m steps earlier (walls too, to -m: still occupied at every t >= 0);
    NEVER stays NEVER. Not clipped at 0, so T - t - 1 reads back exactly."""
    if margin == 0:
        return field
    shifted = np.where(field >= NEVER, NEVER, field - margin)
    return np.asarray(shifted, dtype=np.int64)


@dataclass(frozen=True)
class MarginSearch:
    """The answer of ``max_margin_search``.

    ``path`` is None when no path keeps the required margin; otherwise ``margin`` is its
    margin (None: it never meets anything that spreads) and ``path`` the earliest arrival
    among the paths with that margin, one cell per step from ``t0``.
    """

    path: IntArray | None
    margin: int | None
    expanded: int
    time_cut: bool
    searches: int


class _Feasibility:
    """The earliest arrival keeping margin m, by one shifted search per m (memoised)."""

    def __init__(
        self,
        grid: PaddedGrid,
        moves: Moves,
        h: FloatArray | KernelHeuristic,
        start: tuple[int, int],
        goal: tuple[int, int],
        t0: int,
        max_time: int,
        deadline: float | None,
    ) -> None:
        self.grid, self.moves, self.h = grid, moves, h
        self.start, self.goal = start, goal
        self.t0, self.max_time, self.deadline = t0, max_time, deadline
        self.expanded = 0
        self.searches = 0
        self.time_cut = False
        self.paths: dict[int, IntArray | None] = {}

    def path(self, margin: int) -> IntArray | None:
        if margin not in self.paths:
            out = search_cells(
                self.grid,
                self.moves,
                self.h,
                self.start,
                self.goal,
                flowing=True,
                t0=self.t0 + margin,
                max_time=self.max_time + margin,
                deadline=self.deadline,
            )
            self.expanded += out.expanded
            self.searches += 1
            self.time_cut = self.time_cut or out.time_cut
            self.paths[margin] = out.path
        return self.paths[margin]


def _upper_bound(field: IntArray, start: tuple[int, int], t0: int) -> tuple[int, bool]:
    """(hi, unbounded possible): no path's margin exceeds hi unless it meets nothing at all.

    The start pair bounds the margin by T(start) - t0 - 1. Past the latest finite occupancy
    time F every finite cell is shut at every t >= 0 on T - F, so a path kept at margin F
    meets nothing that spreads: its margin is unbounded.
    """
    sx, sy = start
    at_start = int(field[sy, sx])
    if at_start < NEVER:
        return at_start - t0 - 1, False
    finite = field[(field > 0) & (field < NEVER)]
    return (int(finite.max()) if finite.size else 0), True


def max_margin_search(
    field: IntArray,
    moves: Moves,
    h: FloatArray | KernelHeuristic,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    t0: int = 0,
    max_time: int = 2**62,
    required: int = 0,
    deadline: float | None = None,
    grid: PaddedGrid | None = None,
) -> MarginSearch:
    """The path from ``start`` at ``t0`` to ``goal`` with the largest margin against ``field``
    (then the earliest arrival with it), keeping at least ``required``; see the module text.

    Exact: no path arriving by ``max_time`` has a larger margin, and none with that margin
    arrives earlier. ``h`` must be admissible for steps (the flowing search's cost);
    ``grid`` is ``field`` already padded for ``moves``, if at hand.
    """
    grid = grid if grid is not None else padded_grid(field, moves)
    test = _Feasibility(grid, moves, h, start, goal, t0, max_time, deadline)

    def answer(margin: int | None, key: int) -> MarginSearch:
        return MarginSearch(test.path(key), margin, test.expanded, test.time_cut, test.searches)

    hi, unbounded = _upper_bound(field, start, t0)
    top = hi
    if unbounded:
        key = max(hi, required)
        if test.path(key) is not None:
            return answer(None, key)
        top = hi - 1
    if required > top or test.path(required) is None:
        return MarginSearch(None, None, test.expanded, test.time_cut, test.searches)
    corner_cutting = not bool(moves.check_corners.any())

    def margin_of(path: IntArray) -> int:
        # A path found at m has margin >= m, often more: the bisection starts from there.
        own = min_margin(path.tolist(), field, corner_cutting)
        assert own is not None  # no unbounded path exists (tested above)
        return own - t0

    found = test.path(required)
    assert found is not None
    lo = margin_of(found)  # feasible; top may or may not be
    while lo < top:
        mid = (lo + top + 1) // 2
        found = test.path(mid)
        if found is not None:
            lo = margin_of(found)
        else:
            top = mid - 1
    return answer(lo, lo)

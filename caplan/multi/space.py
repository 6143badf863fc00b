"""The grid as the multi-agent searches see it: a padded flat field and the moves as offsets.

Cells are flat indices into the occupancy-time field T padded with a border of T = 0 as wide as
the longest move, so a neighbour index never leaves the array and the border is never free.
Agents' positions outside this package stay ``(x, y)``; ``Space.flat`` and ``Space.xy`` convert.
The arrays are also kept as Python lists: the searches index them one cell at a time, and a
list index is several times cheaper than a numpy scalar read.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from caplan._jit import njit
from caplan.errors import ScenarioError
from caplan.field import NEVER
from caplan.search import Moves

__all__ = ["Cell", "Space", "make_space"]

Cell = tuple[int, int]
IntArray = npt.NDArray[np.int64]

_NEVER = int(NEVER)
_CACHE_BYTES = 256 * 2**20  # distance arrays kept per space
_LIST_CACHE = 64  # distance lists kept per space (the pure-Python searches' form)


@dataclass(frozen=True)
class Space:
    """The padded field T and the moves; build it with ``make_space``."""

    occ: IntArray  # padded T, flat
    occ_list: list[int]
    width: int
    height: int
    pad: int
    pwidth: int
    steps: list[int]  # flat offset of each move
    side_a: list[int]  # flat offsets of a unit diagonal's two side cells (0: no check)
    side_b: list[int]
    check: list[bool]  # the move is a unit diagonal checked for corner cutting
    moves: Moves
    _goal_cache: dict[tuple[int, tuple[int, ...]], IntArray] = field(
        default_factory=dict, compare=False, repr=False
    )
    _list_cache: dict[tuple[int, tuple[int, ...]], list[int]] = field(
        default_factory=dict, compare=False, repr=False
    )

    def flat(self, cell: Cell) -> int:
        return (cell[1] + self.pad) * self.pwidth + cell[0] + self.pad

    def xy(self, flat: int) -> Cell:
        return (flat % self.pwidth - self.pad, flat // self.pwidth - self.pad)

    def inside(self, cell: Cell) -> bool:
        return 0 <= cell[0] < self.width and 0 <= cell[1] < self.height

    def free_at(self, flat: int, t: int) -> bool:
        """Free of walls and hazards at ``t`` (SPEC section 2: t < T(c))."""
        return t < self.occ_list[flat]

    def move_ok(self, c: int, k: int, t_next: int) -> bool:
        """Move ``k`` from ``c``, arriving at ``t_next``, is valid against the field (SPEC 3)."""
        occ = self.occ_list
        if t_next >= occ[c + self.steps[k]]:
            return False
        if self.check[k]:
            return t_next < occ[c + self.side_a[k]] and t_next < occ[c + self.side_b[k]]
        return True

    def distances(self, goals: Sequence[int], t0: int) -> list[int]:
        """Least number of moves from every cell to the nearest goal, through cells free after t0.

        Cells with T <= t0 are blocked for good (fields only shrink in time), so skipping them
        keeps the count a lower bound on the remaining steps: an admissible, consistent
        heuristic for earliest arrival. Unreachable cells get ``NEVER``.
        """
        key = _goal_key(goals, t0)
        known = self._list_cache.get(key)
        if known is None:
            known = self.distance_array(goals, t0).tolist()
            if len(self._list_cache) >= _LIST_CACHE:
                self._list_cache.pop(next(iter(self._list_cache)))
            self._list_cache[key] = known
        return known

    def distance_array(self, goals: Sequence[int], t0: int) -> IntArray:
        """``distances`` as a read-only numpy array (what the compiled searches take)."""
        key = _goal_key(goals, t0)
        known = self._goal_cache.get(key)
        if known is None:
            known = _reverse_bfs(
                self.occ,
                np.asarray(key[1], dtype=np.int64),
                t0,
                np.asarray(self.steps, dtype=np.int64),
                np.asarray(self.side_a, dtype=np.int64),
                np.asarray(self.side_b, dtype=np.int64),
                np.asarray(self.check, dtype=np.bool_),
            )
            known.flags.writeable = False
            # bounded in bytes: one array per goal set, and big maps hold hundreds of agents
            while self._goal_cache and (len(self._goal_cache) + 1) * known.nbytes > _CACHE_BYTES:
                self._goal_cache.pop(next(iter(self._goal_cache)))
            self._goal_cache[key] = known
        return known


def _goal_key(goals: Sequence[int], t0: int) -> tuple[int, tuple[int, ...]]:
    return (t0, tuple(sorted({int(g) for g in goals})))


def make_space(field: IntArray, moves: Moves) -> Space:
    """``field`` is T of shape (height, width): walls 0, ``NEVER`` where nothing arrives."""
    if field.ndim != 2:
        raise ScenarioError(
            f"the occupancy field must be 2-D (height, width), got shape {field.shape}",
            field="field",
        )
    height, width = field.shape
    dx = np.asarray(moves.dx, dtype=np.int64)
    dy = np.asarray(moves.dy, dtype=np.int64)
    pad = max(1, int(np.max(np.abs(np.concatenate([dx, dy])))) if len(dx) else 1)
    pwidth = width + 2 * pad
    occ = np.zeros((height + 2 * pad, pwidth), dtype=np.int64)
    occ[pad : pad + height, pad : pad + width] = field
    flat = occ.reshape(-1)
    check = [bool(v) for v in np.asarray(moves.check_corners)]
    return Space(
        occ=flat,
        occ_list=flat.tolist(),
        width=width,
        height=height,
        pad=pad,
        pwidth=pwidth,
        steps=(dy * pwidth + dx).tolist(),
        side_a=[int(x) if c else 0 for x, c in zip(dx.tolist(), check, strict=True)],
        side_b=[int(y) * pwidth if c else 0 for y, c in zip(dy.tolist(), check, strict=True)],
        check=check,
        moves=moves,
    )


@njit
def _reverse_bfs(
    occ: IntArray,
    targets: IntArray,
    t0: int,
    steps: IntArray,
    side_a: IntArray,
    side_b: IntArray,
    check: npt.NDArray[np.bool_],
) -> IntArray:
    """Breadth-first search from the targets along reversed moves (same side cells)."""
    dist = np.full(occ.shape[0], _NEVER, dtype=np.int64)
    queue = np.empty(occ.shape[0], dtype=np.int64)
    head = 0
    tail = 0
    for g in targets:
        if occ[g] > t0 and dist[g] == _NEVER:
            dist[g] = 0
            queue[tail] = g
            tail += 1
    while head < tail:
        q = queue[head]
        head += 1
        for k in range(steps.shape[0]):
            p = q - steps[k]  # a move p -> q by offset k
            if occ[p] <= t0 or dist[p] != _NEVER:
                continue
            if check[k] and (occ[p + side_a[k]] <= t0 or occ[p + side_b[k]] <= t0):
                continue
            dist[p] = dist[q] + 1
            queue[tail] = p
            tail += 1
    return dist

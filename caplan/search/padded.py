"""The field padded with a blocked border, the form every search reads.

Built once per version of the field (``padded_grid``) and shared by every search on it: a search
never copies the field.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from caplan.search.moves import Moves

__all__ = ["PaddedGrid", "padded_grid"]

IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class PaddedGrid:
    """The field padded with a border of T = 0, and the moves as flat offsets into it.

    Treat the arrays as read only: several searches share them.
    """

    occ: IntArray
    pad: int
    pwidth: int
    width: int
    steps: IntArray
    side_a: IntArray
    side_b: IntArray
    moves: Moves

    def flat(self, cell: tuple[int, int]) -> int:
        return (cell[1] + self.pad) * self.pwidth + cell[0] + self.pad

    def xy(self, cells: list[int]) -> IntArray:
        flat = np.asarray(cells[::-1], dtype=np.int64)
        return np.stack([flat % self.pwidth - self.pad, flat // self.pwidth - self.pad], axis=1)

    def fits(self, moves: Moves) -> bool:
        """Whether this grid's flat move offsets are those of ``moves``."""
        return self.moves is moves or (
            np.array_equal(self.side_a, moves.dx)
            and np.array_equal(self.side_b, moves.dy * self.pwidth)
        )


def _pad(occupancy: IntArray, pad: int) -> IntArray:
    """``occupancy`` inside a border of ``pad`` blocked cells, flat (the one copy of the field)."""
    height, width = occupancy.shape
    occ = np.zeros((height + 2 * pad, width + 2 * pad), dtype=np.int64)
    occ[pad : pad + height, pad : pad + width] = occupancy
    return occ.reshape(-1)


def padded_grid(occupancy: IntArray, moves: Moves) -> PaddedGrid:
    """``occupancy`` (H, W) padded for ``moves``; pass it to the searches instead of the field."""
    width = int(occupancy.shape[1])
    pad = max(1, int(np.max(np.abs(moves.offsets))) if len(moves.dx) else 1)
    pwidth = width + 2 * pad
    dx = np.asarray(moves.dx, dtype=np.int64)
    dy = np.asarray(moves.dy, dtype=np.int64)
    return PaddedGrid(
        _pad(occupancy, pad), pad, pwidth, width, dy * pwidth + dx, dx, dy * pwidth, moves
    )

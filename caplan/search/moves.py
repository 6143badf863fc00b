"""The robot's moves as the arrays the search kernels take."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = ["Moves", "moore_moves"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Moves:
    """Move offsets (dx, dy), their Euclidean lengths, and which are checked for corners."""

    dx: IntArray
    dy: IntArray
    length: FloatArray  # Euclidean length of each move
    check_corners: npt.NDArray[np.bool_]  # unit diagonal with corner cutting off

    @classmethod
    def from_offsets(cls, offsets: IntArray, *, corner_cutting: bool) -> Moves:
        """Moves for ``offsets`` (n, 2); unit diagonals checked unless ``corner_cutting``."""
        offsets = np.asarray(offsets, dtype=np.int64).reshape(-1, 2)
        unit_diagonal = (np.abs(offsets[:, 0]) == 1) & (np.abs(offsets[:, 1]) == 1)
        return cls(
            dx=np.ascontiguousarray(offsets[:, 0]),
            dy=np.ascontiguousarray(offsets[:, 1]),
            length=np.hypot(offsets[:, 0], offsets[:, 1]).astype(np.float64),
            check_corners=unit_diagonal & (not corner_cutting),
        )

    @property
    def offsets(self) -> IntArray:
        return np.stack([self.dx, self.dy], axis=1)


def moore_moves(corner_cutting: bool = False) -> Moves:
    """The 8 unit moves with Euclidean lengths, corners checked unless ``corner_cutting``."""
    offsets = np.array(
        [(dx, dy) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dx or dy], dtype=np.int64
    )
    return Moves.from_offsets(offsets, corner_cutting=corner_cutting)

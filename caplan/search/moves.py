"""The robot's moves as the arrays the search kernels take."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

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
        """Moves for ``offsets`` (n, 2); unit diagonals checked unless ``corner_cutting``.

        The same offsets give the same (read-only) object, so what is worked out per ``Moves``
        (the JPS corner rule, the padded grid's fit) is worked out once, not once per plan.
        """
        offsets = np.asarray(offsets, dtype=np.int64).reshape(-1, 2)
        key = (offsets.tobytes(), corner_cutting)
        known = _MADE.get(key)
        if known is not None:
            return known
        unit_diagonal = (np.abs(offsets[:, 0]) == 1) & (np.abs(offsets[:, 1]) == 1)
        moves = cls(
            dx=_frozen(offsets[:, 0]),
            dy=_frozen(offsets[:, 1]),
            length=_frozen(np.hypot(offsets[:, 0], offsets[:, 1]).astype(np.float64)),
            check_corners=_frozen(unit_diagonal & (not corner_cutting)),
        )
        if len(_MADE) >= _MADE_MAX:
            _MADE.clear()
        _MADE[key] = moves
        return moves

    @property
    def offsets(self) -> IntArray:
        return np.stack([self.dx, self.dy], axis=1)


_MADE: dict[tuple[bytes, bool], Moves] = {}
_MADE_MAX = 256  # distinct move sets remembered (a custom neighbourhood per request at worst)


def _frozen(values: npt.NDArray[Any]) -> npt.NDArray[Any]:
    out = np.array(values, order="C")  # a copy: nobody else holds it
    out.setflags(write=False)
    return out


def moore_moves(corner_cutting: bool = False) -> Moves:
    """The 8 unit moves with Euclidean lengths, corners checked unless ``corner_cutting``."""
    offsets = np.array(
        [(dx, dy) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dx or dy], dtype=np.int64
    )
    return Moves.from_offsets(offsets, corner_cutting=corner_cutting)

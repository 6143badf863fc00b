"""Built-in neighbourhoods: Moore and von Neumann of any range, and custom offset lists."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field, field_validator

from caplan.plugin import NeighborhoodPlugin

__all__ = [
    "MAX_OFFSET",
    "MAX_RANGE",
    "Custom",
    "CustomParams",
    "Moore",
    "RangeParams",
    "VonNeumann",
]

MAX_RANGE = 32
MAX_OFFSET = 64

IntArray = npt.NDArray[np.int64]


class RangeParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    range: int = Field(default=1, ge=1, le=MAX_RANGE, description="how far one step reaches")


def _box(k: int) -> tuple[IntArray, IntArray]:
    dy, dx = np.mgrid[-k : k + 1, -k : k + 1]
    return dx.ravel().astype(np.int64), dy.ravel().astype(np.int64)


def _ceil_div(d: npt.NDArray[np.int32], k: int) -> IntArray:
    return (d.astype(np.int64) + (k - 1)) // k


class Moore(NeighborhoodPlugin):
    name = "moore"
    description = "Square neighbourhood: |dx| <= range and |dy| <= range (8 moves at range 1)."
    Params = RangeParams

    pure_offsets = True

    def offsets(self) -> IntArray:
        dx, dy = _box(self.params.range)
        keep = (dx != 0) | (dy != 0)
        return np.stack([dx[keep], dy[keep]], axis=1)

    def distance_through_walls(self, seeds: npt.NDArray[np.bool_]) -> IntArray | None:
        from scipy import ndimage  # here, not at the top: it costs ~0.3 s of every start-up

        # Steps of a range-k Moore neighbourhood to reach a cell = ceil(Chebyshev distance / k).
        cheb = ndimage.distance_transform_cdt(~seeds, metric="chessboard")
        return _ceil_div(cheb, self.params.range)


class VonNeumann(NeighborhoodPlugin):
    name = "von_neumann"
    description = "Diamond neighbourhood: |dx| + |dy| <= range (4 moves at range 1)."
    Params = RangeParams

    pure_offsets = True

    def offsets(self) -> IntArray:
        k = self.params.range
        dx, dy = _box(k)
        keep = ((dx != 0) | (dy != 0)) & (np.abs(dx) + np.abs(dy) <= k)
        return np.stack([dx[keep], dy[keep]], axis=1)

    def distance_through_walls(self, seeds: npt.NDArray[np.bool_]) -> IntArray | None:
        from scipy import ndimage  # lazily, as in Moore

        # Steps of a range-k diamond = ceil(Manhattan distance / k).
        taxi = ndimage.distance_transform_cdt(~seeds, metric="taxicab")
        return _ceil_div(taxi, self.params.range)


class CustomParams(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        # What `caplan plugins --check` checks the plugin with (it has no defaults).
        json_schema_extra={"examples": [{"offsets": [[1, 0], [0, 1], [-1, 0], [0, -1], [2, 1]]}]},
    )
    offsets: list[tuple[int, int]] = Field(
        min_length=1,
        max_length=1024,
        description="[dx, dy] moves; (0, 0) is not allowed",
    )

    @field_validator("offsets")
    @classmethod
    def _valid(cls, offsets: list[tuple[int, int]]) -> list[tuple[int, int]]:
        seen: set[tuple[int, int]] = set()
        for i, (dx, dy) in enumerate(offsets):
            if dx == 0 and dy == 0:
                raise ValueError(f"offset {i} is [0, 0]; a step must move")
            if abs(dx) > MAX_OFFSET or abs(dy) > MAX_OFFSET:
                raise ValueError(
                    f"offset {i} is [{dx}, {dy}]; each component must be within +-{MAX_OFFSET}"
                )
            if (dx, dy) in seen:
                raise ValueError(f"offset {i} [{dx}, {dy}] is listed twice")
            seen.add((dx, dy))
        return offsets


class Custom(NeighborhoodPlugin):
    name = "custom"
    description = "Any list of [dx, dy] offsets (may be asymmetric, e.g. downwind spread)."
    Params = CustomParams

    pure_offsets = True

    def offsets(self) -> IntArray:
        return np.asarray(self.params.offsets, dtype=np.int64).reshape(-1, 2)

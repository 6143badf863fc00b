"""Static walls from the scenario's grid (MovingAI characters or blocked cells).

The MovingAI file readers are in ``caplan.io.movingai``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from caplan.errors import ScenarioError
from caplan.scenario import BLOCKED_CHARS, Grid

__all__ = ["walls_array", "walls_rows"]

BoolGrid = npt.NDArray[np.bool_]


def walls_array(grid: Grid) -> BoolGrid:
    """A ``(height, width)`` bool array, True where a static wall stands."""
    height, width = grid.shape
    if grid.walls is not None:
        raw = np.frombuffer("".join(grid.walls).encode("ascii"), dtype=np.uint8)
        blocked = np.zeros(256, dtype=np.bool_)
        blocked[[ord(c) for c in BLOCKED_CHARS]] = True
        return blocked[raw].reshape(height, width)
    walls = np.zeros((height, width), dtype=np.bool_)
    for i, (x, y) in enumerate(grid.blocked or []):
        if not (0 <= x < width and 0 <= y < height):
            raise ScenarioError(
                f"blocked cell [{x}, {y}] is outside the {width}x{height} grid",
                field=f"grid.blocked[{i}]",
                code="OUTSIDE_GRID",
            )
        walls[y, x] = True
    return walls


def walls_rows(walls: BoolGrid) -> list[str]:
    """The inverse of ``walls_array``: rows of ``@`` and ``.``."""
    return ["".join("@" if v else "." for v in row) for row in walls]

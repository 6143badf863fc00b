"""Static walls: from the scenario's grid, and from MovingAI ``.map`` / ``.scen`` files.

Format of the benchmark files (Sturtevant, "Benchmarks for Grid-Based Pathfinding", 2012,
https://movingai.com/benchmarks/formats.html): a ``.map`` is ``type octile``, ``height H``,
``width W``, ``map`` and H rows; a ``.scen`` is ``version 1`` then one row per problem:
bucket, map, width, height, start x, start y, goal x, goal y, optimal length.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from caplan.errors import ScenarioError
from caplan.scenario import BLOCKED_CHARS, Grid

__all__ = [
    "ScenRow",
    "read_movingai_map",
    "read_movingai_scen",
    "walls_array",
    "walls_rows",
]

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


def read_movingai_map(path: str | Path) -> list[str]:
    """The rows of a MovingAI ``.map`` file (LF or CRLF line ends)."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="ascii").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read map file {path}: {exc}", field="grid.movingai") from None
    header: dict[str, str] = {}
    for i, line in enumerate(lines):
        key, _, value = line.strip().partition(" ")
        if key == "map":
            rows = [row.rstrip() for row in lines[i + 1 :] if row.strip()]
            break
        header[key] = value.strip()
    else:
        raise ScenarioError(f"{path}: no 'map' line; not a MovingAI map", field="grid.movingai")
    try:
        height, width = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        raise ScenarioError(
            f"{path}: header needs integer 'height' and 'width' lines", field="grid.movingai"
        ) from None
    if len(rows) != height or any(len(r) != width for r in rows):
        raise ScenarioError(
            f"{path}: header says {width}x{height} but the body is "
            f"{max((len(r) for r in rows), default=0)}x{len(rows)}",
            field="grid.movingai",
        )
    return rows


@dataclass(frozen=True, slots=True)
class ScenRow:
    bucket: int
    map_name: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float


def read_movingai_scen(path: str | Path) -> list[ScenRow]:
    """Every problem row of a MovingAI ``.scen`` file."""
    rows: list[ScenRow] = []
    for line in Path(path).read_text(encoding="ascii").splitlines():
        parts = line.split()
        if len(parts) != 9:
            continue  # the "version 1" line, blank lines
        b, name, w, h, sx, sy, gx, gy, opt = parts
        rows.append(
            ScenRow(
                int(b), name, int(w), int(h), (int(sx), int(sy)), (int(gx), int(gy)), float(opt)
            )
        )
    return rows

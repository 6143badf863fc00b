"""MovingAI benchmark files: ``.map`` grids and ``.scen`` problem lists.

Format: https://movingai.com/benchmarks/formats.html (Sturtevant 2012). A ``.map`` is
``type octile``, ``height H``, ``width W``, ``map`` and then H rows of W characters; a ``.scen``
has a ``version`` line and then rows of bucket, map, width, height, start x/y, goal x/y and the
optimal length. The MAPF benchmark sets use the same ``.scen`` rows, one agent a row.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from caplan.errors import ScenarioError
from caplan.io.mapf import read_mapf_scen

__all__ = ["ScenRow", "read_movingai_map", "read_movingai_scen"]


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
    """Every problem row of a MovingAI ``.scen`` file.

    One reader serves the single-robot and the MAPF files alike (``caplan.io.mapf``): it
    checks the rows, so a malformed file is a clear error naming its line.
    """
    scen = read_mapf_scen(path)
    return [
        ScenRow(a.bucket, scen.map_name, scen.width, scen.height, a.start, a.goal, a.optimal_length)
        for a in scen.agents
    ]

"""MovingAI MAPF benchmark files (Stern et al., SoCS 2019; https://movingai.com/benchmarks/mapf/).

A ``.scen`` file is a ``version`` line, then one agent a row, tab separated: bucket, map file
name, map width, map height, start x, start y, goal x, goal y, optimal single-agent length.
A MAPF instance with k agents is the first k rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from caplan.errors import ScenarioError

__all__ = ["MapfAgent", "MapfScenario", "read_mapf_scen"]


@dataclass(frozen=True)
class MapfAgent:
    bucket: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float


@dataclass(frozen=True)
class MapfScenario:
    path: Path
    map_name: str  # the map column (a file name, next to the scen file)
    width: int
    height: int
    agents: list[MapfAgent]

    @property
    def map_path(self) -> Path:
        return self.path.parent / self.map_name


def read_mapf_scen(path: str | Path, agents: int | None = None) -> MapfScenario:
    """The first ``agents`` rows (all when None) of a MAPF ``.scen`` file."""
    path = Path(path)
    where = "mapf_scen"
    try:
        lines = path.read_text(encoding="ascii").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read scen file {path}: {exc}", field=where) from None
    if not lines or not lines[0].strip().startswith("version"):
        raise ScenarioError(f"{path}: the first line must be 'version N'", field=where)
    if agents is not None and agents < 1:
        raise ScenarioError(f"agents must be at least 1, got {agents}", field="agents")
    rows: list[MapfAgent] = []
    header: tuple[str, int, int] | None = None
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        if agents is not None and len(rows) >= agents:
            break
        agent, meta = _row(path, number, line)
        if header is None:
            header = meta
        elif meta != header:
            raise ScenarioError(
                f"{path}:{number}: map {meta} differs from the first row's {header}", field=where
            )
        rows.append(agent)
    if header is None:
        raise ScenarioError(f"{path}: no agent rows", field=where)
    if agents is not None and len(rows) < agents:
        raise ScenarioError(
            f"{path} has {len(rows)} agent rows, fewer than the {agents} asked for",
            field="agents",
        )
    return MapfScenario(path, header[0], header[1], header[2], rows)


def _row(path: Path, number: int, line: str) -> tuple[MapfAgent, tuple[str, int, int]]:
    parts = line.split("\t") if "\t" in line else line.split()
    if len(parts) != 9:
        raise ScenarioError(
            f"{path}:{number}: expected 9 columns (bucket, map, width, height, sx, sy, gx, gy, "
            f"length), got {len(parts)}",
            field="mapf_scen",
        )
    try:
        bucket, width, height, sx, sy, gx, gy = (int(parts[i]) for i in (0, 2, 3, 4, 5, 6, 7))
        length = float(parts[8])
    except ValueError:
        raise ScenarioError(
            f"{path}:{number}: columns 1 and 3-8 must be integers, 9 a number: {line!r}",
            field="mapf_scen",
        ) from None
    for name, v, top in (
        ("sx", sx, width),
        ("sy", sy, height),
        ("gx", gx, width),
        ("gy", gy, height),
    ):
        if not 0 <= v < top:
            raise ScenarioError(
                f"{path}:{number}: {name} = {v} is outside the {width}x{height} map",
                field="mapf_scen",
            )
    agent = MapfAgent(bucket, (sx, sy), (gx, gy), length)
    return agent, (parts[1].strip(), width, height)

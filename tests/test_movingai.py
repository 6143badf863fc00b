"""MovingAI benchmark rows reproduce their published optimal length (no obstacles, no corners cut).

The data sits in ``../shared/data/movingai`` beside the repository (see SOURCES.md there): twelve
maps with their scenario files. From every map the same rows are taken each run - a few rows
from each of several buckets spread over the map's range of path lengths - and planned through
caplan's public ``plan`` on the map as a MovingAI grid, as ``caplan plan --map`` reads it.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from reference import astar_static, walls_of

import caplan
from caplan.io.movingai import ScenRow, read_movingai_map, read_movingai_scen

MAPS = [
    "arena",
    "empty-16-16",
    "random-32-32-20",
    "maze-32-32-2",
    "room-64-64-8",
    "den312d",
    "maze-128-128-10",
    "warehouse-10-20-10-2-1",
    "lak303d",
    "Berlin_0_256",
    "AR0011SR",
    "orz900d",
]
# Not imported from conftest: tests/api/conftest.py shadows that module name on sys.path.
SHARED_DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data"
ROWS_PER_MAP = 18
REL_TOL = 1e-6


def scen_file(directory: Path, name: str) -> Path:
    single = directory / f"{name}.map.scen"
    return single if single.exists() else directory / f"{name}-random-1.scen"


def pick_rows(rows: list[ScenRow], n: int = ROWS_PER_MAP) -> list[ScenRow]:
    """A deterministic spread: ``n`` rows evenly spaced through the rows sorted by bucket, so
    from the shortest problems of the map to the longest."""
    ordered = sorted(rows, key=lambda r: r.bucket)  # stable: file order within a bucket
    idx = sorted({round(i * (len(ordered) - 1) / (n - 1)) for i in range(n)})
    return [ordered[i] for i in idx]


def plan_row(walls: list[str], row: ScenRow, planner: str) -> caplan.Result:
    return caplan.plan(
        {
            "grid": {"walls": walls},
            "start": list(row.start),
            "goal": list(row.goal),
            "robot": {"neighborhood": "moore", "corner_cutting": False},
            "planner": {"name": planner},
        }
    )


@pytest.mark.parametrize("name", MAPS)
def test_published_optimal_lengths(name: str, movingai_dir: Path) -> None:
    walls = read_movingai_map(movingai_dir / f"{name}.map")
    rows = read_movingai_scen(scen_file(movingai_dir, name))
    picked = pick_rows(rows)
    assert len(picked) == ROWS_PER_MAP
    assert len({r.bucket for r in picked}) >= min(5, len({r.bucket for r in rows}))
    assert len(walls) == picked[0].height and len(walls[0]) == picked[0].width
    wrong = []
    for row in picked:
        res = plan_row(walls, row, "adaptive")
        ok = res.status == "reached" and math.isclose(
            res.path_length, row.optimal_length, rel_tol=REL_TOL, abs_tol=1e-9
        )
        if not ok:
            wrong.append((row, res.status, res.path_length))
    assert not wrong, wrong


def test_at_least_200_rows_across_all_12_maps(movingai_dir: Path) -> None:
    maps = {p.stem for p in movingai_dir.glob("*.map")}
    assert maps == set(MAPS)
    assert len(MAPS) * ROWS_PER_MAP >= 200


@pytest.mark.parametrize("name", ["arena", "empty-16-16", "random-32-32-20", "maze-32-32-2"])
def test_exact_length_and_reference_astar_agree(name: str, movingai_dir: Path) -> None:
    """On the small maps the label search and a plain heapq A* give the published lengths too."""
    walls = read_movingai_map(movingai_dir / f"{name}.map")
    grid = walls_of({"walls": walls})
    for row in pick_rows(read_movingai_scen(scen_file(movingai_dir, name)), 8):
        res = plan_row(walls, row, "exact_length")
        assert res.status == "reached"
        assert math.isclose(res.path_length, row.optimal_length, rel_tol=REL_TOL), row
        ref = astar_static(grid, row.start, row.goal)
        assert ref is not None and math.isclose(ref, row.optimal_length, rel_tol=REL_TOL), row


def test_data_is_found_beside_the_repository(repo_root: Path, movingai_dir: Path) -> None:
    assert movingai_dir == repo_root.parent / "shared" / "data" / "movingai"
    assert (movingai_dir / "SOURCES.md").is_file()

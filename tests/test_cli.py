"""``caplan plan`` / ``predict`` / ``plugins`` through the installed console script."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import caplan

SCRIPT = shutil.which("caplan", path=str(Path(sys.executable).parent)) or shutil.which("caplan")


def caplan_cmd(*args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    assert SCRIPT is not None, "the caplan console script is not installed"
    env = {k: v for k, v in os.environ.items() if k != "CAPLAN_DEBUG"}
    return subprocess.run(
        [SCRIPT, *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=120,
        check=False,
    )


def write(path: Path, data: Any) -> Path:
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


SMALL: dict[str, Any] = {
    "grid": {"walls": ["......", "..@...", "......"]},
    "start": [0, 0],
    "goal": [5, 2],
    "obstacles": [{"id": "fire", "cells": [[5, 0]], "rate": 0.2}],
}


def assert_one_line_error(proc: subprocess.CompletedProcess[str], *words: str) -> str:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert lines[0].startswith("caplan: error"), lines[0]
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


# -- plan ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("planner", ["adaptive", "exact_time", "exact_length"])
def test_plan_prints_the_result(tmp_path: Path, planner: str) -> None:
    scenario = write(tmp_path / "s.json", SMALL)
    out = tmp_path / "result.json"
    proc = caplan_cmd("plan", scenario, "--planner", planner, "-o", out)
    assert proc.returncode == 0, proc.stderr
    printed = json.loads(proc.stdout)
    assert json.loads(out.read_text()) == printed
    assert printed["planner"] == planner and printed["status"] == "reached"
    assert printed["trajectory"][0] == [0, 0] and printed["trajectory"][-1] == [5, 2]
    expected = caplan.plan(SMALL, planner=planner).model_dump(mode="json")
    for key in ("status", "arrival_time", "path_length", "trajectory", "verified"):
        assert printed[key] == expected[key]


def test_plan_the_shipped_quickstart(repo_root: Path) -> None:
    proc = caplan_cmd("plan", repo_root / "examples" / "quickstart.json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["verified"]["collision_free"] is True


CRLF_MAP = "type octile\r\nheight 3\r\nwidth 6\r\nmap\r\n......\r\n.@@@..\r\n......"  # no final EOL


def test_plan_with_a_crlf_movingai_map(tmp_path: Path) -> None:
    (tmp_path / "room.map").write_bytes(CRLF_MAP.encode("ascii"))
    scenario = write(
        tmp_path / "s.json", {"start": [0, 1], "goal": [5, 1], "planner": {"name": "exact_length"}}
    )
    proc = caplan_cmd("plan", scenario, "--map", tmp_path / "room.map")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["status"] == "reached"
    cells = {tuple(c) for c in result["trajectory"]}
    assert not cells & {(1, 1), (2, 1), (3, 1)}  # the wall row of the map is respected
    # Round the wall without cutting its corners: up, four along row 0, one diagonal down.
    assert result["path_length"] == pytest.approx(5 + 2**0.5)


def test_plan_with_grid_movingai_relative_to_the_scenario(tmp_path: Path) -> None:
    maps = tmp_path / "maps"
    maps.mkdir()
    (maps / "room.map").write_bytes(CRLF_MAP.replace("\r\n", "\n").encode("ascii"))
    scenario = write(
        tmp_path / "s.json",
        {"grid": {"movingai": "maps/room.map"}, "start": [0, 1], "goal": [5, 1]},
    )
    proc = caplan_cmd("plan", scenario, cwd=maps)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["status"] == "reached"


def test_bad_map_file_is_one_line(tmp_path: Path) -> None:
    (tmp_path / "bad.map").write_text("type octile\nheight 3\nwidth 6\nmap\n......\n", "ascii")
    scenario = write(tmp_path / "s.json", {"start": [0, 0], "goal": [1, 0]})
    assert_one_line_error(caplan_cmd("plan", scenario, "--map", tmp_path / "bad.map"), "6x1")
    assert_one_line_error(caplan_cmd("plan", scenario, "--map", tmp_path / "missing.map"))


BAD_SCENARIOS: list[tuple[dict[str, Any], list[str]]] = [
    ({"obstacles": [{"cells": [[4, 0]], "rate": -1}]}, ["obstacles[0].rate", "-1"]),
    (
        {"obstacles": [{"cells": [[4, 0]], "rate": 1, "neighborhood": "hex"}]},
        ["UNKNOWN_PLUGIN", "'hex'"],
    ),
    ({"start": [9, 9]}, ["OUTSIDE_GRID", "start", "[9, 9]"]),
    ({"goal": [2, 1]}, ["GOAL_OCCUPIED", "goal"]),
    ({"grid": {"walls": ["......", "..x...", "......"]}}, ["row 1", "column 2"]),
    ({"planner": {"heuristic": "manhattan"}}, ["planner.heuristic", "allow_inadmissible"]),
]


def test_plan_bad_scenario_is_one_line(tmp_path: Path) -> None:
    paths = [
        write(tmp_path / f"s{i}.json", {**SMALL, **change})
        for i, (change, _) in enumerate(BAD_SCENARIOS)
    ]
    with ThreadPoolExecutor(max_workers=3) as pool:  # each run starts a Python: overlap them
        procs = list(pool.map(lambda p: caplan_cmd("plan", p), paths))
    for proc, (_, words) in zip(procs, BAD_SCENARIOS, strict=True):
        assert_one_line_error(proc, *words)


def test_plan_unreadable_inputs_are_one_line(tmp_path: Path) -> None:
    assert_one_line_error(caplan_cmd("plan", tmp_path / "nope.json"), "nope.json")
    broken = tmp_path / "broken.json"
    broken.write_text('{"grid": ', encoding="utf-8")
    assert_one_line_error(caplan_cmd("plan", broken), "not valid JSON", "line 1")
    listed = write(tmp_path / "list.json", [1, 2])
    assert_one_line_error(caplan_cmd("plan", listed), "JSON object")


# -- predict ---------------------------------------------------------------------------------------


def test_predict_prints_the_occupancy(tmp_path: Path) -> None:
    scenario = write(tmp_path / "s.json", SMALL)
    times = [0, 2, 5, 40]
    with ThreadPoolExecutor(max_workers=3) as pool:
        procs = list(pool.map(lambda at: caplan_cmd("predict", scenario, "--at", str(at)), times))
    for at, proc in zip(times, procs, strict=True):
        assert proc.returncode == 0, proc.stderr
        printed = json.loads(proc.stdout)
        assert printed["time"] == at
        assert set("".join(printed["occupied"])) <= {"@", "."}
        grid = np.array([[ch == "@" for ch in row] for row in printed["occupied"]])
        assert np.array_equal(grid, caplan.predict(SMALL, at))


def test_predict_negative_time_is_one_line(tmp_path: Path) -> None:
    scenario = write(tmp_path / "s.json", SMALL)
    assert_one_line_error(caplan_cmd("predict", scenario, "--at", "-1"), "at")


# -- plugins ---------------------------------------------------------------------------------------


def test_plugins_lists_the_built_ins() -> None:
    proc = caplan_cmd("plugins")
    assert proc.returncode == 0, proc.stderr
    for name in (
        "moore",
        "von_neumann",
        "custom",
        "octile",
        "euclidean",
        "chebyshev",
        "manhattan",
        "zero",
        "paper",
        "fixed",
    ):
        assert name in proc.stdout
    proc = caplan_cmd("plugins", "--json")
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(proc.stdout)
    found = {(r["group"], r["name"]) for r in rows if r["status"] == "ok"}
    assert ("caplan.neighborhoods", "moore") in found
    assert ("caplan.heuristics", "octile") in found
    assert ("caplan.step_policies", "paper") in found
    fixed = next(r for r in rows if r["name"] == "fixed")
    assert "steps" in json.dumps(fixed["parameters"])


def test_no_command_is_a_usage_error() -> None:
    proc = caplan_cmd()
    assert proc.returncode == 2 and "usage" in proc.stderr and "Traceback" not in proc.stderr


# -- limits ----------------------------------------------------------------------------------------


def test_max_cells_lowers_and_raises_the_grid_limit(tmp_path: Path) -> None:
    small = write(tmp_path / "small.json", SMALL)  # 18 cells
    assert_one_line_error(caplan_cmd("plan", small, "--max-cells", "10"), "grid", "10")
    assert_one_line_error(caplan_cmd("plan", small, "--max-cells", "0"), "--max-cells", "0")
    big = {"grid": {"width": 2100, "height": 2000}, "start": [0, 0], "goal": [5, 5]}
    path = write(tmp_path / "big.json", big)  # 4.2 M cells: over the library's 4 M default
    assert_one_line_error(caplan_cmd("predict", path, "--at", "0"), "grid")
    raised = caplan_cmd("predict", path, "--at", "0", "--max-cells", "5000000")
    assert raised.returncode == 0, raised.stderr
    assert len(json.loads(raised.stdout)["occupied"]) == 2000

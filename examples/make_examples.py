"""Write the paper's four simulations (Charalampous et al. 2012, section 5) as scenarios.

The paper gives grid sizes, obstacle counts and what each figure shows, not coordinates; these
placements are ours, chosen so each scenario shows what its figure shows. Run from the repo root:
``python examples/make_examples.py``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent


def blob(cx: int, cy: int, r: int = 1) -> list[list[int]]:
    """A small square seed centred on (cx, cy)."""
    return [[x, y] for y in range(cy - r, cy + r + 1) for x in range(cx - r, cx + r + 1)]


def open_grid(size: int) -> dict[str, Any]:
    return {"width": size, "height": size, "blocked": []}


def added(at: int, ob: dict[str, Any]) -> dict[str, Any]:
    """A surprise: the planner learns of ``ob`` at time ``at``."""
    return {"at": at, "type": "add_obstacle", "obstacle": ob}


def obstacle(oid: str, cx: int, cy: int, rate: float, r: int = 1, **extra: Any) -> dict[str, Any]:
    return {"id": oid, "cells": blob(cx, cy, r), "rate": rate, **extra}


SCENARIOS: dict[str, dict[str, Any]] = {
    "paper-fig1-two-obstacles": {
        "name": "Paper figure 1",
        "description": "100x100, two obstacles with their own rates; the robot curves between "
        "them, then runs straight to the goal.",
        "grid": open_grid(100),
        "start": [8, 92],
        "goal": [92, 8],
        "obstacles": [
            obstacle("A", 36, 50, 0.25, 2, max_extent=14),
            obstacle("B", 62, 66, 0.15, 2, max_extent=16),
        ],
    },
    "paper-fig2-four-obstacles-one-added": {
        "name": "Paper figure 2",
        "description": "100x100, four obstacles with their own rates; a fifth appears in the "
        "north-east mid-run. Its segment to its neighbour does not cross the robot's path, so "
        "the step policy leaves that pair out.",
        "grid": open_grid(100),
        "start": [5, 50],
        "goal": [95, 50],
        "obstacles": [
            obstacle("A", 28, 36, 0.2, max_extent=10),
            obstacle("B", 30, 64, 0.15, max_extent=10),
            obstacle("C", 58, 42, 0.1, max_extent=12),
            obstacle("D", 64, 66, 0.25, max_extent=12),
        ],
        "events": [
            added(15, obstacle("E", 85, 12, 0.3, max_extent=10)),
        ],
    },
    "paper-fig3-six-obstacles": {
        "name": "Paper figure 3",
        "description": "200x200, six obstacles of different rates; at t = 0 nine of the 15 "
        "segments joining them cross the robot's path, so all six enter the step computation.",
        "grid": open_grid(200),
        "start": [10, 190],
        "goal": [190, 10],
        "obstacles": [
            obstacle("A", 55, 105, 0.2, 2, max_extent=15),
            obstacle("B", 135, 105, 0.15, 2, max_extent=15),
            obstacle("C", 40, 40, 0.3, 2, max_extent=25),
            obstacle("D", 160, 160, 0.3, 2, max_extent=25),
            obstacle("E", 175, 65, 0.2, 2, max_extent=15),
            obstacle("F", 25, 150, 0.1, 2, max_extent=15),
        ],
    },
    "paper-fig4-four-plus-two": {
        "name": "Paper figure 4",
        "description": "100x100, four obstacles, two more added later; start and goal almost in "
        "a straight line, and the path only just clears the predicted obstacles.",
        "grid": open_grid(100),
        "start": [5, 50],
        "goal": [95, 53],
        "obstacles": [
            obstacle("A", 25, 44, 0.15, max_extent=8),
            obstacle("B", 45, 60, 0.2, max_extent=9),
            obstacle("C", 62, 45, 0.2, max_extent=9),
            obstacle("D", 80, 60, 0.15, max_extent=7),
        ],
        "events": [
            added(10, obstacle("E", 40, 76, 0.3, max_extent=8)),
            added(30, obstacle("F", 76, 42, 0.2, max_extent=8)),
        ],
    },
    "quickstart": {
        "name": "Quickstart",
        "description": "A small room with a wall and a fire spreading from the corridor.",
        "grid": {
            "walls": [
                "....................",
                "....................",
                "........@@@@........",
                "........@...........",
                "........@...........",
                "........@@@@@@@.....",
                "....................",
                "....................",
                "....................",
                "....................",
            ]
        },
        "start": [1, 8],
        "goal": [18, 1],
        "obstacles": [
            {"id": "fire", "cells": [[12, 7]], "rate": 0.25, "neighborhood": "moore"},
        ],
    },
}


def main() -> None:
    for name, scenario in SCENARIOS.items():
        path = HERE / f"{name}.json"
        path.write_text(json.dumps(scenario, indent=1) + "\n", encoding="utf-8")
        print(path)


if __name__ == "__main__":
    main()

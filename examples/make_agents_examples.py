"""Write the many-agent examples (SPEC section 11) as scenarios. Run from the repository root:
``python examples/make_agents_examples.py``.

* ``fleet-warehouse-fire.json``: six robots cross a small warehouse to their stations (``stay``)
  while a fire spreads from a shelf aisle; the placements are ours.
* ``agents/evacuation-room.json``: 200 people leave room-64-64-8 (MovingAI MAPF benchmark map, in
  ``data/movingai``) through any of three exits while two fires spread room to room through the
  doors (``through_walls: false``). Starts are drawn with a fixed seed from the free cells at
  least 6 cells from both fires. It sits in ``examples/agents/``, not beside the others: some
  people are trapped (``no_path``), and every ``examples/*.json`` is also an OpenAPI request
  example that must plan to ``reached``.
"""

from __future__ import annotations

import json
import random
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent
ROOM_MAP = HERE.parent / "data" / "movingai" / "room-64-64-8.map"

WAREHOUSE = [
    "................",
    ".@@@@.@@@@.@@@@.",
    "................",
    ".@@@@.@@@@.@@@@.",
    "................",
    ".@@@@.@@@@.@@@@.",
    "................",
    "................",
    "................",
    "................",
]


def fleet() -> dict[str, Any]:
    starts = [[0, 0], [0, 2], [0, 4], [0, 6], [0, 8], [0, 9]]
    stations = [[15, 9], [15, 7], [15, 5], [15, 3], [15, 1], [12, 9]]
    return {
        "name": "Fleet: six robots and a fire",
        "description": "Six robots cross a warehouse to their stations and park there (stay) "
        "while a fire spreads from the middle shelf aisle, one ring every 5 steps; each robot "
        "keeps a step ahead of it (robot.margin 1) and clear of the others.",
        "grid": {"walls": WAREHOUSE},
        "agents": [
            {"id": f"robot{i}", "start": s, "goal": g}
            for i, (s, g) in enumerate(zip(starts, stations, strict=True))
        ],
        "multi": {"at_goal": "stay"},
        "obstacles": [{"id": "fire", "cells": [[7, 4]], "rate": 0.2, "through_walls": False}],
        "robot": {"margin": 1},
    }


def read_map(path: Path) -> list[str]:
    lines = path.read_text(encoding="ascii").splitlines()
    return [row for row in lines[lines.index("map") + 1 :] if row]


def evacuation(agents: int = 200, seed: int = 7) -> dict[str, Any]:
    walls = read_map(ROOM_MAP)
    fires = [(20, 21), (45, 43)]
    exits = [[3, 0], [63, 31], [33, 63]]
    free = [
        (x, y)
        for y, row in enumerate(walls)
        for x, ch in enumerate(row)
        if ch == "."
        and all(max(abs(x - fx), abs(y - fy)) >= 6 for fx, fy in fires)
        and [x, y] not in exits
    ]
    starts = random.Random(seed).sample(free, agents)
    return {
        "name": "Evacuation: 200 people, 3 exits, 2 fires",
        "description": "room-64-64-8 (MovingAI MAPF benchmark map): 200 people leave through "
        "any of three exits while two fires spread through the doors, one ring every 4 steps; "
        "each person keeps 2 steps ahead of the fire (robot.margin).",
        "grid": {"walls": walls},
        "agents": [{"id": f"p{i}", "start": list(s), "goal": exits} for i, s in enumerate(starts)],
        "multi": {"at_goal": "leave", "order": "given"},
        "obstacles": [
            {"id": f"fire{i}", "cells": [list(c)], "rate": 0.25, "through_walls": False}
            for i, c in enumerate(fires)
        ],
        "robot": {"neighborhood": "moore", "margin": 2},
        "limits": {"max_time": 1000},
    }


def write(name: str, scenario: dict[str, Any]) -> None:
    path = HERE / f"{name}.json"
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(scenario, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    write("fleet-warehouse-fire", fleet())
    write("agents/evacuation-room", evacuation())

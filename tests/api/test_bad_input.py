"""The bad-input catalogue: garbage sent to a real ``caplan serve`` is a clear 4xx, never a 500.

Every case asserts the three things a client needs - a stable error ``code``, the ``field`` path
and a message a person understands (here: it names the problem, given as a fragment) - and that
the status is the documented one. A broken plugin is installed for the server (a dist-info whose
module fails to import) so choosing it can be tried too.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest

from benchmarks.load import Server

WALLS = [
    "..........",
    "..@@......",
    "..@@......",
    "..........",
    "......@...",
    "..........",
]
BASE: dict[str, Any] = {
    "grid": {"walls": WALLS},
    "start": [0, 0],
    "goal": [9, 5],
    "obstacles": [{"id": "fire", "cells": [[5, 2]], "rate": 0.5}],
}
MAX_BODY = 1_000_000
MAX_CELLS = 250_000
SERVER_ENV = {
    "CAPLAN_MAX_BODY_BYTES": str(MAX_BODY),
    "CAPLAN_MAX_CELLS": str(MAX_CELLS),
    "CAPLAN_MAX_OBSTACLES": "50",
    "CAPLAN_MAX_EVENTS": "50",
    "CAPLAN_MAX_TIME": "100000",
    "CAPLAN_MAX_JSON_DEPTH": "32",
}


def variant(**changes: Any) -> dict[str, Any]:
    """BASE with dotted paths replaced: ``variant(**{"obstacles.0.rate": 0})``; None deletes."""
    data = copy.deepcopy(BASE)
    for path, value in changes.items():
        *parents, last = path.split(".")
        node: Any = data
        for part in parents:
            node = node[int(part)] if isinstance(node, list) else node[part]
        key: Any = int(last) if isinstance(node, list) else last
        if value is None and not isinstance(node, list):
            del node[key]
        else:
            node[key] = value
    return data


def raw(text: str) -> bytes:
    return text.encode()


def event(**fields: Any) -> dict[str, Any]:
    return variant(events=[fields])


def nested(depth: int) -> bytes:
    """A scenario whose ``description`` is ``depth`` arrays deep (valid JSON, silly shape)."""
    body = json.dumps({**BASE, "description": "X"})
    return body.replace('"X"', "[" * depth + "1" + "]" * depth).encode()


@dataclass(frozen=True)
class Case:
    id: str
    body: bytes | dict[str, Any] | Callable[[], bytes]
    status: int
    code: str
    field: str | None
    fragment: str  # the message must say this (case-insensitive)
    path: str = "/v1/plan"
    method: str = "POST"

    def content(self) -> bytes:
        if callable(self.body):
            return self.body()
        if isinstance(self.body, bytes):
            return self.body
        return json.dumps(self.body).encode()


BAD = "INVALID_SCENARIO"
CASES = [
    # The body itself.
    Case("malformed-json", raw('{"grid": '), 422, "MALFORMED_JSON", None, "not valid JSON"),
    Case("trailing-garbage", raw('{"grid": {}} x'), 422, "MALFORMED_JSON", None, "Extra data"),
    Case("empty-body", b"", 422, "MALFORMED_JSON", None, "empty"),
    Case("not-utf8", b'{"name": "\xff\xfe"}', 422, "MALFORMED_JSON", None, "UTF-8"),
    Case("array-not-object", raw("[1, 2]"), 422, BAD, None, "JSON object"),
    Case("null-body", raw("null"), 422, BAD, None, "JSON object"),
    Case("unknown-field", variant(colour="red"), 422, BAD, "colour", "Extra inputs"),
    Case(
        "body-over-limit",
        lambda: b'{"name": "' + b"x" * MAX_BODY + b'"}',
        413,
        "TOO_LARGE",
        None,
        "over the limit",
    ),
    Case("deep-nesting", lambda: nested(40), 413, "TOO_LARGE", None, "nested"),
    Case("very-deep-nesting", lambda: nested(100_000), 413, "TOO_LARGE", None, "nested"),
    # Types and shapes.
    Case("start-not-a-cell", variant(start="a"), 422, BAD, "start", "valid"),
    Case("start-one-number", variant(start=[1]), 422, BAD, "start[1]", "required"),
    Case("start-float", variant(start=[1.5, 2]), 422, BAD, "start[0]", "integer"),
    Case("walls-a-string", variant(**{"grid.walls": "...."}), 422, BAD, "grid.walls", "valid list"),
    Case(
        "ragged-rows",
        variant(**{"grid.walls": [*WALLS[:3], "...", *WALLS[4:]]}),
        422,
        BAD,
        "grid.walls",
        "row 3 has 3 characters",
    ),
    Case(
        "unknown-character",
        variant(**{"grid.walls": [*WALLS[:2], "..@@..X...", *WALLS[3:]]}),
        422,
        BAD,
        "grid.walls",
        "row 2, column 6",
    ),
    Case("no-rows", variant(**{"grid.walls": []}), 422, BAD, "grid.walls", "at least one row"),
    Case(
        "zero-width",
        variant(grid={"width": 0, "height": 4}),
        422,
        BAD,
        "grid.width",
        "greater than or equal to 1",
    ),
    Case("walls-and-blocked", variant(**{"grid.blocked": [[1, 1]]}), 422, BAD, "grid", "not both"),
    Case(
        "huge-row",
        lambda: json.dumps(
            variant(**{"grid.walls": ["." * (MAX_CELLS + 1)]}, start=[0, 0], goal=[1, 0])
        ).encode(),
        413,
        "TOO_LARGE",
        "grid",
        "more than the limit",
    ),
    Case(
        "grid-over-cell-limit",
        variant(grid={"width": 1000, "height": 1000}),
        413,
        "TOO_LARGE",
        "grid",
        "more than the limit",
    ),
    Case(
        "through-walls-not-bool",
        variant(**{"obstacles.0.through_walls": "often"}),
        422,
        BAD,
        "obstacles[0].through_walls",
        "boolean",
    ),
    # Start and goal.
    Case("start-outside", variant(start=[10, 0]), 422, "OUTSIDE_GRID", "start", "outside"),
    Case("start-negative", variant(start=[-1, 0]), 422, "OUTSIDE_GRID", "start", "outside"),
    Case("goal-outside", variant(goal=[3, 60]), 422, "OUTSIDE_GRID", "goal", "outside"),
    Case("start-on-wall", variant(start=[2, 1]), 422, "START_OCCUPIED", "start", "on a wall"),
    Case("goal-on-wall", variant(goal=[6, 4]), 422, "GOAL_OCCUPIED", "goal", "on a wall"),
    Case(
        "start-in-obstacle",
        variant(start=[5, 2]),
        422,
        "START_OCCUPIED",
        "start",
        "occupied at t=0",
    ),
    Case("goal-in-obstacle", variant(goal=[5, 2]), 422, "GOAL_OCCUPIED", "goal", "occupied at t=0"),
    Case(
        "start-in-hazard",
        variant(hazards=[{"arrival": [[0] * 10] + [[None] * 10] * 5, "per_step": 1}]),
        422,
        "START_OCCUPIED",
        "start",
        "occupied at t=0",
    ),
    # Obstacles.
    Case(
        "rate-zero",
        variant(**{"obstacles.0.rate": 0}),
        422,
        BAD,
        "obstacles[0].rate",
        "greater than 0",
    ),
    Case(
        "rate-negative",
        variant(**{"obstacles.0.rate": -1}),
        422,
        BAD,
        "obstacles[0].rate",
        "greater than 0",
    ),
    Case(
        "rate-nan",
        lambda: json.dumps(variant(**{"obstacles.0.rate": float("nan")})).encode(),
        422,
        BAD,
        "obstacles[0].rate",
        "finite",
    ),
    Case(
        "rate-infinity",
        lambda: json.dumps(variant(**{"obstacles.0.rate": float("inf")})).encode(),
        422,
        BAD,
        "obstacles[0].rate",
        "finite",
    ),
    Case(
        "rate-1e308",
        variant(**{"obstacles.0.rate": 1e308}),
        422,
        BAD,
        "obstacles[0].rate",
        "less than or equal to",
    ),
    Case(
        "rate-a-string",
        variant(**{"obstacles.0.rate": "fast"}),
        422,
        BAD,
        "obstacles[0].rate",
        "valid number",
    ),
    Case(
        "appears-at-huge",
        variant(**{"obstacles.0.appears_at": 10**19}),
        422,
        BAD,
        "obstacles[0].appears_at",
        "less than or equal to",
    ),
    Case(
        "empty-seed",
        variant(**{"obstacles.0.cells": []}),
        422,
        BAD,
        "obstacles[0].cells",
        "at least 1",
    ),
    Case(
        "seed-outside",
        variant(**{"obstacles.0.cells": [[5, 2], [40, 1]]}),
        422,
        "OUTSIDE_GRID",
        "obstacles[0].cells[1]",
        "outside",
    ),
    Case(
        "duplicate-ids",
        variant(
            obstacles=[
                {"id": "a", "cells": [[5, 2]], "rate": 1},
                {"id": "a", "cells": [[8, 1]], "rate": 1},
            ]
        ),
        422,
        BAD,
        "obstacles[1].id",
        "used twice",
    ),
    Case(
        "too-many-obstacles",
        variant(obstacles=[{"cells": [[5, 2]], "rate": 1}] * 51),
        413,
        "TOO_LARGE",
        "obstacles",
        "more than the limit",
    ),
    Case(
        "hazard-step-overflow",
        variant(hazards=[{"arrival": [[1e308] * 10] * 6, "per_step": 1e-308}]),
        422,
        BAD,
        "hazards[0]",
        "steps away",
    ),
    Case(
        "hazard-wrong-size",
        variant(hazards=[{"arrival": [[5] * 3] * 3, "per_step": 1}]),
        422,
        BAD,
        "hazards[0].arrival",
        "does not resample",
    ),
    Case(
        "hazard-ragged",
        variant(hazards=[{"arrival": [[5] * 10, [5] * 9], "per_step": 1}]),
        422,
        BAD,
        "hazards[0].arrival",
        "row 1 has 9 values",
    ),
    # Plugins and neighbourhoods.
    Case(
        "unknown-neighbourhood",
        variant(**{"obstacles.0.neighborhood": "hexagonal"}),
        422,
        "UNKNOWN_PLUGIN",
        "obstacles[0].neighborhood.name",
        "hexagonal",
    ),
    Case(
        "unknown-heuristic",
        variant(planner={"heuristic": "oracle"}),
        422,
        "UNKNOWN_PLUGIN",
        "planner.heuristic.name",
        "oracle",
    ),
    Case(
        "unknown-step-policy",
        variant(planner={"step_policy": "yolo"}),
        422,
        "UNKNOWN_PLUGIN",
        "planner.step_policy.name",
        "yolo",
    ),
    Case(
        "unknown-planner",
        variant(planner={"name": "dijkstra"}),
        422,
        "UNKNOWN_PLUGIN",
        "planner.name",
        "adaptive",
    ),
    Case(
        "broken-plugin",
        variant(**{"obstacles.0.neighborhood": "broken"}),
        422,
        "PLUGIN_BROKEN",
        "obstacles[0].neighborhood.name",
        "failed to import",
    ),
    Case(
        "custom-zero-offset",
        variant(**{"obstacles.0.neighborhood": {"name": "custom", "offsets": [[1, 0], [0, 0]]}}),
        422,
        BAD,
        "obstacles[0].neighborhood.offsets",
        "a step must move",
    ),
    Case(
        "custom-huge-offset",
        variant(**{"obstacles.0.neighborhood": {"name": "custom", "offsets": [[10**9, 0]]}}),
        422,
        BAD,
        "obstacles[0].neighborhood.offsets",
        "within",
    ),
    Case(
        "robot-custom-zero",
        variant(robot={"neighborhood": {"name": "custom", "offsets": [[0, 0]]}}),
        422,
        BAD,
        "robot.neighborhood.offsets",
        "a step must move",
    ),
    Case(
        "moore-range-huge",
        variant(**{"obstacles.0.neighborhood": {"name": "moore", "range": 10**6}}),
        422,
        BAD,
        "obstacles[0].neighborhood.range",
        "less than or equal to 32",
    ),
    Case(
        "plugin-unknown-param",
        variant(**{"obstacles.0.neighborhood": {"name": "moore", "reach": 2}}),
        422,
        BAD,
        "obstacles[0].neighborhood.reach",
        "Extra inputs",
    ),
    Case(
        "inadmissible-heuristic",
        variant(planner={"name": "exact_time", "heuristic": "euclidean"}),
        422,
        BAD,
        "planner.heuristic",
        "not admissible",
    ),
    # Events.
    Case(
        "event-in-the-past",
        event(at=-1, type="move_goal", goal=[8, 5]),
        422,
        BAD,
        "events[0].at",
        "greater than or equal to 0",
    ),
    Case(
        "event-after-max-time",
        variant(
            events=[{"at": 500, "type": "move_goal", "goal": [8, 5]}], limits={"max_time": 100}
        ),
        422,
        BAD,
        "events[0].at",
        "after limits.max_time",
    ),
    Case(
        "event-appears-before-it-happens",
        event(at=5, type="add_obstacle", obstacle={"cells": [[8, 1]], "rate": 1, "appears_at": 2}),
        422,
        BAD,
        "events[0].obstacle.appears_at",
        "appears when its event happens",
    ),
    Case(
        "event-unknown-type", event(at=3, type="earthquake"), 422, BAD, "events[0]", "add_obstacle"
    ),
    Case(
        "event-goal-on-wall",
        event(at=3, type="move_goal", goal=[2, 2]),
        422,
        "GOAL_OCCUPIED",
        "events[0].goal",
        "on a wall",
    ),
    Case(
        "event-goal-outside",
        event(at=3, type="move_goal", goal=[99, 2]),
        422,
        "OUTSIDE_GRID",
        "events[0].goal",
        "outside",
    ),
    Case(
        "max-time-over-limit",
        variant(limits={"max_time": 10**7}),
        413,
        "TOO_LARGE",
        "limits.max_time",
        "more than the limit",
    ),
    # Files are the command line's business, never the service's.
    Case(
        "movingai-file",
        variant(grid={"movingai": "/etc/passwd"}),
        422,
        BAD,
        "grid.movingai",
        "Extra inputs",
    ),
    # /v1/predict wraps the scenario; fields are prefixed with "scenario".
    Case(
        "predict-negative-at",
        {"scenario": BASE, "at": -3},
        422,
        BAD,
        "at",
        "integer time",
        path="/v1/predict",
    ),
    Case(
        "predict-at-bool",
        {"scenario": BASE, "at": True},
        422,
        BAD,
        "at",
        "integer time",
        path="/v1/predict",
    ),
    Case(
        "predict-at-past-max",
        {"scenario": BASE, "at": 10**12 + 1},
        422,
        BAD,
        "at",
        "integer time",
        path="/v1/predict",
    ),
    Case(
        "predict-scenario-not-object",
        {"scenario": [1, 2], "at": 3},
        422,
        BAD,
        "scenario",
        "JSON object",
        path="/v1/predict",
    ),
    Case("predict-no-scenario", {"at": 3}, 422, BAD, "scenario", "required", path="/v1/predict"),
    Case(
        "predict-bad-start",
        {"scenario": variant(start=[2, 2]), "at": 3},
        422,
        "START_OCCUPIED",
        "scenario.start",
        "on a wall",
        path="/v1/predict",
    ),
    # The stream refuses bad input before its first line, as an ordinary 4xx.
    Case(
        "stream-rate-nan",
        lambda: json.dumps(variant(**{"obstacles.0.rate": float("nan")})).encode(),
        422,
        BAD,
        "obstacles[0].rate",
        "finite",
        path="/v1/plan/stream",
    ),
    Case(
        "stream-goal-outside",
        variant(goal=[-4, 0]),
        422,
        "OUTSIDE_GRID",
        "goal",
        "outside",
        path="/v1/plan/stream",
    ),
    # HTTP itself.
    Case(
        "unknown-format",
        BASE,
        422,
        "INVALID_REQUEST",
        "format",
        "unknown format",
        path="/v1/plan?format=pdf-of-doom",
    ),
    Case("wrong-method", b"", 405, "METHOD_NOT_ALLOWED", None, "not allowed", method="GET"),
    Case("no-such-endpoint", BASE, 404, "NOT_FOUND", None, "no such endpoint", path="/v1/plot"),
]


def write_broken_plugin(site: Path) -> None:
    """A distribution whose entry point names a module that fails to import."""
    dist = site / "caplan_broken_fixture-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: caplan-broken-fixture\nVersion: 0.1\n"
    )
    (dist / "entry_points.txt").write_text(
        "[caplan.neighborhoods]\nbroken = caplan_broken_fixture:Broken\n"
    )
    (site / "caplan_broken_fixture.py").write_text(
        'raise ImportError("this plugin is broken on purpose (test fixture)")\n'
    )


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    site = tmp_path_factory.mktemp("site")
    write_broken_plugin(site)
    env = {**SERVER_ENV, "PYTHONPATH": str(site)}
    with Server(workers=1, env=env) as running:
        yield running


def test_catalogue_is_big_enough() -> None:
    assert len(CASES) >= 40
    assert len({c.id for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_is_a_clear_4xx(server: Server, case: Case) -> None:
    response = httpx.request(
        case.method,
        server.url + case.path,
        content=case.content(),
        headers={"content-type": "application/json"},
        timeout=60,
    )
    assert response.status_code == case.status, response.text[:500]
    assert response.headers["content-type"].startswith("application/json")
    error = response.json()["error"]
    assert error["code"] == case.code, error
    assert error["field"] == case.field, error
    message = error["message"]
    assert case.fragment.lower() in message.lower(), error
    # Meant for a person: a sentence, not a traceback or a dump of the body.
    assert 10 <= len(message) <= 600, message
    assert "Traceback" not in message and 'File "' not in message


def test_server_still_plans_after_the_catalogue(server: Server) -> None:
    response = httpx.post(f"{server.url}/v1/plan", json=BASE, timeout=60)
    assert response.status_code == 200
    assert response.json()["status"] in {"reached", "no_path"}

"""Every validation of issue 2: a caplan error naming the field and the value, never a crash."""

from __future__ import annotations

import copy
import math
from typing import Any

import pytest

import caplan
from caplan.errors import CaplanError, ScenarioError, UnknownPluginError


def base(**changes: Any) -> dict[str, Any]:
    sc: dict[str, Any] = {
        "grid": {"walls": ["....", ".@..", "...."]},
        "start": [0, 0],
        "goal": [3, 2],
    }
    sc.update(copy.deepcopy(changes))
    return sc


def refuse(
    sc: dict[str, Any],
    *,
    field: str,
    says: list[str],
    code: str = "INVALID_SCENARIO",
    kind: type[CaplanError] = ScenarioError,
) -> CaplanError:
    """plan, prepare and predict all refuse ``sc`` with the same error - except that predict,
    which compiles the fields alone, takes a scenario whose robot or planner is wrong."""
    with pytest.raises(kind) as caught:
        caplan.plan(sc)
    err = caught.value
    assert err.code == code, err.to_dict()
    assert err.field == field, err.to_dict()
    for text in says:
        assert text in err.message, (text, err.message)
    body = err.to_dict()
    assert body["field"] == field and body["code"] == code and body["message"] == err.message
    with pytest.raises(kind) as caught_again:
        caplan.prepare(sc)
    assert (caught_again.value.code, caught_again.value.field) == (code, field)
    if field.startswith(("robot.", "planner")):
        assert caplan.predict(sc, 0).shape == caplan.prepare(base()).walls.shape
    else:
        with pytest.raises(kind) as caught_again:
            caplan.predict(sc, 0)
        assert (caught_again.value.code, caught_again.value.field) == (code, field)
    return err


# -- the grid --------------------------------------------------------------------------------------


def test_row_of_the_wrong_length() -> None:
    refuse(
        base(grid={"walls": ["....", "...", "...."]}),
        field="grid.walls",
        says=["row 1", "3 characters", "expected 4"],
    )


@pytest.mark.parametrize(
    ("rows", "row", "col", "char"),
    [
        (["....", "..x.", "...."], 1, 2, "x"),
        (["#...", "....", "...."], 0, 0, "#"),
        (["....", "....", "... "], 2, 3, " "),
    ],
)
def test_unknown_character_names_row_and_column(
    rows: list[str], row: int, col: int, char: str
) -> None:
    refuse(
        base(grid={"walls": rows}),
        field="grid.walls",
        says=[f"row {row}", f"column {col}", f"'{char}'"],
    )


def test_blocked_cell_outside_the_grid() -> None:
    refuse(
        base(grid={"width": 4, "height": 3, "blocked": [[1, 1], [4, 0]]}),
        field="grid.blocked[1]",
        code="OUTSIDE_GRID",
        says=["[4, 0]", "4x3"],
    )


def test_walls_and_blocked_together_or_neither() -> None:
    refuse(base(grid={"walls": ["...."], "blocked": []}), field="grid", says=["either walls"])
    refuse(base(grid={"width": 4}), field="grid", says=["width and height"])


# -- start and goal --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("key", "cell"),
    [
        ("start", [4, 0]),
        ("start", [0, 3]),
        ("start", [-1, 0]),
        ("goal", [0, -2]),
        ("goal", [9, 9]),
    ],
)
def test_start_or_goal_outside_the_grid(key: str, cell: list[int]) -> None:
    refuse(
        base(**{key: cell}),
        field=key,
        code="OUTSIDE_GRID",
        says=[f"[{cell[0]}, {cell[1]}]", "outside", "4x3"],
    )


@pytest.mark.parametrize(("key", "code"), [("start", "START_OCCUPIED"), ("goal", "GOAL_OCCUPIED")])
def test_start_or_goal_on_a_wall(key: str, code: str) -> None:
    refuse(base(**{key: [1, 1]}), field=key, code=code, says=["[1, 1]", "wall"])


@pytest.mark.parametrize(("key", "code"), [("start", "START_OCCUPIED"), ("goal", "GOAL_OCCUPIED")])
def test_start_or_goal_on_an_obstacle_seed_at_t0(key: str, code: str) -> None:
    cell = base()[key]
    sc = base(obstacles=[{"cells": [[2, 0], cell], "rate": 1}])
    refuse(sc, field=key, code=code, says=[f"[{cell[0]}, {cell[1]}]", "t=0"])
    # A seed that appears later is no obstacle at t = 0.
    sc["obstacles"][0]["appears_at"] = 2
    assert caplan.plan(sc).status in ("reached", "no_path", "collision", "time_limit")


def test_start_on_a_hazard_at_t0() -> None:
    arrival: list[list[float | None]] = [[None] * 4 for _ in range(3)]
    arrival[0][0] = 0.4
    refuse(
        base(hazards=[{"arrival": arrival, "per_step": 0.5}]),
        field="start",
        code="START_OCCUPIED",
        says=["[0, 0]"],
    )


def test_moved_goal_outside_or_on_a_wall() -> None:
    ev = {"at": 1, "type": "move_goal", "goal": [7, 1]}
    refuse(base(events=[ev]), field="events[0].goal", code="OUTSIDE_GRID", says=["[7, 1]"])
    ev["goal"] = [1, 1]
    refuse(base(events=[ev]), field="events[0].goal", code="GOAL_OCCUPIED", says=["[1, 1]"])


# -- obstacles -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("rate", "says"),
    [
        (0, ["greater than 0", "0"]),
        (-0.5, ["greater than 0", "-0.5"]),
        (math.nan, ["finite", "nan"]),
        (math.inf, ["finite", "inf"]),
        (-math.inf, ["finite", "-inf"]),
        ("fast", ["number", "'fast'"]),
    ],
)
def test_bad_rate(rate: Any, says: list[str]) -> None:
    refuse(
        base(obstacles=[{"cells": [[2, 0]], "rate": rate}]), field="obstacles[0].rate", says=says
    )


def test_bad_rate_of_an_added_obstacle() -> None:
    ev = {"at": 2, "type": "add_obstacle", "obstacle": {"cells": [[2, 0]], "rate": -1}}
    refuse(base(events=[ev]), field="events[0].obstacle.rate", says=["greater than 0", "-1"])


def test_empty_seed() -> None:
    refuse(
        base(obstacles=[{"cells": [[2, 0]], "rate": 1}, {"cells": [], "rate": 1}]),
        field="obstacles[1].cells",
        says=["at least 1"],
    )


def test_seed_outside_the_grid() -> None:
    refuse(
        base(obstacles=[{"cells": [[2, 0], [9, 9]], "rate": 1}]),
        field="obstacles[0].cells[1]",
        code="OUTSIDE_GRID",
        says=["[9, 9]", "4x3"],
    )
    ev = {"at": 1, "type": "add_obstacle", "obstacle": {"cells": [[-1, 0]], "rate": 1}}
    refuse(
        base(events=[ev]),
        field="events[0].obstacle.cells[0]",
        code="OUTSIDE_GRID",
        says=["[-1, 0]"],
    )


# -- plugins ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        (
            {"obstacles": [{"cells": [[2, 0]], "rate": 1, "neighborhood": "hexagonal"}]},
            "obstacles[0].neighborhood.name",
        ),
        ({"robot": {"neighborhood": {"name": "hexagonal", "range": 2}}}, "robot.neighborhood.name"),
        ({"planner": {"heuristic": "hexagonal"}}, "planner.heuristic.name"),
        ({"planner": {"step_policy": "hexagonal"}}, "planner.step_policy.name"),
    ],
)
def test_unknown_plugin(changes: dict[str, Any], field: str) -> None:
    err = refuse(
        base(**changes),
        field=field,
        code="UNKNOWN_PLUGIN",
        kind=UnknownPluginError,
        says=["'hexagonal'", "known:"],
    )
    assert isinstance(err, CaplanError)


def test_unknown_planner_name() -> None:
    refuse(
        base(planner={"name": "dijkstra"}),
        field="planner.name",
        says=["'dijkstra'", "known:", "exact_time"],
        code="UNKNOWN_PLUGIN",
        kind=UnknownPluginError,
    )
    with pytest.raises(UnknownPluginError) as caught:
        caplan.plan(base(), planner="dijkstra")
    assert caught.value.field == "planner.name" and "'dijkstra'" in caught.value.message


@pytest.mark.parametrize(
    ("hood", "field", "says"),
    [
        ({"name": "custom", "offsets": [[1, 0], [0, 0]]}, "robot.neighborhood.offsets", ["[0, 0]"]),
        ({"name": "custom", "offsets": []}, "robot.neighborhood.offsets", ["at least 1"]),
        ({"name": "moore", "range": 0}, "robot.neighborhood.range", ["greater than or equal to 1"]),
        ({"name": "von_neumann", "radius": 2}, "robot.neighborhood.radius", ["Extra", "got 2"]),
    ],
)
def test_bad_plugin_parameters(hood: dict[str, Any], field: str, says: list[str]) -> None:
    refuse(base(robot={"neighborhood": hood}), field=field, says=says)


@pytest.mark.parametrize(
    ("planner", "heuristic", "cost"),
    [
        ("adaptive", "manhattan", "length"),
        ("exact_length", "manhattan", "length"),
        ("exact_time", "octile", "steps"),
        ("exact_time", "euclidean", "steps"),
        ("exact_time", "manhattan", "steps"),
    ],
)
def test_inadmissible_heuristic_refused_unless_allowed(
    planner: str, heuristic: str, cost: str
) -> None:
    spec: dict[str, Any] = {"name": planner, "heuristic": heuristic}
    err = refuse(
        base(planner=spec),
        field="planner.heuristic",
        says=[f"'{heuristic}'", "not admissible", cost, "allow_inadmissible"],
    )
    assert "factor" in err.message
    spec["allow_inadmissible"] = True
    assert caplan.plan(base(planner=spec)).status == "reached"


def test_admissible_heuristics_accepted() -> None:
    for planner, heuristic in [
        ("adaptive", "octile"),
        ("exact_time", "chebyshev"),
        ("exact_length", "euclidean"),
        ("exact_time", "zero"),
    ]:
        sc = base(planner={"name": planner, "heuristic": heuristic})
        assert caplan.plan(sc).status == "reached"
    # Manhattan is exact for a 4-connected robot, for length and for steps alike.
    for planner in ("adaptive", "exact_time", "exact_length"):
        sc = base(
            planner={"name": planner, "heuristic": "manhattan"},
            robot={"neighborhood": "von_neumann"},
        )
        assert caplan.plan(sc).status == "reached"


# -- times -----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        (
            {"obstacles": [{"cells": [[2, 0]], "rate": 1, "appears_at": -1}]},
            "obstacles[0].appears_at",
        ),
        ({"events": [{"at": -1, "type": "move_goal", "goal": [0, 2]}]}, "events[0].at"),
        (
            {
                "events": [
                    {"at": -3, "type": "add_obstacle", "obstacle": {"cells": [[2, 0]], "rate": 1}}
                ]
            },
            "events[0].at",
        ),
        ({"limits": {"max_time": -5}}, "limits.max_time"),
        (
            {"obstacles": [{"cells": [[2, 0]], "rate": 1, "max_extent": -1}]},
            "obstacles[0].max_extent",
        ),
    ],
)
def test_negative_times(changes: dict[str, Any], field: str) -> None:
    refuse(base(**changes), field=field, says=["greater than or equal to"])


def test_predict_at_a_negative_time() -> None:
    with pytest.raises(ScenarioError) as caught:
        caplan.predict(base(), -1)
    assert caught.value.field == "at" and "-1" in caught.value.message


def test_events_beyond_max_time() -> None:
    sc = base(
        limits={"max_time": 10},
        events=[
            {"at": 3, "type": "move_goal", "goal": [0, 2]},
            {"at": 11, "type": "move_goal", "goal": [0, 2]},
        ],
    )
    refuse(sc, field="events[1].at", says=["t=11", "max_time=10"])
    sc["events"][1]["at"] = 10
    caplan.plan(sc)


def test_added_obstacle_appears_when_its_event_happens() -> None:
    ev = {
        "at": 4,
        "type": "add_obstacle",
        "obstacle": {"cells": [[2, 0]], "rate": 1, "appears_at": 2},
    }
    refuse(base(events=[ev]), field="events[0].obstacle.appears_at", says=["at=4", "2"])


# -- the shape of the input ------------------------------------------------------------------------


def test_unknown_field_and_wrong_types() -> None:
    refuse(base(speed=3), field="speed", says=["Extra"])
    refuse(base(start=[0]), field="start[1]", says=["required"])
    refuse(base(events=[{"at": 1, "type": "teleport"}]), field="events[0]", says=["teleport"])
    with pytest.raises(ScenarioError):
        caplan.plan([1, 2, 3])  # type: ignore[arg-type]


def test_several_problems_report_the_first_and_count_the_rest() -> None:
    sc = base(obstacles=[{"cells": [[2, 0]], "rate": -1}, {"cells": [[2, 0]], "rate": math.nan}])
    err = refuse(sc, field="obstacles[0].rate", says=["more problem"])
    assert [d["field"] for d in err.details] == ["obstacles[0].rate", "obstacles[1].rate"]

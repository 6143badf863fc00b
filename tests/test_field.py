"""caplan's occupancy-time field equals the step-by-step cellular automaton, cell for cell.

The closed form T (caplan.field, read through caplan.prepare / caplan.predict) and the automaton
of tests/reference.py are compared at every time at which either of them can change (time 0,
each change of the automaton, each finite value of T, and past the point where the automaton
has settled); between those times neither changes, so this is the comparison at every t.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from cases import cases
from hypothesis import assume, given
from hypothesis import strategies as st
from reference import Timeline, exact, hazard_steps

import caplan
from caplan.field import NEVER

# -- strategies ------------------------------------------------------------------------------------


@st.composite
def neighborhoods(draw: st.DrawFn) -> Any:
    kind = draw(st.sampled_from(["moore", "von_neumann", "custom", "moore", "von_neumann"]))
    if kind == "custom":
        offsets = draw(
            st.lists(
                st.tuples(st.integers(-3, 3), st.integers(-3, 3)).filter(lambda o: o != (0, 0)),
                min_size=1,
                max_size=6,
                unique=True,
            )
        )
        return {"name": "custom", "offsets": [list(o) for o in offsets]}
    rng = draw(st.integers(1, 3))
    if rng == 1 and draw(st.booleans()):
        return kind  # the bare-name form
    return {"name": kind, "range": rng}


def decimal_rates() -> st.SearchStrategy[float]:
    """Decimals with one or two places, 0.01 .. 3, written as JSON floats."""
    hundredths = st.integers(1, 300).map(lambda n: n / 100)
    tenths = st.integers(1, 30).map(lambda n: n / 10)
    whole = st.integers(1, 3).map(float)
    return st.one_of(tenths, hundredths, whole)


@st.composite
def grids(draw: st.DrawFn, max_side: int = 12, min_side: int = 1) -> dict[str, Any]:
    width = draw(st.integers(min_side, max_side))
    height = draw(st.integers(min_side, max_side))
    density = draw(st.sampled_from([0.0, 0.1, 0.25, 0.4]))
    bits = draw(st.lists(st.floats(0, 1), min_size=width * height, max_size=width * height))
    walls = [[bits[y * width + x] < density for x in range(width)] for y in range(height)]
    if draw(st.booleans()):
        chars = draw(st.sampled_from(["@", "O", "T", "W"]))
        free = draw(st.sampled_from([".", "G", "S"]))
        return {"walls": ["".join(chars if w else free for w in row) for row in walls]}
    blocked = [[x, y] for y in range(height) for x in range(width) if walls[y][x]]
    return {"width": width, "height": height, "blocked": blocked}


def grid_shape(grid: dict[str, Any]) -> tuple[int, int]:
    if "walls" in grid:
        return len(grid["walls"][0]), len(grid["walls"])
    return grid["width"], grid["height"]


@st.composite
def obstacles(draw: st.DrawFn, width: int, height: int) -> dict[str, Any]:
    cells = draw(
        st.lists(
            st.tuples(st.integers(0, width - 1), st.integers(0, height - 1)),
            min_size=1,
            max_size=3,
            unique=True,
        )
    )
    ob: dict[str, Any] = {"cells": [list(c) for c in cells], "rate": draw(decimal_rates())}
    if draw(st.booleans()):
        ob["neighborhood"] = draw(neighborhoods())
    if draw(st.booleans()):
        ob["appears_at"] = draw(st.integers(0, 6))
    if draw(st.booleans()):
        ob["max_extent"] = draw(st.one_of(st.none(), st.integers(0, 4)))
    if draw(st.booleans()):
        ob["through_walls"] = draw(st.booleans())
    return ob


@st.composite
def hazards(draw: st.DrawFn, width: int, height: int) -> dict[str, Any]:
    per_step = draw(st.sampled_from([0.1, 0.2, 0.3, 0.5, 0.7, 1, 1.1, 1.5, 2.5, 3, 10, 0.05]))
    # Multiples of per_step written as decimals (0.7 / 0.1 = 7 exactly) and their neighbours.
    multiple = st.integers(0, 40).map(lambda n: float(exact(per_step) * n))
    value = st.one_of(
        st.none(),
        multiple,
        st.integers(0, 400).map(lambda n: n / 10),
        st.integers(0, 4000).map(lambda n: n / 100),
        st.integers(0, 40).map(float),
        st.integers(0, 30),
    )
    arrival = [[draw(value) for _ in range(width)] for _ in range(height)]
    return {"arrival": arrival, "per_step": per_step}


@st.composite
def field_scenarios(draw: st.DrawFn, with_hazards: bool = False) -> dict[str, Any]:
    grid = draw(grids())
    width, height = grid_shape(grid)
    sc: dict[str, Any] = {
        "grid": grid,
        "obstacles": draw(st.lists(obstacles(width, height), min_size=1, max_size=3)),
    }
    if with_hazards:
        sc["hazards"] = draw(st.lists(hazards(width, height), min_size=1, max_size=2))
    # Start and goal: any cell free at t = 0 (the field does not depend on them).
    free0 = Timeline(sc).at(0)
    free = [(x, y) for y in range(height) for x in range(width) if not free0[y][x]]
    assume(free)
    start = draw(st.sampled_from(free))
    sc["start"] = list(start)
    sc["goal"] = list(draw(st.sampled_from(free)))
    return sc


# -- the comparison --------------------------------------------------------------------------------


def _render(grid: Any) -> list[str]:
    return ["".join("@" if v else "." for v in row) for row in grid]


def assert_field_matches(sc: dict[str, Any]) -> None:
    world = caplan.prepare(sc)
    field = world.true_field
    tl = Timeline(sc)
    final = tl.settle()
    finite = field[field < NEVER]
    checks = {0, final, final + 1, *tl.changes, *(int(v) for v in np.unique(finite))}
    # Past the settled time the automaton changes no more, so no finite T may lie beyond it.
    assert finite.size == 0 or int(finite.max()) <= final, (int(finite.max()), final)
    for t in sorted(checks):
        ref = np.array(tl.at(t), dtype=bool)
        got = field <= t
        if not np.array_equal(ref, got):
            raise AssertionError(
                f"t={t}: caplan\n"
                + "\n".join(_render(got))
                + "\nautomaton\n"
                + "\n".join(_render(ref))
            )


@cases(2500)
@given(field_scenarios())
def test_obstacle_field_equals_automaton(sc: dict[str, Any]) -> None:
    assert_field_matches(sc)


@cases(700)
@given(field_scenarios(with_hazards=True))
def test_field_with_hazards_equals_automaton(sc: dict[str, Any]) -> None:
    assert_field_matches(sc)


@cases(300)
@given(field_scenarios(), st.integers(0, 40), st.data())
def test_predict_equals_automaton(sc: dict[str, Any], t: int, data: st.DataObject) -> None:
    width, height = grid_shape(sc["grid"])
    if data.draw(st.booleans()):  # obstacles added by events exist from their event on
        sc["events"] = [
            {
                "at": data.draw(st.integers(0, 10)),
                "type": "add_obstacle",
                "obstacle": data.draw(obstacles(width, height)),
            }
        ]
        sc["events"][0]["obstacle"].pop("appears_at", None)
    got = caplan.predict(sc, t)
    assert got.dtype == np.bool_
    assert got.shape == (height, width)
    ref = Timeline(sc)
    assert np.array_equal(got, np.array(ref.at(t), dtype=bool))


# -- hand-made cases the random ones might miss ----------------------------------------------------


def _sc(rows: list[str], obstacle: dict[str, Any], **extra: Any) -> dict[str, Any]:
    width, height = len(rows[0]), len(rows)
    free = [(x, y) for y in range(height) for x in range(width) if rows[y][x] == "."]
    cell = next(c for c in free if list(c) not in obstacle["cells"])
    return {
        "grid": {"walls": rows},
        "start": list(cell),
        "goal": list(cell),
        "obstacles": [obstacle],
        **extra,
    }


def test_decimal_rate_is_exact() -> None:
    # 0.1 * 10 is 1.0000000000000002 in binary floats... or 0.9999999999999999 for other
    # products; the decimal reading grows exactly one ring at t = 10, not 9 or 11.
    sc = _sc(["." * 8], {"cells": [[0, 0]], "rate": 0.1})
    field = caplan.prepare(sc).true_field
    assert field[0, :4].tolist() == [0, 10, 20, 30]
    sc = _sc(["." * 8], {"cells": [[0, 0]], "rate": 0.3})
    assert caplan.prepare(sc).true_field[0, :5].tolist() == [0, 4, 7, 10, 14]
    assert exact(0.3) * 10 == 3


def test_appears_at_and_max_extent() -> None:
    sc = _sc(["." * 7], {"cells": [[3, 0]], "rate": 2, "appears_at": 5, "max_extent": 2})
    field = caplan.prepare(sc).true_field
    assert field[0].tolist() == [int(NEVER), 6, 6, 5, 6, 6, int(NEVER)]
    assert not caplan.predict(sc, 4).any()
    assert caplan.predict(sc, 5).tolist() == [[False, False, False, True, False, False, False]]


def test_seed_on_wall_without_through_walls_spreads_nothing() -> None:
    rows = ["...", ".@.", "..."]
    sc = _sc(rows, {"cells": [[1, 1]], "rate": 3, "through_walls": False})
    assert caplan.predict(sc, 100).sum() == 1
    sc["obstacles"][0]["through_walls"] = True
    assert caplan.predict(sc, 1).all()


def test_walls_stop_spread_only_without_through_walls() -> None:
    rows = [".@.", ".@.", ".@."]
    sc = _sc(
        rows, {"cells": [[0, 0]], "rate": 1, "through_walls": False, "neighborhood": "von_neumann"}
    )
    assert caplan.predict(sc, 50)[:, 2].tolist() == [False, False, False]
    sc["obstacles"][0]["through_walls"] = True
    assert caplan.predict(sc, 4)[:, 2].all()


def test_custom_offsets_never_leave_the_grid() -> None:
    # Offsets +2 and -1 along x: reaching x = 4 from 0 goes 0 -> 2 -> 4, x = 3 needs 0->2->4->3
    # but on a 4-wide grid 4 does not exist, so 3 is reached by 0 -> 2 -> 1 -> 3.
    sc = _sc(
        ["...."],
        {
            "cells": [[0, 0]],
            "rate": 1,
            "neighborhood": {"name": "custom", "offsets": [[2, 0], [-1, 0]]},
        },
    )
    assert caplan.prepare(sc).true_field[0].tolist() == [0, 2, 1, 3]


@pytest.mark.parametrize(
    ("arrival", "per_step", "step"),
    [(0.7, 0.1, 7), (0.3, 0.1, 3), (6.9, 2.3, 3), (1.0, 0.5, 2), (0.99, 0.5, 1), (5, 2, 2)],
)
def test_hazard_steps_are_exact_decimals(arrival: float, per_step: float, step: int) -> None:
    hazard = {"arrival": [[arrival, None]], "per_step": per_step}
    assert hazard_steps(hazard) == [[step, None]]
    sc = {"grid": {"walls": [".."]}, "start": [1, 0], "goal": [1, 0], "hazards": [hazard]}
    field = caplan.prepare(sc).true_field
    assert field[0].tolist() == [step, int(NEVER)]

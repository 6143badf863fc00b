"""caplan.verify agrees with the independent checker of tests/reference.py on any trajectory."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest
from cases import cases
from hypothesis import given
from hypothesis import strategies as st
from reference import check_trajectory, offsets_of
from test_exact_planners import scenarios

import caplan
from caplan.verify import first_collision, illegal_move, verify


@st.composite
def walks(draw: st.DrawFn, sc: dict[str, Any], *, legal: bool) -> list[tuple[int, int]]:
    """A random walk from the start: the robot's moves and waits (or any small step)."""
    robot = sc.get("robot", {})
    if legal:
        steps = [(0, 0), *offsets_of(robot.get("neighborhood", "moore"))]
    else:
        steps = [(dx, dy) for dx in range(-2, 3) for dy in range(-2, 3)]
    pos = tuple(sc["start"])
    out = [pos]
    for _ in range(draw(st.integers(0, 30))):
        dx, dy = draw(st.sampled_from(steps))
        pos = (pos[0] + dx, pos[1] + dy)
        out.append(pos)
    return out


@cases(400)
@given(scenarios(events=True), st.data())
def test_verify_agrees_with_the_checker(sc: dict[str, Any], data: st.DataObject) -> None:
    traj = data.draw(walks(sc, legal=True))
    world = caplan.prepare(sc)
    cut = bool(sc["robot"]["corner_cutting"])
    got = verify(traj, world.true_field, cut)
    ref = check_trajectory(sc, traj)
    assert ref is None or ref.kind in ("occupied", "corner"), ref
    assert got.collision_free == (ref is None), (got, ref)
    if ref is not None:
        assert got.first_collision is not None
        assert got.first_collision.time == ref.time
        assert got.first_collision.cell in ref.cells
    # Against what was known from t = 0 only, the same holds with the planner's own field.
    known = {**sc, "events": []}
    ref_known = check_trajectory(known, traj)
    assert (first_collision(traj, world.known_field, cut) is None) == (ref_known is None)


@cases(200)
@given(scenarios(), st.data())
def test_illegal_move_agrees_with_the_checker(sc: dict[str, Any], data: st.DataObject) -> None:
    traj = data.draw(walks(sc, legal=False))
    world = caplan.prepare(sc)
    offsets = world.moves.offsets
    allowed = {(0, 0), *offsets_of(sc["robot"]["neighborhood"])}
    expected = next(
        (
            t
            for t in range(1, len(traj))
            if (traj[t][0] - traj[t - 1][0], traj[t][1] - traj[t - 1][1]) not in allowed
        ),
        None,
    )
    assert illegal_move(traj, offsets) == expected


def test_hand_made_collisions() -> None:
    field = np.array([[5, 0, 9], [9, 9, 2]], dtype=np.int64)  # T per cell, row 0 first
    assert verify([(0, 0)], field, False).collision_free
    assert verify([(0, 0), (0, 1), (0, 0)], field, False).collision_free
    hit = first_collision([(0, 0), (1, 1)], field, False)  # corner (1, 0) is a wall (T = 0)
    assert hit is not None and (hit.time, hit.cell) == (1, (1, 0))
    assert first_collision([(0, 0), (1, 1)], field, True) is None
    hit = first_collision([(2, 0), (2, 0), (2, 1), (2, 1)], field, False)
    assert hit is not None and (hit.time, hit.cell) == (2, (2, 1))  # T = 2: occupied from t = 2
    hit = first_collision([(0, 0)] * 7, field, False)
    assert hit is not None and (hit.time, hit.cell) == (5, (0, 0))
    hit = first_collision([(2, 1), (3, 1)], field, True)  # off the grid counts as occupied
    assert hit is not None and hit.cell == (3, 1)


@given(
    cells=st.lists(st.tuples(st.integers(-9, 9), st.integers(-9, 9)), max_size=40),
    block=st.integers(1, 7),
)
def test_cells_array_in_blocks_is_numpys_conversion(
    cells: list[tuple[int, int]], block: int
) -> None:
    from caplan import verify as module

    expected = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    previous, module.CELLS_PER_CALL = module.CELLS_PER_CALL, block
    try:
        got = module.cells_array(cells)
    finally:
        module.CELLS_PER_CALL = previous
    assert got.dtype == np.int64 and np.array_equal(got, expected)
    assert np.array_equal(module.cells_array(expected), expected)
    # path_length: the sum of the moves' Euclidean lengths, one at a time in plain floats.
    moves = itertools.pairwise(cells)
    assert module.path_length(got) == pytest.approx(
        sum(float(np.hypot(b[0] - a[0], b[1] - a[1])) for a, b in moves), abs=1e-9
    )

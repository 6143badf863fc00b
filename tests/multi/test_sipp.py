"""SIPP against a breadth-first search over (cell, time): same earliest arrival, valid path."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
from multi_brute import bfs_arrival, valid_single_path
from multi_worlds import World, worlds

from caplan.multi.reservations import Reservations
from caplan.multi.sipp import sipp


@settings(max_examples=1500, deadline=None)
@given(world=worlds(), data=st.data())
def test_sipp_earliest_arrival_equals_brute_force(world: World, data: st.DataObject) -> None:
    cells = world.cells()
    start = data.draw(st.sampled_from(cells))
    goals = data.draw(st.lists(st.sampled_from(cells), min_size=1, max_size=3))
    stay = data.draw(st.booleans())
    t0 = data.draw(st.integers(0, 3))
    max_time = t0 + data.draw(st.integers(0, 16))
    want = bfs_arrival(world.space, start, goals, world.booked, stay=stay, t0=t0, max_time=max_time)
    got = sipp(
        world.space,
        start,
        goals,
        world.booked.table(),
        stay=stay,
        t0=t0,
        max_time=max_time,
    )
    assert got.arrival == want
    assert not got.cut
    if want is not None:
        assert got.path is not None and len(got.path) == want - t0 + 1
        assert valid_single_path(world.space, got.path, goals, world.booked, stay=stay, t0=t0)


def test_waits_for_a_passing_agent() -> None:
    """A corridor: another agent crosses the middle cell at t = 1, so ours waits one step."""
    import numpy as np
    from multi_worlds import moves_named

    from caplan.field import NEVER
    from caplan.multi.space import make_space

    space = make_space(np.full((1, 3), NEVER, dtype=np.int64), moves_named("4"))
    a, b, c = (space.flat((x, 0)) for x in range(3))
    res = Reservations()
    res.reserve_vertex(b, 1)
    got = sipp(space, a, [c], res, stay=False)
    assert got.path == [a, a, b, c] and got.arrival == 3


def test_stay_needs_a_goal_free_for_ever() -> None:
    import numpy as np
    from multi_worlds import moves_named

    from caplan.field import NEVER
    from caplan.multi.space import make_space

    space = make_space(np.full((1, 2), NEVER, dtype=np.int64), moves_named("4"))
    a, b = space.flat((0, 0)), space.flat((1, 0))
    res = Reservations()
    res.reserve_vertex(b, 5)
    assert sipp(space, a, [b], res, stay=False).arrival == 1
    assert sipp(space, a, [b], res, stay=True).arrival == 6

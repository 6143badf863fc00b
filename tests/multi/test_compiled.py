"""The compiled kernels against their pure-Python twins, on many small random worlds.

The compiled SIPP must give the very same answer as ``sipp_reference`` (path, arrival,
expansions, cut), through every way the compiled search can go: budgets, pauses for the clock,
growing its arrays, per-cell indexes of big reservation tables. The MDD singletons and the
conflict kernels likewise against ``build_mdd`` and ``pair_conflicts`` / the sweep.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from multi_worlds import World, worlds

from caplan._jit import JIT_ENABLED
from caplan.multi import reservations
from caplan.multi.conflicts import Track, _sweep, find_conflicts, pair_conflicts, track_conflicts
from caplan.multi.mdd import build_mdd, mdd_singletons
from caplan.multi.reservations import Reservations
from caplan.multi.sipp import Workspace, sipp, sipp_reference

SIPP = sys.modules["caplan.multi.sipp"]

pytestmark = pytest.mark.skipif(not JIT_ENABLED, reason="the twins are the same code without numba")


@st.composite
def searches(draw: st.DrawFn) -> tuple[World, int, list[int], bool, int, int]:
    world = draw(worlds())
    cells = world.cells()
    start = draw(st.sampled_from(cells))
    goals = draw(st.lists(st.sampled_from(cells), min_size=1, max_size=3))
    t0 = draw(st.integers(0, 3))
    return world, start, goals, draw(st.booleans()), t0, t0 + draw(st.integers(0, 16))


@settings(max_examples=800, deadline=None)
@given(case=searches(), budget=st.one_of(st.none(), st.integers(0, 12)), tiny=st.booleans())
def test_compiled_sipp_is_the_reference(
    case: tuple[World, int, list[int], bool, int, int], budget: int | None, tiny: bool
) -> None:
    world, start, goals, stay, t0, max_time = case
    table = world.booked.table()
    ws = Workspace()
    if tiny:  # one state of room: every expansion has to grow the arrays first
        ws.states = ws.states[:1].copy()
        ws.heap = ws.heap[:1].copy()
    args = dict(stay=stay, t0=t0, max_time=max_time, max_expansions=budget)
    got = sipp(world.space, start, goals, table, workspace=ws, **args)  # type: ignore[arg-type]
    want = sipp_reference(world.space, start, goals, table, **args)  # type: ignore[arg-type]
    assert got == want


@settings(max_examples=300, deadline=None)
@given(case=searches())
def test_pausing_for_the_clock_changes_nothing(
    case: tuple[World, int, list[int], bool, int, int],
) -> None:
    world, start, goals, stay, t0, max_time = case
    table = world.booked.table()
    with pytest.MonkeyPatch.context() as m:
        m.setattr(SIPP, "_PAUSE_EVERY", 1)
        got = sipp(
            world.space,
            start,
            goals,
            table,
            stay=stay,
            t0=t0,
            max_time=max_time,
            deadline=time.monotonic() + 60,
        )
    want = sipp_reference(world.space, start, goals, table, stay=stay, t0=t0, max_time=max_time)
    assert got == want


@settings(max_examples=300, deadline=None)
@given(case=searches())
def test_indexed_tables_change_nothing(
    case: tuple[World, int, list[int], bool, int, int],
) -> None:
    """Per-cell row starts (used from thousands of keys on) give the same search."""
    world, start, goals, stay, t0, max_time = case
    with pytest.MonkeyPatch.context() as m:
        m.setattr(reservations, "_INDEXED", 0)
        table = world.booked.table()
        packed = table.packed(world.space.occ.shape[0])
        assert packed is not None and packed.vertex_start.size == world.space.occ.shape[0] + 1
        got = sipp(world.space, start, goals, table, stay=stay, t0=t0, max_time=max_time)
    want = sipp_reference(world.space, start, goals, table, stay=stay, t0=t0, max_time=max_time)
    assert got == want


def test_a_spent_deadline_cuts_the_search() -> None:
    from multi_worlds import moves_named

    from caplan.field import NEVER
    from caplan.multi.space import make_space

    space = make_space(np.full((40, 40), NEVER, dtype=np.int64), moves_named("4"))
    res = Reservations()
    for t in range(0, 400, 2):  # the goal is taken every other step: a long search
        res.reserve_vertex(space.flat((39, 39)), t)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(SIPP, "_PAUSE_EVERY", 64)  # the search needs some 1700 expansions
        found = sipp(
            space,
            space.flat((0, 0)),
            [space.flat((39, 39))],
            res,
            stay=True,
            max_time=1000,
            deadline=time.monotonic() - 1,
        )
    assert found.cut and found.path is None and found.expanded == 64


def test_reservations_grow_one_track_at_a_time_like_one_batch() -> None:
    """Packing after every track or once at the end gives the same arrays."""
    rng = np.random.default_rng(7)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(reservations, "_INDEXED", 40)  # row starts from the 40th key: then shifted
        one, many = Reservations(), Reservations()
        for _ in range(60):
            cells = rng.integers(0, 50, size=int(rng.integers(1, 8))).tolist()
            t0 = int(rng.integers(0, 20))
            stays = bool(rng.integers(0, 2))
            one.reserve_track(cells, t0, stays)
            many.reserve_track(cells, t0, stays)
            if rng.integers(0, 2):
                many.reserve_vertex(int(rng.integers(0, 50)), int(rng.integers(0, 30)))
                one.reserve_vertex(*many._pack_todo[-1][1:])  # type: ignore[arg-type]
            many.packed(64)
        a, b = one.packed(64), many.packed(64)
    assert a is not None and b is not None
    assert np.array_equal(a.vertex, b.vertex) and np.array_equal(a.stay, b.stay)
    assert np.array_equal(a.vertex_start, b.vertex_start) and a.vertex_start.size == 65
    assert np.array_equal(a.edge_start, b.edge_start) and a.widest == b.widest
    assert sorted(zip(a.edge.tolist(), a.edge_to.tolist(), strict=True)) == sorted(
        zip(b.edge.tolist(), b.edge_to.tolist(), strict=True)
    )


def test_times_that_do_not_pack_fall_back_to_python() -> None:
    res = Reservations()
    res.reserve_vertex(3, -1)
    assert res.packed(10) is None
    res = Reservations()
    res.reserve_vertex(3, reservations.TIME_SPAN)
    assert res.packed(10) is None


@settings(max_examples=500, deadline=None)
@given(case=searches())
def test_mdd_singletons_are_those_of_build_mdd(
    case: tuple[World, int, list[int], bool, int, int],
) -> None:
    world, start, goals, stay, t0, arrival = case
    table = world.booked.table()
    h = world.space.distance_array(goals, t0)
    levels = build_mdd(
        world.space, table, start, goals, h.tolist(), stay=stay, t0=t0, arrival=arrival
    )
    want = [next(iter(level)) if len(level) == 1 else -1 for level in levels]
    got = mdd_singletons(world.space, table, start, goals, h, stay=stay, t0=t0, arrival=arrival)
    assert got.tolist() == want


paths_lists = st.lists(st.lists(st.integers(0, 5), min_size=1, max_size=8), min_size=2, max_size=5)


@settings(max_examples=500, deadline=None)
@given(paths=paths_lists, stays=st.booleans(), agent=st.integers(0, 4))
def test_track_conflicts_are_pair_conflicts(
    paths: list[list[int]], stays: bool, agent: int
) -> None:
    agent %= len(paths)
    arrays = [np.asarray(p, dtype=np.int64) for p in paths]
    others = [o for o in range(len(paths)) if o != agent]
    want = []
    for o in others:
        a, b = min(agent, o), max(agent, o)
        want += pair_conflicts(a, Track(paths[a], 0, stays), b, Track(paths[b], 0, stays))
    assert track_conflicts(agent, arrays[agent], others, arrays, stays) == want


@settings(max_examples=500, deadline=None)
@given(
    paths=paths_lists,
    starts=st.lists(st.integers(0, 3), min_size=5, max_size=5),
    stays=st.lists(st.booleans(), min_size=5, max_size=5),
)
def test_find_conflicts_prefilter_keeps_every_conflict(
    paths: list[list[int]], starts: list[int], stays: list[bool]
) -> None:
    tracks = [Track(p, starts[i], stays[i]) for i, p in enumerate(paths)]
    assert find_conflicts(tracks) == _sweep(tracks)

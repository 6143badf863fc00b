"""The per-plan shortcuts (issue 16, target 3) against plain versions kept here.

Each fast piece - the caches of compiled plugin data, the segment tests of the paper's step
policy, the pairs and margins of the verdict, the check of a proposal's moves - is held equal
to the obvious version it replaced, on many random cases.
"""

from __future__ import annotations

import itertools
import json
import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from cases import cases
from hypothesis import given
from hypothesis import strategies as st

import caplan
from caplan import engine
from caplan.engine import _bad_move, proposal_problem, situation_in
from caplan.ensemble import MemberFields
from caplan.errors import PluginError, ScenarioError
from caplan.field import NEVER
from caplan.plugin import (
    NeighborhoodPlugin,
    ObstacleView,
    Proposal,
    StepContext,
    move_offsets,
    step_context,
)
from caplan.registry import default_registry
from caplan.scenario import PlannerSpec
from caplan.search import Moves
from caplan.verify import (
    CheckedPairs,
    _collisions,
    _least_margin,
    _stacked,
    _times_at,
    checked_pairs,
    min_margin,
    short_min_margin,
    short_verdict,
    verify_members,
)
from caplan.world import (
    _builtin_heuristics,
    _checked_offsets,
    _tightest_of,
    choose_heuristic,
    neighborhood_offsets,
)
from plugins import step_policies
from plugins.neighborhoods import Custom, CustomParams, Moore, RangeParams, VonNeumann
from plugins.step_policies import (
    Front,
    _corners,
    _crossing_pairs,
    _may_cover,
    _may_cover_few,
    _speed,
    compress_path,
    segments_cross,
)

QUICKSTART = Path(__file__).resolve().parent.parent / "examples" / "quickstart.json"
FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

# -- plain versions --------------------------------------------------------------------------


def plain_segments_cross(a: FloatArray, b: FloatArray, polyline: FloatArray) -> list[bool]:
    """One segment against one piece at a time, in Python floats of the same arithmetic."""

    def orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
        return float(np.sign((bx - ax) * (cy - ay) - (by - ay) * (cx - ax)))

    out = []
    for (ax, ay), (bx, by) in zip(a.tolist(), b.tolist(), strict=True):
        hit = False
        for (px, py), (qx, qy) in itertools.pairwise(polyline.tolist()):
            o1, o2 = orient(ax, ay, bx, by, px, py), orient(ax, ay, bx, by, qx, qy)
            o3, o4 = orient(px, py, qx, qy, ax, ay), orient(px, py, qx, qy, bx, by)
            proper = o1 * o2 <= 0 and o3 * o4 <= 0
            collinear = o1 == 0 and o2 == 0
            overlap = (
                min(ax, bx) <= max(px, qx)
                and min(px, qx) <= max(ax, bx)
                and min(ay, by) <= max(py, qy)
                and min(py, qy) <= max(ay, by)
            )
            hit = hit or (proper and (not collinear or overlap))
        out.append(hit)
    return out


def plain_pairs(trajectory: list[tuple[int, int]], corner_cutting: bool) -> list[tuple[int, ...]]:
    """(t, x, y) by time: the cell stood on, then for a unit diagonal the x-side, the y-side."""
    out = []
    for t, (x, y) in enumerate(trajectory):
        out.append((t, x, y))
        if t and not corner_cutting:
            px, py = trajectory[t - 1]
            if abs(x - px) == 1 and abs(y - py) == 1:
                out += [(t, x, py), (t, px, y)]
    return out


def plain_margin(trajectory: list[tuple[int, int]], field: IntArray, cut: bool) -> int | None:
    """min of T - t - 1 over the pairs ever occupied (off the grid: T = 0)."""
    height, width = field.shape
    margins = [
        (int(field[y, x]) if 0 <= x < width and 0 <= y < height else 0) - t - 1
        for t, x, y in plain_pairs(trajectory, cut)
        if not (0 <= x < width and 0 <= y < height) or field[y, x] < NEVER
    ]
    return min(margins) if margins else None


def numpy_margin(trajectory: list[tuple[int, int]], field: IntArray, cut: bool) -> int | None:
    """``min_margin``'s vectorised path, whatever the length."""
    pairs = checked_pairs(trajectory, cut)
    return _least_margin(_times_at(pairs, _stacked(field)), pairs)


def plain_bad_move(steps: IntArray, offsets: IntArray) -> int | None:
    allowed = {(0, 0), *((int(dx), int(dy)) for dx, dy in offsets)}
    return next((i for i, (dx, dy) in enumerate(steps.tolist()) if (dx, dy) not in allowed), None)


# -- strategies ------------------------------------------------------------------------------

# Half-cell coordinates in a small box: many collinear and touching cases.
coordinate = st.integers(-8, 8).map(lambda v: v / 2.0)
point = st.tuples(coordinate, coordinate)


@st.composite
def walks(draw: st.DrawFn, width: int, height: int) -> list[tuple[int, int]]:
    """A walk by steps of up to two cells, sometimes leaving the grid."""
    pos = (draw(st.integers(-1, width)), draw(st.integers(-1, height)))
    out = [pos]
    for _ in range(draw(st.integers(0, 70))):
        dx, dy = draw(st.integers(-2, 2)), draw(st.integers(-2, 2))
        pos = (pos[0] + dx, pos[1] + dy)
        out.append(pos)
    return out


@st.composite
def fields(draw: st.DrawFn) -> IntArray:
    width, height = draw(st.integers(1, 7)), draw(st.integers(1, 7))
    values = st.one_of(st.integers(0, 60), st.just(int(NEVER)))
    rows = draw(st.lists(st.lists(values, min_size=width, max_size=width), min_size=height,
                         max_size=height))  # fmt: skip
    return np.array(rows, dtype=np.int64)


offset_lists = st.lists(
    st.tuples(st.integers(-3, 3), st.integers(-3, 3)).filter(lambda d: d != (0, 0)),
    min_size=1,
    max_size=10,
    unique=True,
)

# -- the step policy -------------------------------------------------------------------------


@cases(400)
@given(
    st.lists(st.tuples(point, point), min_size=0, max_size=12),
    st.lists(point, min_size=0, max_size=12),
    st.sampled_from([1, 3, 1 << 16]),
)
def test_segments_cross_is_the_test_of_one_segment_against_one_piece(
    segments: list[tuple[tuple[float, float], tuple[float, float]]],
    polyline: list[tuple[float, float]],
    block: int,
) -> None:
    a = np.array([s[0] for s in segments], dtype=np.float64).reshape(-1, 2)
    b = np.array([s[1] for s in segments], dtype=np.float64).reshape(-1, 2)
    line = np.array(polyline, dtype=np.float64).reshape(-1, 2)
    expected = plain_segments_cross(a, b, line)
    kept = step_policies._BLOCK, step_policies._FEW
    try:
        # numpy in blocks of every size, and the Python loop for few tests: one answer
        for few in (0, 1 << 30):
            step_policies._BLOCK, step_policies._FEW = block, few
            got = segments_cross(a, b, line)
            assert got.dtype == np.bool_ and got.shape == (len(a),)
            assert got.tolist() == expected
    finally:
        step_policies._BLOCK, step_policies._FEW = kept


@cases(300)
@given(
    st.lists(st.tuples(st.integers(-3, 3), st.integers(-3, 3)), max_size=30),
    st.sampled_from([np.int64, np.int32, np.uint16]),
)
def test_a_paths_corners_in_integers_are_its_corners_in_floats(
    cells: list[tuple[int, int]], dtype: Any
) -> None:
    path = np.array([(x + 3, y + 3) for x, y in cells], dtype=dtype).reshape(-1, 2)
    got = compress_path(path)
    assert got.dtype == np.float64
    assert np.array_equal(got, _corners(path.astype(np.float64)))


@cases(300)
@given(st.integers(1, 10**6), st.integers(1, 10**6), st.integers(0, 64 * 64 * 2))
def test_a_fronts_speed_is_the_root_of_the_exact_fraction(p: int, q: int, reach: int) -> None:
    rate = Fraction(p, q)
    assert _speed(rate, reach) == math.sqrt(rate * rate * reach)


@st.composite
def views(draw: st.DrawFn, index: int) -> ObstacleView:
    seed = draw(st.lists(st.tuples(st.integers(0, 12), st.integers(0, 12)), min_size=1,
                         max_size=4, unique=True))  # fmt: skip
    hood = draw(st.sampled_from([Moore(RangeParams(range=1)), Moore(RangeParams(range=2)),
                                 VonNeumann(RangeParams(range=1))]))  # fmt: skip
    return ObstacleView(
        id=f"o{index}",
        seed=np.array(seed, dtype=np.int64),
        rate=Fraction(draw(st.integers(0, 6)), draw(st.integers(1, 4))),
        offsets=hood.offsets(),
        appears_at=draw(st.integers(0, 6)),
        max_extent=draw(st.one_of(st.none(), st.integers(0, 5))),
    )


@cases(300)
@given(st.data(), st.integers(1, 9), st.integers(0, 10))
def test_which_fronts_may_cover_which_is_the_same_pair_by_pair(
    data: st.DataObject, n: int, t: int
) -> None:
    fronts = [Front.at(data.draw(views(i)), t) for i in range(n)]
    assert _may_cover_few(fronts, t) == _may_cover(fronts, t)


@cases(300)
@given(
    st.data(),
    st.integers(2, 7),
    st.integers(0, 8),
    st.lists(st.tuples(st.integers(0, 12), st.integers(0, 12)), min_size=0, max_size=12),
)
def test_the_crossing_pairs_are_the_same_in_python_and_in_numpy(
    data: st.DataObject, n: int, t: int, cells: list[tuple[int, int]]
) -> None:
    fronts = [Front.at(data.draw(views(i)), t) for i in range(n)]
    ctx = StepContext(
        time=t,
        position=(0, 0),
        goal=(12, 7),
        path=np.array(cells, dtype=np.int64).reshape(-1, 2),
        obstacles=tuple(f.view for f in fronts),
        occupancy=np.zeros((13, 13), dtype=np.int64),
        hazard_occupancy=None,
        robot_offsets=Moore(RangeParams(range=1)).offsets(),
        max_time=100,
    )
    answers = []
    kept = step_policies._FEW
    try:
        for few in (0, 1 << 30):
            step_policies._FEW = few
            answers.append([(a.view.id, b.view.id) for a, b in _crossing_pairs(fronts, ctx)])
    finally:
        step_policies._FEW = kept
    assert answers[0] == answers[1]


# -- the verdict -----------------------------------------------------------------------------


@cases(400)
@given(walks(6, 6), st.booleans())
def test_checked_pairs_are_the_pairs_in_report_order(
    trajectory: list[tuple[int, int]], cut: bool
) -> None:
    pairs = checked_pairs(trajectory, cut)
    assert isinstance(pairs, CheckedPairs)
    got = list(zip(pairs.time.tolist(), pairs.x.tolist(), pairs.y.tolist(), strict=True))
    assert got == plain_pairs(trajectory, cut)
    assert pairs.time.dtype == pairs.x.dtype == pairs.y.dtype == np.int64


@cases(400)
@given(fields(), st.data(), st.booleans())
def test_the_short_margin_is_the_vectorised_one(
    field: IntArray, data: st.DataObject, cut: bool
) -> None:
    height, width = field.shape
    trajectory = data.draw(walks(width, height))
    expected = plain_margin(trajectory, field, cut)
    assert short_min_margin(trajectory, field, cut) == expected
    assert numpy_margin(trajectory, field, cut) == expected
    assert min_margin(trajectory, field, cut) == expected  # whichever path it takes
    as_array = np.array(trajectory, dtype=np.int64).reshape(-1, 2)  # what the engine may pass
    assert min_margin(as_array, field, cut) == expected


@cases(400)
@given(fields(), st.data(), st.booleans())
def test_the_short_verdict_is_the_vectorised_one(
    field: IntArray, data: st.DataObject, cut: bool
) -> None:
    height, width = field.shape
    trajectory = data.draw(walks(width, height))
    pairs = checked_pairs(trajectory, cut)
    times_at = _times_at(pairs, _stacked(field))
    expected = (_collisions(times_at, pairs)[0], _least_margin(times_at, pairs))
    assert short_verdict(trajectory, field, cut) == expected
    # A single world's verdict, as MemberFields or as one array, short or long, is the same.
    single = MemberFields(field.shape, 1, field.reshape(-1).copy())
    verdict = verify_members(trajectory, field, cut)
    assert verify_members(trajectory, single, cut) == verdict
    assert verdict.first_collision == expected[0] and verdict.min_margin == expected[1]


# -- the engine's check of a proposal --------------------------------------------------------


@cases(300)
@given(offset_lists, st.booleans(), st.lists(st.tuples(st.integers(-4, 4), st.integers(-4, 4))))
def test_a_bad_move_is_the_first_step_that_is_no_move_and_no_wait(
    offsets: list[tuple[int, int]], cut: bool, steps: list[tuple[int, int]]
) -> None:
    moves = Moves.from_offsets(np.array(offsets, dtype=np.int64), corner_cutting=cut)
    arr = np.array(steps, dtype=np.int64).reshape(-1, 2)
    expected = plain_bad_move(arr, moves.offsets)
    kept = engine._FEW_STEPS
    try:
        for few in (0, 1 << 30):  # numpy, then the set of moves: one answer
            engine._FEW_STEPS = few
            assert _bad_move(arr, moves) == expected
    finally:
        engine._FEW_STEPS = kept


def test_move_offsets_are_the_moves_offsets_read_only_and_a_policy_gets_its_own() -> None:
    world = caplan.prepare(json.loads(QUICKSTART.read_text()))
    offsets = move_offsets(world.moves)
    assert offsets is move_offsets(world.moves)
    assert np.array_equal(offsets, world.moves.offsets) and not offsets.flags.writeable
    ctx = step_context(situation_in(world), np.array([world.start]))
    ctx.robot_offsets[0, 0] = 99  # a policy's copy: writing it changes nothing of the plan's
    assert np.array_equal(move_offsets(world.moves), world.moves.offsets)


@cases(150)
@given(st.data())
def test_the_engine_refuses_a_bad_path_as_before(data: st.DataObject) -> None:
    """Outside the grid, a move that is not the robot's: the same message as the plain check."""
    world = caplan.prepare(json.loads(QUICKSTART.read_text()))
    situation = situation_in(world)
    path = [world.start]
    for _ in range(data.draw(st.integers(1, 12))):
        dx, dy = data.draw(st.integers(-2, 2)), data.draw(st.integers(-2, 2))
        path.append((path[-1][0] + dx, path[-1][1] + dy))
    arr = np.array(path, dtype=np.int64)
    problem = proposal_problem(Proposal(arr, 1, 1), situation, world.walls.shape)
    height, width = world.walls.shape
    outside = [p for p in path if not (0 <= p[0] < width and 0 <= p[1] < height)]
    bad = plain_bad_move(arr[1:] - arr[:-1], world.moves.offsets)
    if outside:
        assert problem == f"path leaves the grid at {list(outside[0])}"
    elif bad is not None:
        assert problem is not None and problem.startswith(f"path moves from {list(path[bad])} ")
    else:
        assert problem is None


# -- what compile_world keeps between plans --------------------------------------------------


def hood_of(name: str, params: dict[str, Any]) -> NeighborhoodPlugin:
    cls = {"moore": Moore, "von_neumann": VonNeumann, "custom": Custom}[name]
    model = {"moore": RangeParams, "von_neumann": RangeParams, "custom": CustomParams}[name]
    return cls(model.model_validate(params))


@cases(200)
@given(
    st.one_of(
        st.tuples(st.sampled_from(["moore", "von_neumann"]), st.integers(1, 4).map(
            lambda k: {"range": k})),
        st.tuples(st.just("custom"), offset_lists.map(lambda o: {"offsets": o})),
    )
)  # fmt: skip
def test_cached_offsets_are_the_checked_offsets_and_each_callers_own(
    spec: tuple[str, dict[str, Any]],
) -> None:
    plain = _checked_offsets(hood_of(*spec), "here")
    first = neighborhood_offsets(hood_of(*spec), "here")
    again = neighborhood_offsets(hood_of(*spec), "there")
    assert np.array_equal(first, plain) and np.array_equal(again, plain)
    assert first.dtype == np.int64 and first is not again
    first[0, 0] = 99  # a caller's copy: the next caller still gets the plugin's offsets
    assert np.array_equal(neighborhood_offsets(hood_of(*spec), "here"), plain)


class Repeating(NeighborhoodPlugin):
    name = "repeating"
    pure_offsets = True

    def offsets(self) -> IntArray:
        return np.array([[1, 0], [1, 0]], dtype=np.int64)


def test_a_pure_neighbourhoods_bad_offsets_are_refused_every_time() -> None:
    for where in ("obstacles[0].neighborhood", "robot.neighborhood"):
        with pytest.raises(PluginError, match="repeats an offset") as err:
            neighborhood_offsets(Repeating(), where)
        assert err.value.field == where


@cases(150)
@given(offset_lists, st.booleans(), st.sampled_from(["length", "steps"]))
def test_the_cached_heuristic_choice_is_the_tightest_builtin(
    offsets: list[tuple[int, int]], cut: bool, cost: Any
) -> None:
    registry = default_registry()
    moves = Moves.from_offsets(np.array(offsets, dtype=np.int64), corner_cutting=cut)
    costs = np.ones(len(moves.dx)) if cost == "steps" else moves.length
    builtins = _builtin_heuristics(registry)
    index, scale = _tightest_of(builtins, moves.offsets, costs)
    spec = PlannerSpec()
    for _ in range(2):  # computed, then remembered
        plugin, name, got_scale = choose_heuristic(spec, registry, moves, cost)
        assert (name, got_scale) == (builtins[index][0], scale)
        assert type(plugin) is builtins[index][1]
    assert choose_heuristic(spec, registry, moves, cost)[0] is not plugin  # a fresh plugin


coordinates = st.one_of(st.integers(-2, 6), st.sampled_from([-(2**70), 2**64, 2**63 - 1]))


@cases(200)
@given(st.lists(st.tuples(coordinates, coordinates), min_size=1, max_size=6))
def test_a_seed_off_the_grid_is_named_as_a_loop_over_its_cells_would(
    cells: list[tuple[int, int]],
) -> None:
    sc = {
        "grid": {"walls": ["....."] * 4},
        "start": [0, 0],
        "goal": [4, 3],
        "obstacles": [{"cells": [list(c) for c in cells], "rate": 1}],
    }
    first = next((i for i, (x, y) in enumerate(cells) if not (0 <= x < 5 and 0 <= y < 4)), None)
    if first is None:
        return  # on the grid (a start on a seed is another check's error)
    with pytest.raises(ScenarioError) as err:
        caplan.prepare(sc)
    x, y = cells[first]
    assert err.value.field == f"obstacles[0].cells[{first}]"
    assert f"seed cell [{x}, {y}] is outside the 5x4 grid" in str(err.value)

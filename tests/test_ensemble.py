"""Ensembles (SPEC section 10) against slow twins: each member's field against the automaton of
tests/reference.py run on that member alone, T_q against a sort, the probability map and the
survival verdict against loops over members, and the sampler's promises.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from reference import Timeline, check_trajectory
from test_exact_planners import scenarios
from test_field import decimal_rates, hazards

import caplan
from caplan.ensemble import (
    MemberFields,
    VaryingObstacle,
    confidence_rank,
    member_scenario,
    order_statistic,
    probability_at,
    sample,
)
from caplan.field import NEVER
from caplan.limits import InputLimits
from caplan.verify import verify_members

PLANNERS = ("adaptive", "exact_time", "exact_length", "max_margin")
IntArray = np.ndarray[Any, np.dtype[np.int64]]


def cases(n: int) -> settings:
    return settings(
        max_examples=n,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )


# -- the slow twins ---------------------------------------------------------------------------


def member_dict(sc: dict[str, Any], i: int) -> dict[str, Any]:
    """Member i of a JSON scenario, by hand: every list replaced by its i-th value."""
    out = copy.deepcopy(sc)
    out.pop("ensemble", None)
    obstacles = list(out.get("obstacles", []))
    obstacles += [e["obstacle"] for e in out.get("events", []) if e["type"] == "add_obstacle"]
    for ob in obstacles:
        for key in ("rate", "appears_at"):
            if isinstance(ob.get(key), list):
                ob[key] = ob[key][i]
    for hz in out.get("hazards", []):
        if "members" in hz:
            hz["arrival"] = hz.pop("members")[i]
    return out


def automaton_field(sc: dict[str, Any], include_events: bool = True) -> IntArray:
    """T read off the automaton: the first t at which each cell is occupied."""
    tl = Timeline(sc, include_events=include_events)
    final = tl.settle()
    out = np.full((tl.height, tl.width), NEVER, dtype=np.int64)
    for t in range(final + 1):
        occupied = np.asarray(tl.at(t), dtype=bool)
        out[occupied & (out == NEVER)] = t
    return out


def sorted_rank(fields: IntArray, rank: int) -> IntArray:
    return np.sort(fields, axis=0)[rank - 1]


# -- strategies -------------------------------------------------------------------------------


@st.composite
def ensembles(draw: st.DrawFn, events: bool = True) -> dict[str, Any]:
    """A random scenario made K members: some rates, appearance times and hazards per member."""
    sc = draw(scenarios(events=events, hazard=True))
    k = draw(st.integers(1, 4))
    sc["ensemble"] = k
    width = len(sc["grid"]["walls"][0]) if "walls" in sc["grid"] else sc["grid"]["width"]
    height = len(sc["grid"]["walls"]) if "walls" in sc["grid"] else sc["grid"]["height"]
    for ob in sc["obstacles"]:
        if draw(st.booleans()):
            ob["rate"] = draw(st.lists(decimal_rates(), min_size=k, max_size=k))
        if draw(st.booleans()):
            ob["appears_at"] = draw(st.lists(st.integers(0, 6), min_size=k, max_size=k))
    for ev in sc.get("events", []):
        if ev["type"] == "add_obstacle" and draw(st.booleans()):
            ev["obstacle"]["rate"] = draw(st.lists(decimal_rates(), min_size=k, max_size=k))
    for hz in sc.get("hazards", []):
        if draw(st.booleans()):
            rasters = [draw(hazards(width, height))["arrival"] for _ in range(k)]
            hz["members"] = rasters
            hz.pop("arrival")
    sc["planner"] = {"confidence": draw(st.sampled_from([1, 0.9, 0.75, 0.5, 0.34, 0.01]))}
    return sc


def prepared(sc: dict[str, Any]) -> Any:
    """caplan.prepare, or None when the start is occupied at t = 0 on T_q (a 422 by design)."""
    try:
        return caplan.prepare(sc)
    except caplan.ScenarioError as exc:
        assert exc.code in ("START_OCCUPIED", "GOAL_OCCUPIED"), exc
        return None


# -- the fields -------------------------------------------------------------------------------


@cases(200)
@given(ensembles())
def test_member_fields_equal_the_automaton_of_each_member(sc: dict[str, Any]) -> None:
    world = prepared(sc)
    if world is None:
        return
    k = sc["ensemble"]
    truths = np.stack([automaton_field(member_dict(sc, i)) for i in range(k)])
    assert np.array_equal(world.member_fields.stack(), truths)
    known = np.stack([automaton_field(member_dict(sc, i), include_events=False) for i in range(k)])
    rank = k - math.ceil(sc["planner"]["confidence"] * k - 1e-12) + 1
    assert np.array_equal(world.known_field, sorted_rank(known, rank))
    # The engine's truth (T_q of everything) and each surprise's occupancy (T_q so far) agree.
    assert np.array_equal(world.true_field, sorted_rank(truths, rank))


@cases(80)
@given(ensembles())
def test_member_scenario_is_member_i(sc: dict[str, Any]) -> None:
    model = caplan.load_scenario(sc)
    for i in range(sc["ensemble"]):
        mine = member_scenario(model, i).model_dump(mode="json", exclude_none=True)
        theirs = caplan.load_scenario(member_dict(sc, i)).model_dump(mode="json", exclude_none=True)
        assert mine == theirs


@cases(400)
@given(st.integers(1, 60), st.integers(1, 40), st.integers(0, 2**32 - 1), st.data())
def test_order_statistic_equals_a_sort(k: int, cells: int, seed: int, data: st.DataObject) -> None:
    rng = np.random.default_rng(seed)
    # Small times (many ties), NEVER and huge values, mixed cell by cell.
    pick = rng.integers(0, 3, size=(k, 1, cells))
    small = rng.integers(0, 30, size=(k, 1, cells))
    huge = rng.integers(0, 2**40, size=(k, 1, cells))
    fields = np.where(pick == 0, small, np.where(pick == 1, huge, NEVER)).astype(np.int64)
    rank = data.draw(st.integers(1, k))
    assert np.array_equal(order_statistic(fields, rank), sorted_rank(fields, rank))


@st.composite
def member_fields_cases(draw: st.DrawFn) -> MemberFields:
    """MemberFields built by hand: many members and varying obstacles, hop counts small (read
    from the per-distance tables), huge (past the tables' budget: read member by member) or
    NEVER, a shared field and sometimes per-member hazards."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    k = draw(st.integers(1, 60))
    cells = draw(st.integers(1, 30))
    count = draw(st.integers(0, 6))
    far = draw(st.booleans())
    obstacles = []
    for _ in range(count):
        kind = rng.integers(0, 4 if far else 3, size=cells)
        small = rng.integers(0, 25, size=cells)
        huge = rng.integers(10**5, 2**31 - 1, size=cells)
        distance = np.where(kind < 2, small, np.where(kind == 2, NEVER, huge)).astype(np.int64)
        num = rng.integers(1, 12, size=k).astype(np.int64)
        den = rng.integers(1, 12, size=k).astype(np.int64)
        appears = rng.integers(0, 15, size=k).astype(np.int64)
        obstacles.append(VaryingObstacle(distance, num, den, appears))
    base = np.where(
        rng.integers(0, 3, size=cells) == 0, rng.integers(0, 40, size=cells), NEVER
    ).astype(np.int64)
    hazards = ()
    if draw(st.booleans()):
        hazards = (rng.integers(0, 60, size=(k, cells)).astype(np.int64),)
    return MemberFields((1, cells), k, base, tuple(obstacles), hazards)


@cases(500)
@given(member_fields_cases(), st.data())
def test_compiled_scan_equals_a_sort(fields: MemberFields, data: st.DataObject) -> None:
    stack = fields.stack()
    rank = data.draw(st.integers(1, fields.members))
    assert np.array_equal(fields.order_statistic(rank), sorted_rank(stack, rank))
    at = data.draw(st.integers(0, 60))
    want = np.count_nonzero(stack <= at, axis=0) / fields.members
    assert np.array_equal(fields.probability_at(at), want)


def test_confidence_rank() -> None:
    assert confidence_rank(20, 1.0) == 1  # the earliest member
    assert confidence_rank(20, 0.9) == 3  # safe cell by cell in 18 of 20
    assert confidence_rank(20, 0.5) == 11
    assert confidence_rank(20, 0.01) == 20
    assert confidence_rank(3, 0.7) == 1  # ceil(2.1) = 3, read exactly (no float 2.0999...)
    assert confidence_rank(10, 0.3) == 8  # ceil(3) = 3 exactly, though 0.3 * 10 is 3.0000000004
    assert confidence_rank(1, 0.2) == 1


@cases(100)
@given(ensembles(events=False), st.integers(0, 30))
def test_probability_equals_the_loop(sc: dict[str, Any], at: int) -> None:
    world = prepared(sc)
    if world is None:
        return
    fields = world.member_fields.stack()
    want = sum((f <= at).astype(float) for f in fields) / len(fields)
    got = probability_at(fields, at)
    assert got.dtype == np.float64 and np.array_equal(got, want)
    fused = probability_at(world.member_fields, at)  # one compiled pass, no stack
    assert fused.dtype == np.float64 and np.array_equal(fused, want)
    for rank in range(1, len(fields) + 1):
        assert np.array_equal(world.member_fields.order_statistic(rank), sorted_rank(fields, rank))


# -- the verdict ------------------------------------------------------------------------------


@cases(150)
@given(ensembles(), st.sampled_from(["exact_time", "exact_length", "adaptive"]))
def test_survival_equals_the_checker_on_each_member(sc: dict[str, Any], name: str) -> None:
    world = prepared(sc)
    if world is None:
        return
    res = caplan.plan({**sc, "planner": {**sc["planner"], "name": name}})
    k = sc["ensemble"]
    verdicts = [check_trajectory(member_dict(sc, i), res.trajectory) for i in range(k)]
    assert all(v is None or v.kind in ("occupied", "corner") for v in verdicts), verdicts
    safe = sum(v is None for v in verdicts)
    v = res.verified
    assert (v.members_safe, v.survival) == (safe, safe / k)
    assert v.collision_free == (safe == k)
    hits = [(x.time, i) for i, x in enumerate(verdicts) if x is not None]
    if hits:
        time, member = min(hits)
        assert v.first_collision is not None
        assert (v.first_collision.time, v.first_collision.member) == (time, member)
        assert v.first_collision.cell in verdicts[member].cells  # type: ignore[union-attr]
    else:
        assert v.first_collision is None
    # min_margin: on the earliest member at each cell.
    earliest = world.member_fields.stack().min(axis=0)
    alone = verify_members(res.trajectory, earliest, bool(sc["robot"]["corner_cutting"]))
    assert v.min_margin == alone.min_margin


def test_confidence_trades_arrival_for_survival() -> None:
    # Two ways round a wall: the top one (14 steps) burns early in member 0 and never in
    # member 1; the bottom one (16 steps) never burns. Confidence 1 takes the bottom one, 0.5
    # (the later member, cell by cell) the top one, surviving in one member of two.
    sc: dict[str, Any] = {
        "grid": {"walls": ["." * 13, "." + "@" * 11 + ".", "." + "@" * 11 + ".", "." * 13]},
        "start": [0, 1],
        "goal": [12, 1],
        "ensemble": 2,
        "obstacles": [{"cells": [[6, 0]], "rate": 1, "max_extent": 2, "appears_at": [0, 100]}],
    }
    for name in PLANNERS[:3]:  # max_margin goes round: its margin there is unbounded
        careful = caplan.plan({**sc, "planner": {"name": name}})
        bold = caplan.plan({**sc, "planner": {"name": name, "confidence": 0.5}})
        assert (careful.arrival_time, careful.verified.survival) == (16, 1.0)
        assert careful.verified.min_margin is None  # nothing on its way ever burns
        assert (bold.arrival_time, bold.verified.survival) == (14, 0.5)
        assert bold.verified.first_collision is not None
        assert bold.verified.first_collision.member == 0
        assert bold.verified.min_margin == 0 - 7 - 1  # on (6, 0) at t = 7, burning from t = 0


# -- errors and limits ------------------------------------------------------------------------


BASE: dict[str, Any] = {"grid": {"walls": ["....", "...."]}, "start": [0, 0], "goal": [3, 1]}


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (
            {"ensemble": 2, "obstacles": [{"cells": [[2, 0]], "rate": [1, 2, 3]}]},
            "obstacles[0].rate",
        ),
        (
            {
                "ensemble": 3,
                "obstacles": [
                    {"cells": [[2, 0]], "rate": 1},
                    {"cells": [[2, 1]], "rate": 1, "appears_at": [1, 2]},
                ],
            },
            "obstacles[1].appears_at",
        ),
        (
            {"ensemble": 2, "obstacles": [{"cells": [[2, 0]], "rate": [1, -1]}]},
            "obstacles[0].rate[1]",
        ),
        ({"obstacles": [{"cells": [[2, 0]], "rate": [1, 2]}]}, "obstacles[0].rate"),
        ({"ensemble": 0}, "ensemble"),
        ({"ensemble": 1.5}, "ensemble"),
        ({"planner": {"confidence": 0}}, "planner.confidence"),
        ({"planner": {"confidence": 1.01}}, "planner.confidence"),
        ({"planner": {"confidence": float("nan")}}, "planner.confidence"),
        (
            {"ensemble": 2, "hazards": [{"per_step": 1, "members": [[[0, 1, 2, 3]] * 2]}]},
            "hazards[0].members",
        ),
        ({"hazards": [{"per_step": 1}]}, "hazards[0].arrival"),
        (
            {
                "ensemble": 2,
                "events": [
                    {"at": 1, "type": "add_obstacle", "obstacle": {"cells": [[2, 0]], "rate": [1]}}
                ],
            },
            "events[0].obstacle.rate",
        ),
    ],
)
def test_bad_ensembles_name_the_field(change: dict[str, Any], field: str) -> None:
    with pytest.raises(caplan.ScenarioError) as err:
        caplan.plan({**BASE, **change})
    assert err.value.field == field, err.value
    assert err.value.code == "INVALID_SCENARIO"


def test_members_over_the_limit() -> None:
    sc = {**BASE, "ensemble": 5}
    with pytest.raises(caplan.LimitExceeded) as err:
        caplan.plan(sc, limits=InputLimits(max_members=4))
    assert err.value.field == "ensemble" and "4" in err.value.message
    assert caplan.plan(sc, limits=InputLimits(max_members=5)).status == "reached"


def test_a_hazard_raster_of_the_wrong_size_names_members() -> None:
    sc = {**BASE, "ensemble": 2, "hazards": [{"per_step": 1, "members": [[[1, 2, 3]] * 2] * 2}]}
    with pytest.raises(caplan.ScenarioError) as err:
        caplan.plan(sc)
    assert err.value.field == "hazards[0].members" and "3x2" in err.value.message


def test_single_valued_results_report_one_member() -> None:
    res = caplan.plan(BASE)
    assert (res.verified.members_safe, res.verified.survival) == (1, 1.0)
    assert res.verified.collision_free


# -- the sampler ------------------------------------------------------------------------------


RANGED: dict[str, Any] = {
    "grid": {"walls": ["." * 12] * 8},
    "start": [0, 0],
    "goal": [11, 7],
    "obstacles": [
        {
            "cells": [[6, 4]],
            "rate": 0.5,
            "appears_at": 4,
            "uncertain": {"rate": 0.3, "appears_at": 2},
        },
        {"cells": [[2, 6]], "rate": 0.2},
        {"cells": [[9, 1]], "rate": 1, "uncertain": {"rate": 0.5}},
    ],
    "events": [
        {
            "at": 3,
            "type": "add_obstacle",
            "obstacle": {"cells": [[1, 1]], "rate": 0.4, "uncertain": {"rate": 0.1}},
        }
    ],
}


def test_sample_is_reproducible_and_within_the_ranges() -> None:
    one = sample(RANGED, members=20, seed=7)
    assert one == sample(RANGED, members=20, seed=7)
    assert one != sample(RANGED, members=20, seed=8)
    assert one["ensemble"] == 20
    first, plain, fast = one["obstacles"]
    assert len(first["rate"]) == 20 and all(0.35 - 1e-9 <= r <= 0.65 + 1e-9 for r in first["rate"])
    assert all(2 <= a <= 6 for a in first["appears_at"]) and len(set(first["appears_at"])) > 1
    assert plain == {"cells": [[2, 6]], "rate": 0.2}  # no range: given once
    assert "appears_at" not in fast and all(0.5 <= r <= 1.5 for r in fast["rate"])
    assert all(len(repr(r).replace("0.", "")) <= 6 for r in first["rate"])  # short decimals
    assert len(one["events"][0]["obstacle"]["rate"]) == 20
    assert "uncertain" not in json_text(one)
    assert RANGED["obstacles"][0]["uncertain"] == {"rate": 0.3, "appears_at": 2}  # untouched
    res = caplan.plan(one)
    assert res.verified.members_safe is not None and 0 <= res.verified.members_safe <= 20


def json_text(data: Any) -> str:
    import json

    return json.dumps(data)


@pytest.mark.parametrize(
    ("scenario", "kwargs", "field"),
    [
        (
            {**RANGED, "obstacles": [{"cells": [[1, 1]], "rate": 1, "uncertain": {"rate": 1}}]},
            {},
            "obstacles[0].uncertain.rate",
        ),
        (
            {**RANGED, "obstacles": [{"cells": [[1, 1]], "rate": 1, "uncertain": {"rate": -0.1}}]},
            {},
            "obstacles[0].uncertain.rate",
        ),
        (
            {
                **RANGED,
                "obstacles": [{"cells": [[1, 1]], "rate": 1, "uncertain": {"appears_at": 1.5}}],
            },
            {},
            "obstacles[0].uncertain.appears_at",
        ),
        (
            {**RANGED, "obstacles": [{"cells": [[1, 1]], "rate": 1, "uncertain": {"speed": 1}}]},
            {},
            "obstacles[0].uncertain.speed",
        ),
        (
            {**RANGED, "obstacles": [{"cells": [[1, 1]], "rate": 1, "uncertain": 0.2}]},
            {},
            "obstacles[0].uncertain",
        ),
        ({**RANGED, "obstacles": [{"cells": [[1, 1]], "rate": -1}]}, {}, "obstacles[0].rate"),
        (
            {**RANGED, "ensemble": 2, "obstacles": [{"cells": [[1, 1]], "rate": [1, 2]}]},
            {},
            "ensemble",
        ),
        (RANGED, {"members": 0}, "members"),
        (RANGED, {"seed": -1}, "seed"),
        (
            {
                **RANGED,
                "events": [
                    {
                        "at": 3,
                        "type": "add_obstacle",
                        "obstacle": {"cells": [[1, 1]], "rate": 1, "uncertain": {"appears_at": 2}},
                    }
                ],
            },
            {},
            "events[0].obstacle.uncertain.appears_at",
        ),
    ],
)
def test_sample_errors_name_the_field(scenario: Any, kwargs: dict[str, Any], field: str) -> None:
    args = {"members": 3, "seed": 1, **kwargs}
    with pytest.raises(caplan.ScenarioError) as err:
        sample(scenario, **args)
    assert err.value.field == field, err.value


def test_sample_over_the_member_limit() -> None:
    with pytest.raises(caplan.LimitExceeded) as err:
        sample(RANGED, members=11, seed=0, limits=InputLimits(max_members=10))
    assert err.value.field == "members"


def test_huge_rate_denominators_take_the_exact_path() -> None:
    # 1e-11 is 1/10^11: d * den could leave int64, so each member is built on its own.
    sc = {**BASE, "ensemble": 2, "obstacles": [{"cells": [[2, 0]], "rate": [1e-11, 0.5]}]}
    world = caplan.prepare(sc)
    # (the automaton would need 10^11 steps: the single-world field is the twin here)
    truths = np.stack([caplan.occupancy_times(member_dict(sc, i)) for i in range(2)])
    assert np.array_equal(world.member_fields.stack(), truths)
    assert world.member_fields.obstacles == ()  # the member stack, not the hop-count form
    assert np.array_equal(world.known_field, truths.min(axis=0))

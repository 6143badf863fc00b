"""The paper's step policy (SPEC section 5, v1.1): front speed, both readings of reduction 1,
reduction 2 only on real cover, and what every interval reports."""

from __future__ import annotations

import asyncio
import concurrent.futures
import json
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import caplan
from caplan.engine import situation_in
from caplan.errors import ScenarioError
from caplan.field import obstacle_occupancy
from caplan.plugin import StepContext, step_context
from caplan.world import World

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
READINGS = ("pairs", "obstacles")


def open_grid(width: int, height: int) -> dict[str, Any]:
    return {"walls": ["." * width for _ in range(height)]}


def with_policy(sc: dict[str, Any], reduction1: str) -> dict[str, Any]:
    policy = {"name": "paper", "reduction1": reduction1}
    return {**sc, "planner": {"name": "adaptive", "step_policy": policy}}


def context(world: World, t: int, position: tuple[int, int]) -> StepContext:
    """What the engine hands the policy at ``t``, with the straight line as the robot's path."""
    situation = situation_in(world, time=t, position=position)
    return step_context(situation, np.array([position, world.goal], dtype=np.int64))


def choose(sc: dict[str, Any], t: int, position: tuple[int, int] | None = None) -> Any:
    world = caplan.prepare(sc)
    policy = world.planner.policy  # the adaptive planner's step policy, built in its setup
    return policy.choose(context(world, t, position or world.start))


# -- the front's speed: equal maps, equal Ts ----------------------------------------------------


def scaled_offsets(offsets: list[list[int]], k: int) -> list[list[int]]:
    """The offsets k steps of ``offsets`` reach at once: sums of k moves, staying put allowed."""
    reach = {(0, 0)}
    for _ in range(k):
        reach = {(x + dx, y + dy) for x, y in reach for dx, dy in [(0, 0), *offsets]}
    return sorted([x, y] for x, y in reach - {(0, 0)})


@st.composite
def neighbourhood_pairs(draw: st.DrawFn) -> tuple[Any, Any, int]:
    """(coarse, fine, k): one step of ``coarse`` is k steps of ``fine``."""
    k = draw(st.integers(2, 3))
    kind = draw(st.sampled_from(["moore", "von_neumann", "custom"]))
    if kind != "custom":
        r = draw(st.integers(1, 2))
        return {"name": kind, "range": r * k}, {"name": kind, "range": r}, k
    cells = st.tuples(st.integers(-2, 2), st.integers(-2, 2)).filter(lambda c: c != (0, 0))
    fine = [list(c) for c in draw(st.lists(cells, min_size=1, max_size=4, unique=True))]
    coarse = {"name": "custom", "offsets": scaled_offsets(fine, k)}
    return coarse, {"name": "custom", "offsets": fine}, k


@st.composite
def twin_scenarios(draw: st.DrawFn) -> tuple[dict[str, Any], dict[str, Any]]:
    """One scenario twice, its obstacle "x" once coarse at rate r, once fine at rate k * r.

    Open grids: with walls the view cannot say which cells are walls, and reduction 2's lower
    bound on a cover then depends on how a neighbourhood jumps them (see the policy's notes).
    """
    width, height = draw(st.integers(8, 18)), draw(st.integers(8, 18))
    cell = st.tuples(st.integers(0, width - 1), st.integers(0, height - 1)).map(list)
    coarse, fine, k = draw(neighbourhood_pairs())
    rate = draw(st.integers(1, 2))
    extent = draw(st.none() | st.integers(1, 4))
    seed = draw(st.lists(cell, min_size=1, max_size=3, unique_by=tuple))
    appears = draw(st.integers(0, 3))
    others = [
        {
            "id": f"o{n}",
            "cells": draw(st.lists(cell, min_size=1, max_size=2, unique_by=tuple)),
            "rate": draw(st.sampled_from([0.1, 0.25, 0.5, 1, 2])),
            "neighborhood": draw(st.sampled_from(["moore", "von_neumann"])),
        }
        for n in range(draw(st.integers(0, 2)))
    ]
    start, goal = draw(cell), draw(cell)
    seeds = {tuple(c) for o in others for c in o["cells"]} | {tuple(c) for c in seed}
    assume(tuple(start) not in seeds and tuple(goal) not in seeds and start != goal)

    reading = draw(st.sampled_from(READINGS))
    base = {"grid": open_grid(width, height), "start": start, "goal": goal}

    def scenario(hood: Any, r: int, m: int | None) -> dict[str, Any]:
        x = {"id": "x", "cells": seed, "rate": r, "neighborhood": hood, "appears_at": appears}
        return with_policy({**base, "obstacles": [{**x, "max_extent": m}, *others]}, reading)

    return scenario(coarse, rate, extent), scenario(
        fine, rate * k, None if extent is None else extent * k
    )


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(twin_scenarios(), st.integers(0, 8))
def test_obstacles_that_make_the_same_maps_get_the_same_ts(
    twins: tuple[dict[str, Any], dict[str, Any]], t: int
) -> None:
    coarse, fine = twins
    # First make sure they are twins: the same occupancy time in every cell, so the same maps.
    same = np.array_equal(caplan.occupancy_times(coarse), caplan.occupancy_times(fine))
    assume(same)
    assert choose(coarse, t) == choose(fine, t)
    a, b = caplan.plan(coarse), caplan.plan(fine)
    assert [iv.policy_step for iv in a.intervals] == [iv.policy_step for iv in b.intervals]
    assert a.trajectory == b.trajectory


def test_moore_range_2_at_rate_1_is_moore_range_1_at_rate_2() -> None:
    # The case: the same maps, and (before v1.1) Ts = 16 against 8.
    base = {"grid": open_grid(60, 30), "start": [0, 15], "goal": [59, 15]}
    one = {"id": "o", "cells": [[30, 0]], "rate": 2, "neighborhood": "moore"}
    two = {**one, "rate": 1, "neighborhood": {"name": "moore", "range": 2}}
    a, b = {**base, "obstacles": [one]}, {**base, "obstacles": [two]}
    assert np.array_equal(caplan.occupancy_times(a), caplan.occupancy_times(b))
    assert choose(a, 0) == choose(b, 0)
    # Vr = (half the 33.5-cell gap) / (2 * sqrt 2 cells a step) = 5.9: Ts = 5.
    assert choose(a, 0).steps == 5


# -- reduction 2: only a real cover, by a faster front -------------------------------------------


def test_a_slower_rate_can_be_the_faster_front() -> None:
    # The case: Moore range 3 at rate 0.5 runs 1.5 rings of 3 cells a step, faster than
    # a Moore range 1 block at rate 0.6; sitting inside that block, it is not dropped.
    block = [[x, y] for x in range(20, 31) for y in range(0, 9)]
    sc = {
        "grid": open_grid(40, 20),
        "start": [0, 15],
        "goal": [39, 15],
        "obstacles": [
            {"id": "block", "cells": block, "rate": 0.6},
            {
                "id": "inside",
                "cells": [[25, 4]],
                "rate": 0.5,
                "neighborhood": {"name": "moore", "range": 3},
            },
        ],
    }
    assert choose(sc, 0).considered == ("block", "inside")
    # At rate 0.1 the range-3 front is the slower one, and inside the block it is dropped.
    sc["obstacles"][1]["rate"] = 0.1
    assert choose(sc, 0).considered == ("block",)


def test_a_disc_around_the_seed_is_no_cover() -> None:
    # Two seed cells 10 apart: the disc about their centroid holds the slow one's seed from
    # t = 0, the cells only from t = 5, when the rings from each end meet in the middle.
    sc = {
        "grid": open_grid(21, 21),
        "start": [0, 20],
        "goal": [20, 20],
        "obstacles": [
            {"id": "ends", "cells": [[0, 5], [10, 5]], "rate": 1},
            {"id": "middle", "cells": [[5, 5]], "rate": 0.1},
        ],
    }
    considered = [choose(sc, t, (0, 20)).considered for t in range(8)]
    assert considered[:5] == [("ends", "middle")] * 5
    assert considered[5:] == [("ends",)] * 3


def walled_grid(draw: st.DrawFn, width: int, height: int) -> list[str]:
    rows = draw(
        st.lists(
            st.lists(st.sampled_from("....@"), min_size=width, max_size=width),
            min_size=height,
            max_size=height,
        )
    )
    return ["".join(r) for r in rows]


@st.composite
def walled_scenarios(draw: st.DrawFn) -> dict[str, Any]:
    width, height = draw(st.integers(6, 14)), draw(st.integers(6, 14))
    walls = walled_grid(draw, width, height)
    free = [[x, y] for y in range(height) for x in range(width) if walls[y][x] == "."]
    assume(len(free) >= 4)
    cell = st.sampled_from(free)
    hood = st.sampled_from(
        ["moore", "von_neumann", {"name": "moore", "range": 2}, {"name": "von_neumann", "range": 2}]
    )
    obstacles = [
        {
            "id": f"o{n}",
            # Seeds on open ground: a seed on a wall is the one case the view cannot tell apart.
            "cells": draw(st.lists(cell, min_size=1, max_size=8, unique_by=tuple)),
            "rate": draw(st.sampled_from([0.1, 0.2, 0.5, 1, 1.5, 3])),
            "neighborhood": draw(hood),
            "through_walls": draw(st.booleans()),
            "appears_at": draw(st.integers(0, 2)),
            "max_extent": draw(st.none() | st.integers(1, 5)),
        }
        for n in range(draw(st.integers(2, 4)))
    ]
    start, goal = draw(cell), draw(cell)
    seeds = {tuple(c) for o in obstacles for c in o["cells"]}
    assume(tuple(start) not in seeds and tuple(goal) not in seeds)
    return {"grid": {"walls": walls}, "start": start, "goal": goal, "obstacles": obstacles}


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(walled_scenarios(), st.integers(0, 10))
def test_a_dropped_obstacle_is_really_covered_by_a_faster_one(sc: dict[str, Any], t: int) -> None:
    # The slow twin: every obstacle's true cells at t, from its own occupancy time.
    world = caplan.prepare(sc)
    decision = choose(sc, t)
    views = {o.id: world.obstacle_view(o) for o in world.known_obstacles}
    cells = {o.id: obstacle_occupancy(o, world.walls) <= t for o in world.known_obstacles}
    # Speeds compared exactly, squared: rate^2 * (longest offset)^2.
    speed = {o.id: o.rate**2 * int(np.max(np.sum(o.offsets**2, axis=1))) for o in views.values()}
    growing = [o.id for o in views.values() if o.still_growing(t)]
    # The default reading keeps every obstacle it does not drop by reduction 2.
    for j in set(growing) - set(decision.considered):
        assert any(
            i != j
            and speed[i] > speed[j]
            and t >= views[i].appears_at
            and t >= views[j].appears_at
            and not np.any(cells[j] & ~cells[i] & ~world.walls)
            for i in growing
        ), (j, t)


# -- reduction 1: the two readings ---------------------------------------------------------------


def test_the_reading_pairs_keeps_vr_for_an_obstacle_in_no_crossing_pair() -> None:
    # The case: one obstacle beside the path; a second, far, on the same side. Their
    # segment does not cross the path: "obstacles" then forgets both and Ts jumps to the goal.
    base = {"grid": open_grid(60, 40), "start": [0, 30], "goal": [59, 30]}
    near = {"id": "near", "cells": [[20, 20]], "rate": 0.25}
    far = {"id": "far", "cells": [[40, 2]], "rate": 0.25}
    alone = {**base, "obstacles": [near]}
    both = {**base, "obstacles": [near, far]}
    for reading in READINGS:  # a lone obstacle counts in either reading
        assert choose(with_policy(alone, reading), 0).considered == ("near",)
    lone_ts = choose(with_policy(alone, "pairs"), 0).steps
    assert choose(with_policy(both, "pairs"), 0).steps == lone_ts
    assert choose(with_policy(both, "pairs"), 0).considered == ("near", "far")
    assert choose(with_policy(both, "obstacles"), 0).considered == ()
    assert choose(with_policy(both, "obstacles"), 0).steps == 59 > lone_ts


def test_a_bad_reading_names_the_field() -> None:
    sc = with_policy({"grid": open_grid(5, 5), "start": [0, 0], "goal": [4, 4]}, "nope")
    with pytest.raises(ScenarioError) as info:
        caplan.plan(sc)
    assert info.value.field == "planner.step_policy.reduction1"
    assert "pairs" in str(info.value) and "nope" in str(info.value)


def test_the_service_answers_a_bad_reading_with_a_422() -> None:
    from caplan.api.app import create_app
    from caplan.api.settings import Settings

    sc = with_policy({"grid": open_grid(5, 5), "start": [0, 0], "goal": [4, 4]}, "nope")

    async def post() -> httpx.Response:
        app = create_app(Settings(warm_up=False))
        async with app.router.lifespan_context(app):
            transport = httpx.ASGITransport(app=app)
            async with httpx.AsyncClient(transport=transport, base_url="http://caplan.test") as c:
                return await c.post("/v1/plan", json=sc)

    # Its own thread, so its own event loop, whatever loop the test runner has going.
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        answer = pool.submit(lambda: asyncio.run(post())).result()
    assert answer.status_code == 422
    error = answer.json()["error"]
    assert error["field"] == "planner.step_policy.reduction1" and "nope" in error["message"]


# -- every interval: the policy's Ts, the Ts used, a verified plan -------------------------------


@st.composite
def adaptive_scenarios(draw: st.DrawFn) -> dict[str, Any]:
    sc = draw(walled_scenarios())
    if draw(st.booleans()):  # a surprise: safety is then promised for what was known only
        at = draw(st.integers(1, 6))
        hidden = {"cells": [sc["goal"]], "rate": 0.5}
        sc["events"] = [{"at": at, "type": "add_obstacle", "obstacle": hidden}]
    sc["limits"] = {"max_time": draw(st.integers(6, 60))}
    return with_policy(sc, draw(st.sampled_from(READINGS)))


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(adaptive_scenarios())
def test_every_interval_reports_the_policy_step_and_every_plan_is_verified(
    sc: dict[str, Any],
) -> None:
    res = caplan.plan(sc)
    for iv in res.intervals:
        assert iv.policy_step is not None and iv.policy_step >= iv.step >= 1
    if not sc.get("events"):
        assert res.verified.collision_free, res.verified


def example(name: str) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((EXAMPLES / f"{name}.json").read_text("utf-8"))
    return data


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("paper-*.json")), ids=lambda p: p.stem)
@pytest.mark.parametrize("reading", READINGS)
def test_the_paper_examples_stay_safe(path: Path, reading: str) -> None:
    res = caplan.plan(with_policy(example(path.stem), reading))
    assert res.status == "reached" and res.verified.collision_free
    assert all(iv.policy_step is not None and iv.policy_step >= iv.step for iv in res.intervals)


def test_figure_4_arrives_within_2_percent_of_the_optimum() -> None:
    sc = example("paper-fig4-four-plus-two")
    best = caplan.plan(sc, planner="exact_time").arrival_time
    arrival = caplan.plan(sc).arrival_time
    assert best is not None and arrival is not None
    assert arrival <= 1.02 * best


def test_the_comparison_script_counts_what_it_planned() -> None:
    from benchmarks.policies import compare, table

    reachable, tallies = compare(6, seed=7)
    assert 0 <= reachable <= 6
    for t in tallies.values():
        assert t.verified == 6  # no surprises: every adaptive plan is safe
        assert len(t.ratios) <= min(t.reached, reachable) and all(r >= 1.0 for r in t.ratios)
        assert 0 <= t.shortened <= t.intervals
    assert "| pairs |" in table(6, reachable, tallies)

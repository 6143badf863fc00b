"""Pictures of ensembles, margins and fleets: P(occupied at t) shading, the trajectory in its
margin's colours, agents as dots with trails; each checked at known pixels against the library's
own numbers (caplan.predict(probability=True), the verdict's margins, the agents' runs)."""

from __future__ import annotations

import dataclasses
import io
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("matplotlib")
pytest.importorskip("PIL")

from PIL import Image

import caplan
from caplan.field import NEVER
from caplan.render import build_scene, render_gif, render_png
from caplan.render.animate import _probability_thresholds, draw_frame
from caplan.render.figure import _robot_handles, draw_figure, margin_label, survival_label
from caplan.render.fleet import MAX_NAMED, TRAIL, fleet_handles, fleet_summary
from caplan.render.scene import Fleet, Scene, step_margins
from caplan.render.style import (
    AGENT_COLOURS,
    CERTAIN,
    FREE,
    GOAL,
    agent_colour,
    hex_rgb,
    margin_bin,
    margin_palette,
    probability_band,
    probability_levels,
    probability_palette,
)

WALLS = [
    "..............",
    "..............",
    "..............",
    "..............",
    "...@@@@@@.....",
    "..............",
    "..............",
    "..............",
]


def ensemble(**extra: Any) -> dict[str, Any]:
    """Three members of one fire: fast and early, half speed, quarter speed and late. At q = 0.6
    the robot plans on the middle member and is hit in the fast one (survival 2/3)."""
    base: dict[str, Any] = {
        "name": "three fires",
        "grid": {"walls": WALLS},
        "start": [0, 7],
        "goal": [13, 7],
        "ensemble": 3,
        "obstacles": [
            {
                "id": "fire",
                "cells": [[7, 0]],
                "rate": [1, 0.5, 0.25],
                "appears_at": [0, 2, 4],
            }
        ],
        "planner": {"name": "exact_time", "confidence": 0.6},
    }
    base.update(extra)
    return base


def pixel(image: Image.Image, at: tuple[int, int]) -> tuple[int, int, int]:
    value = image.convert("RGB").getpixel(at)
    assert isinstance(value, tuple)
    return (int(value[0]), int(value[1]), int(value[2]))


@pytest.fixture(scope="module")
def scene() -> Scene:
    return build_scene(ensemble())


def probability_colour(p: float, members: int) -> tuple[int, int, int]:
    levels = probability_levels(members)
    band = int(probability_band(np.array([p]), levels)[0])
    return hex_rgb(FREE) if band == 0 else probability_palette(levels)[band - 1]


def near_the_route(scene: Scene, cell: tuple[int, int], reach: int = 2) -> bool:
    traj = scene.routes[0].result.trajectory
    marks = [*traj, scene.start, *(g for _, g in scene.goals), (7, 0)]
    return any(max(abs(cell[0] - c[0]), abs(cell[1] - c[1])) <= reach for c in marks if c)


# -- probability ---------------------------------------------------------------------------------


def test_the_run_is_an_ensemble_with_partial_probabilities(scene: Scene) -> None:
    assert scene.ensemble == 3 and scene.margin_colours
    res = scene.routes[0].result
    assert res.status == "reached"
    p = caplan.predict(ensemble(), 5, probability=True)
    assert {0.0, 1.0} <= set(np.unique(p)) and ((p > 0) & (p < 1)).any()


@pytest.mark.parametrize("at", [0, 3, 5, 9, 20])
def test_png_at_t_shades_the_probability_caplan_predicts(scene: Scene, at: int) -> None:
    image = draw_figure(scene, at=at)
    png = Image.open(io.BytesIO(image.data))
    p = caplan.predict(ensemble(), at, probability=True)
    checked = 0
    for y in range(scene.height):
        for x in range(scene.width):
            if scene.walls[y, x] or near_the_route(scene, (x, y)):
                continue
            want = probability_colour(float(p[y, x]), 3)
            assert pixel(png, image.geometry.centre((x, y))) == want, (x, y, p[y, x])
            checked += 1
    assert checked > 20


def test_full_probability_has_its_own_colour() -> None:
    palette = probability_palette(probability_levels(3))
    assert palette[-1] == hex_rgb(CERTAIN)
    assert len(set(palette)) == len(palette) and hex_rgb(FREE) not in palette
    assert probability_colour(1.0, 3) == hex_rgb(CERTAIN)
    assert probability_colour(0.0, 3) == hex_rgb(FREE)
    # 0.3 of 10 members is band 3 (not 2.9999...), 1/3 of 3 members band 1.
    assert probability_band(np.array([0.3, 1 / 3]), 10)[0] == 3
    assert probability_band(np.array([1 / 3]), 3)[0] == 1
    assert probability_levels(50) == 20 and probability_levels(1) == 1


@st.composite
def member_times(draw: st.DrawFn) -> tuple[int, np.ndarray]:
    k = draw(st.integers(1, 45))
    cells = draw(st.integers(1, 12))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    times = rng.integers(0, 20, size=(k, 1, cells))
    times = np.where(rng.integers(0, 4, size=times.shape) == 0, NEVER, times)
    return k, times.astype(np.int64)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(member_times(), st.integers(0, 22))
def test_gif_bands_are_the_probability_bands(case: tuple[int, np.ndarray], t: int) -> None:
    """The animation's per-frame bands (from order statistics) are floor(P * levels) of the
    probability map, for any K (up to 45: fewer bands than members) and t."""
    k, times = case
    from caplan.ensemble import MemberFields

    flat = times.reshape(k, -1)
    members = MemberFields((1, flat.shape[1]), k, np.full(flat.shape[1], NEVER), (), (flat,))
    fake = dataclasses.replace(build_scene(ensemble()), members=members)
    thresholds = _probability_thresholds(fake)
    assert thresholds is not None
    bands = np.count_nonzero(thresholds <= t, axis=0)
    want = probability_band(members.probability_at(t), probability_levels(k))
    assert np.array_equal(bands, want)


def test_gif_frame_shades_the_probability(scene: Scene) -> None:
    for t in (2, 6):
        frame, g = draw_frame(scene, t)
        p = caplan.predict(ensemble(), t, probability=True)
        for y in range(scene.height):
            for x in range(scene.width):
                if scene.walls[y, x] or near_the_route(scene, (x, y), reach=3):
                    continue
                assert pixel(frame, g.centre((x, y))) == probability_colour(float(p[y, x]), 3)


def test_one_world_keeps_the_time_bands() -> None:
    one = ensemble(ensemble=1, obstacles=[{"id": "fire", "cells": [[7, 0]], "rate": 0.25}])
    single = build_scene(one)
    assert single.ensemble == 1 and single.probability_at(3) is None
    assert _probability_thresholds(single) is None
    assert not single.margin_colours  # no margin asked for, one world: planner colours


# -- margins -------------------------------------------------------------------------------------


def slow_step_margins(
    scene: Scene, trajectory: list[tuple[int, int]], corner_cutting: bool
) -> list[int | None]:
    """Per step t, the least T_i(c) - t - 1 over members and the cells checked at t, by loops."""
    assert scene.members is not None
    stack = scene.members.stack()
    out: list[int | None] = []
    for t, (x, y) in enumerate(trajectory):
        cells = [(x, y)]
        if t > 0 and not corner_cutting:
            px, py = trajectory[t - 1]
            if abs(x - px) == 1 and abs(y - py) == 1:
                cells += [(x, py), (px, y)]
        values = [
            int(stack[i, cy, cx]) - t - 1
            for i in range(len(stack))
            for cx, cy in cells
            if stack[i, cy, cx] < NEVER
        ]
        out.append(min(values) if values else None)
    return out


def test_step_margins_are_the_verdicts(scene: Scene) -> None:
    route = scene.routes[0]
    res = route.result
    assert route.margins == tuple(slow_step_margins(scene, res.trajectory, False))
    assert min(m for m in route.margins if m is not None) == res.verified.min_margin
    assert scene.members is not None
    again = step_margins(res.trajectory, scene.members, False)
    assert again == route.margins


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 6), st.sampled_from([0.34, 0.67, 1.0]), st.booleans())
def test_step_margins_equal_the_loop(margin: int, q: float, cutting: bool) -> None:
    sc = ensemble(robot={"margin": margin, "corner_cutting": cutting})
    sc["planner"] = {"name": "exact_time", "confidence": q}
    try:
        scene = build_scene(sc)
    except caplan.ScenarioError:
        return  # the start inside the margin: a 422 by design
    res = scene.routes[0].result
    assert scene.routes[0].margins == tuple(slow_step_margins(scene, res.trajectory, cutting))
    least = [m for m in scene.routes[0].margins if m is not None]
    assert (min(least) if least else None) == res.verified.min_margin


def test_margin_bins() -> None:
    assert [margin_bin(m) for m in (-3, -1, 0, 1, 2, 3, 5, 6, 10, 11, 20, 21, None)] == [
        0,
        0,
        1,
        2,
        2,
        3,
        3,
        4,
        4,
        5,
        5,
        6,
        6,
    ]
    palette = margin_palette()
    assert len(set(palette)) == len(palette) == 7
    red, cool = palette[0], palette[-1]
    assert red[0] > 150 and red[2] < 80  # a hit is red
    assert cool[2] > cool[0]  # never or far is blue


def test_png_trajectory_in_margin_colours(scene: Scene) -> None:
    image = draw_figure(scene)
    png = Image.open(io.BytesIO(image.data))
    route = scene.routes[0]
    traj = route.result.trajectory
    palette = margin_palette()
    checked = 0
    for t in range(2, len(traj) - 1):
        if traj[t] in traj[:t] or traj[t - 1] == traj[t] or traj[t + 1] == traj[t]:
            continue
        # The segment into t and the one out of it meet at the centre: both bins alike.
        if margin_bin(route.margins[t]) != margin_bin(route.margins[t + 1]):
            continue
        hit = route.result.verified.first_collision
        if (
            hit is not None
            and max(abs(traj[t][0] - hit.cell[0]), abs(traj[t][1] - hit.cell[1])) <= 1
        ):
            continue  # the collision's cross
        if t % 5 == 0 or abs(traj[t][0] - 13) + abs(traj[t][1] - 7) <= 2:
            continue  # time ticks and the goal star sit there
        got = np.array(pixel(png, image.geometry.centre(traj[t])))
        want = np.array(palette[margin_bin(route.margins[t])])
        assert np.abs(got - want).max() <= 3, (t, got, want)
        checked += 1
    assert checked >= 3


def test_gif_trajectory_in_margin_colours(scene: Scene) -> None:
    route = scene.routes[0]
    traj = route.result.trajectory
    frame, g = draw_frame(scene, route.end_time)
    palette = margin_palette()
    checked = 0
    for t in range(2, len(traj) - 2):
        if traj[t] in traj[:t] or traj[t - 1] == traj[t]:
            continue
        if margin_bin(route.margins[t]) != margin_bin(route.margins[t + 1]):
            continue
        if (
            max(abs(traj[t][0] - 13), abs(traj[t][1] - 7)) <= 2
            or max(abs(traj[t][0]), abs(traj[t][1] - 7)) <= 2
        ):
            continue  # start and goal markers
        if pixel(frame, g.centre(traj[t])) == palette[margin_bin(route.margins[t])]:
            checked += 1
    assert checked >= 3


def test_legend_states_survival_and_min_margin(scene: Scene) -> None:
    res = scene.routes[0].result
    v = res.verified
    assert v.members_safe is not None and v.min_margin is not None
    labels = [h.get_label() for h in _robot_handles(scene, None, False)]  # type: ignore[attr-defined]
    assert survival_label(res, 3) in labels and margin_label(res) in labels
    assert f"survival {v.members_safe}/3 members" in survival_label(res, 3)
    assert f"min margin {v.min_margin}" in margin_label(res)


def test_cli_renders_an_ensemble_of_hazard_rasters(tmp_path: Any) -> None:
    """The two FARSITE flatland runs as a 2-member ensemble, drawn at t = 60."""
    from caplan.cli import main

    out = tmp_path / "farsite.png"
    data = "data/farsite/flatland_centerIgnit_3mph{}deg7hr_atmRAWS_ArrivalTime.asc"
    code = main(
        [
            "render",
            "examples/maps/flatland-crossing.json",
            "--planner",
            "exact_time",
            "--ensemble",
            "--hazard",
            data.format(0),
            "--hazard",
            data.format(180),
            "--hazard-unit",
            "min",
            "--per-step",
            "2",
            "--at",
            "60",
            "-o",
            str(out),
        ]
    )
    assert code == 0
    png = Image.open(out)
    assert png.size[0] == 800
    # Cells occupied in both members carry the full colour; somewhere only one member burns.
    colours = {tuple(c) for c in np.asarray(png.convert("RGB")).reshape(-1, 3)}
    assert hex_rgb(CERTAIN) in colours and probability_palette(2)[0] in colours


# -- fleets, from hand-made lists -----------------------------------------------------------------


def fleet(leave: bool = True) -> Fleet:
    return Fleet(
        ids=("a", "b", "c"),
        trajectories=(
            ((0, 0), (1, 0), (2, 0), (3, 0), (4, 0)),
            ((13, 7), (12, 7), (11, 7), (10, 7), (9, 7), (8, 7), (7, 7), (6, 7)),
            ((6, 2),),
        ),
        arrivals=(4, 7, None),
        exits=((4, 0), (6, 7)),
        leave=leave,
        makespan=None,
    )


def fleet_scene(f: Fleet) -> Scene:
    """A drawn world (walls, no obstacles) with the hand-made fleet in place of the robot."""
    base = build_scene({"grid": {"walls": WALLS}, "start": [0, 7], "goal": [2, 7]})
    return dataclasses.replace(base, fleet=f, start=None, goals=())


def test_fleet_positions_trails_and_tally() -> None:
    f = fleet()
    assert f.position_at(0, 4) == (4, 0) and f.position_at(0, 5) is None  # left at its exit
    assert f.position_at(2, 9) == (6, 2)  # never moved, never left
    assert f.trail(1, 7, TRAIL) == f.trajectories[1][1:8]
    assert f.trail(1, 2, TRAIL) == f.trajectories[1][:3]
    assert f.trail(0, 6, TRAIL) == ()
    assert (f.out_by(3), f.out_by(4), f.out_by(100)) == (0, 1, 2)
    assert f.end_time == 7
    stay = fleet(leave=False)
    assert stay.position_at(0, 50) == (4, 0)
    assert fleet_summary(f, 5) == "agents out 1/3 by t=5, makespan not every agent arrived"
    assert (
        fleet_summary(dataclasses.replace(stay, makespan=7))
        == "agents at their goals 2/3, makespan 7"
    )
    with pytest.raises(ValueError):
        Fleet(ids=("a",), trajectories=(), arrivals=(None,), exits=())


def test_agent_colours_distinct_for_ten_then_cycle() -> None:
    colours = [agent_colour(i) for i in range(25)]
    assert len(set(colours[:10])) == 10 == len(AGENT_COLOURS)
    assert colours[10] == colours[0] and colours[23] == colours[3]
    rgb = [np.array(hex_rgb(c), dtype=float) for c in colours[:10]]
    assert min(np.abs(a - b).sum() for i, a in enumerate(rgb) for b in rgb[i + 1 :]) > 60


def test_gif_frames_draw_each_agent_where_it_is() -> None:
    f = fleet()
    scene = fleet_scene(f)
    for t in (0, 3, 5, 7):
        frame, g = draw_frame(scene, t)
        for i in range(f.size):
            here = f.position_at(i, t)
            if here is None:
                continue
            assert pixel(frame, g.centre(here)) == hex_rgb(agent_colour(i)), (i, t)
    # After its arrival at t = 4 agent a has left: its exit shows the exit star, not a.
    late, g = draw_frame(scene, 6)
    assert pixel(late, g.centre((4, 0))) == hex_rgb(GOAL)
    kept, g = draw_frame(fleet_scene(fleet(leave=False)), 6)
    assert pixel(kept, g.centre((4, 0))) == hex_rgb(agent_colour(0))


def test_gif_trails_fade() -> None:
    f = fleet()
    frame, g = draw_frame(fleet_scene(f), 7)
    full = hex_rgb(agent_colour(1))
    # b's trail from (7, 7) back to (13, 7): latest moves full colour, older ones paler.
    newest = np.array(
        pixel(frame, (int(g.centre((6, 7))[0] + g.sx * 0.5 + 2), g.centre((6, 7))[1]))
    )
    oldest = np.array(pixel(frame, (int(g.centre((11, 7))[0] + g.sx * 0.5), g.centre((11, 7))[1])))
    assert tuple(newest) == full
    assert oldest.sum() > newest.sum()  # blended towards white


def test_png_draws_agents_at_t() -> None:
    f = fleet()
    scene = fleet_scene(f)
    image = draw_figure(scene, at=5)
    png = Image.open(io.BytesIO(image.data))
    for i in (1, 2):
        here = f.position_at(i, 5)
        assert here is not None
        got = np.array(pixel(png, image.geometry.centre(here)))
        assert np.abs(got - np.array(hex_rgb(agent_colour(i)))).max() <= 3, i
    labels = [h.get_label() for h in fleet_handles(f, 5)]  # type: ignore[attr-defined]
    assert "a: out at t=4" in labels and "c: did not arrive" in labels
    assert fleet_summary(f, 5) in labels


def test_a_crowd_gets_one_legend_entry_and_small_dots() -> None:
    rng = np.random.default_rng(3)
    n = 150
    trajectories = tuple(
        ((int(x), int(y)),)
        for x, y in zip(rng.integers(0, 14, n), rng.integers(5, 8, n), strict=True)
    )
    crowd = Fleet(tuple(str(i) for i in range(n)), trajectories, (None,) * n, ((0, 0),))
    handles = fleet_handles(crowd, 0)
    assert len(handles) < MAX_NAMED
    scene = fleet_scene(crowd)
    assert Image.open(io.BytesIO(draw_figure(scene, at=0).data)).size[0] == 800
    assert render_png  # the public entry point draws fleets through the same code


# -- a fleet end to end ---------------------------------------------------------------------------

FLEET: dict[str, Any] = {
    "name": "three agents, two exits",
    "grid": {"walls": WALLS},
    "agents": [
        {"id": "a", "start": [0, 0], "goal": [[13, 7], [0, 7]]},
        {"id": "b", "start": [13, 0], "goal": [[13, 7], [0, 7]]},
        {"id": "c", "start": [6, 6], "goal": [0, 7]},
    ],
    "obstacles": [{"id": "fire", "cells": [[7, 1]], "rate": 0.3, "max_extent": 2}],
    "planner": {"name": "prioritized"},
}


def test_fleet_end_to_end() -> None:
    res = caplan.plan(FLEET)
    assert res.agents is not None and all(a.status == "reached" for a in res.agents)
    scene = build_scene(FLEET)
    assert scene.fleet is not None and scene.fleet.exits == ((13, 7), (0, 7))
    assert scene.fleet.makespan == res.makespan
    gif = render_gif(FLEET)
    image = Image.open(io.BytesIO(gif.data))
    assert gif.frames == scene.end_time + 1 == max(len(a.trajectory) for a in res.agents)
    for t in range(gif.frames):
        image.seek(t)
        for i, agent in enumerate(res.agents):
            if agent.arrival_time is not None and t > agent.arrival_time:
                continue  # left (at_goal: leave)
            cell = agent.trajectory[min(t, len(agent.trajectory) - 1)]
            assert pixel(image, gif.geometry.centre(cell)) == hex_rgb(agent_colour(i)), (
                t,
                agent.id,
            )
    png = render_png(FLEET, at=2)
    assert Image.open(io.BytesIO(png.data)).size[0] == 800
    assert render_png(FLEET).data == render_png(FLEET).data  # deterministic
    assert math.isfinite(res.path_length)

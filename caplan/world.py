"""Compile a validated scenario into a world: arrays, built plugins, checked geometry.

This is where the checks that need several fields at once live (a start inside the grid and
free at t = 0, seeds on the grid, plugins that exist, a heuristic admissible for the planner's
cost), each raising ``ScenarioError`` with the field it is about.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Literal, cast

import numpy as np
import numpy.typing as npt

from caplan.ensemble import (
    MemberFields,
    check_members,
    member_fields,
    member_models,
    varying_obstacles,
)
from caplan.errors import BrokenPluginError, LimitExceeded, ScenarioError
from caplan.field import (
    NEVER,
    ObstacleModel,
    build_field,
    hazard_occupancy,
    obstacle_occupancy,
)
from caplan.grid import walls_array
from caplan.limits import InputLimits
from caplan.plugin import (
    HeuristicPlugin,
    NeighborhoodPlugin,
    ObstacleView,
    StepPolicyPlugin,
    offset_lengths,
    plugin_call,
)
from caplan.registry import BUILTIN_DISTRIBUTION, Registry, default_registry
from caplan.scenario import AddObstacleEvent, Cell, Obstacle, Scenario, rate_fraction
from caplan.search import Moves, kernel_heuristic

__all__ = ["GoalChange", "Moves", "ObstacleArrival", "World", "compile_world"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]
CostKind = Literal["length", "steps"]


@dataclass(frozen=True)
class ObstacleArrival:
    """An obstacle the planner learns of at ``at`` (a surprise)."""

    at: int
    obstacle: ObstacleModel
    occupancy: IntArray  # its T alone, computed once


@dataclass(frozen=True)
class GoalChange:
    at: int
    goal: Cell


@dataclass
class World:
    scenario: Scenario
    walls: BoolGrid
    known_obstacles: list[ObstacleModel]
    known_field: IntArray  # T of what the planner knows at t = 0
    hazard_field: IntArray | None  # T of the hazard rasters alone
    true_field: IntArray  # T of everything, surprises included (T_q of it in an ensemble)
    arrivals: list[ObstacleArrival]
    goal_changes: list[GoalChange]
    moves: Moves
    heuristic: HeuristicPlugin
    heuristic_name: str
    heuristic_scale: float
    cost_kind: CostKind
    step_policy: StepPolicyPlugin | None
    max_time: int
    # Each member's T of everything, surprises included (for verification); K = 1 alone.
    member_fields: MemberFields
    _h_cache: dict[Cell, FloatArray] = field(default_factory=dict, repr=False)

    @property
    def height(self) -> int:
        return int(self.walls.shape[0])

    @property
    def width(self) -> int:
        return int(self.walls.shape[1])

    def search_heuristic(self, goal: Cell) -> Any:
        """What the searches take: a built-in computed inside the kernel, else the array.

        A built-in needs no per-goal array (66 ms on a 2000 x 2000 grid); a third party's
        estimate is evaluated once per goal by ``heuristic_to``.
        """
        in_kernel = kernel_heuristic(self.heuristic, self.heuristic_scale)
        return in_kernel if in_kernel is not None else self.heuristic_to(goal)

    def heuristic_to(self, goal: Cell) -> FloatArray:
        """The heuristic's estimate from every cell to ``goal``, flat, scaled to admissibility."""
        cached = self._h_cache.get(goal)
        if cached is None:
            ys, xs = np.indices(self.walls.shape, dtype=np.float64)
            with plugin_call(self.heuristic, "estimate", field="planner.heuristic"):
                est = self.heuristic.estimate(np.abs(xs - goal[0]), np.abs(ys - goal[1]))
                cached = np.ascontiguousarray(
                    np.asarray(est, dtype=np.float64).reshape(-1) * self.heuristic_scale
                )
            if cached.size != self.walls.size:
                raise BrokenPluginError(
                    f"heuristic {self.heuristic_name!r} returned {cached.size} estimates for "
                    f"{self.walls.size} cells",
                    field="planner.heuristic",
                )
            self._h_cache.clear()
            self._h_cache[goal] = cached
        return cached

    def obstacle_view(self, obstacle: ObstacleModel) -> ObstacleView:
        return ObstacleView(
            id=obstacle.id,
            seed=obstacle.seed,
            rate=obstacle.rate,
            offsets=obstacle.offsets,
            appears_at=obstacle.appears_at,
            max_extent=obstacle.max_extent,
        )


def _inside(cell: Cell, width: int, height: int) -> bool:
    return 0 <= cell[0] < width and 0 <= cell[1] < height


def _check_cell(cell: Cell, walls: BoolGrid, where: str, what: str) -> None:
    height, width = walls.shape
    if not _inside(cell, width, height):
        raise ScenarioError(
            f"{what} [{cell[0]}, {cell[1]}] is outside the {width}x{height} grid "
            f"(x must be 0..{width - 1}, y 0..{height - 1})",
            field=where,
            code="OUTSIDE_GRID",
        )
    if walls[cell[1], cell[0]]:
        code = {"start": "START_OCCUPIED", "goal": "GOAL_OCCUPIED"}.get(what, "INVALID_SCENARIO")
        raise ScenarioError(f"{what} [{cell[0]}, {cell[1]}] is on a wall", field=where, code=code)


def _neighborhood(
    registry: Registry, spec_name: str, params: dict[str, object], where: str
) -> NeighborhoodPlugin:
    plugin = cast(
        NeighborhoodPlugin,
        registry.build("caplan.neighborhoods", spec_name, params, field=where),
    )
    with plugin_call(plugin, "offsets", field=where):
        offsets = np.asarray(plugin.offsets(), dtype=np.int64)
    if offsets.ndim != 2 or offsets.shape[1] != 2 or len(offsets) == 0:
        raise ScenarioError(
            f"neighbourhood {spec_name!r} gave offsets of shape {offsets.shape}, expected (n, 2)",
            field=where,
        )
    if np.any((offsets[:, 0] == 0) & (offsets[:, 1] == 0)):
        raise ScenarioError(f"neighbourhood {spec_name!r} includes [0, 0]", field=where)
    return plugin


def _obstacle(
    registry: Registry,
    obstacle: Obstacle,
    walls: BoolGrid,
    where: str,
    hoods: dict[str, NeighborhoodPlugin],
    appears_at: int | None = None,
) -> ObstacleModel:
    height, width = walls.shape
    for i, cell in enumerate(obstacle.cells):
        if not _inside(cell, width, height):
            raise ScenarioError(
                f"seed cell [{cell[0]}, {cell[1]}] is outside the {width}x{height} grid",
                field=f"{where}.cells[{i}]",
                code="OUTSIDE_GRID",
            )
    spec = obstacle.neighborhood
    # Obstacles mostly share a few neighbourhoods: build and check each distinct one once.
    key = json.dumps([spec.name, spec.params], sort_keys=True, default=str)
    hood = hoods.get(key)
    if hood is None:
        hood = hoods[key] = _neighborhood(registry, spec.name, spec.params, f"{where}.neighborhood")
    assert obstacle.id is not None
    # In an ensemble the model stands for the fastest, earliest member (what a step policy
    # sees); caplan.ensemble.member_models gives each member's own.
    rates = obstacle.rate if isinstance(obstacle.rate, list) else [obstacle.rate]
    times = obstacle.appears_at if isinstance(obstacle.appears_at, list) else [obstacle.appears_at]
    return ObstacleModel(
        id=obstacle.id,
        seed=np.asarray(obstacle.cells, dtype=np.int64).reshape(-1, 2),
        rate=max(rate_fraction(r) for r in rates),
        neighborhood=hood,
        appears_at=min(times) if appears_at is None else appears_at,
        max_extent=obstacle.max_extent,
        through_walls=obstacle.through_walls,
    )


def _check_limits(scenario: Scenario, limits: InputLimits) -> None:
    height, width = scenario.grid.shape
    if height * width > limits.max_cells:
        raise LimitExceeded(
            f"the grid has {width}x{height} = {width * height} cells, more than the limit "
            f"{limits.max_cells}",
            field="grid",
        )
    if len(scenario.obstacles) > limits.max_obstacles:
        raise LimitExceeded(
            f"{len(scenario.obstacles)} obstacles, more than the limit {limits.max_obstacles}",
            field="obstacles",
        )
    if len(scenario.events) > limits.max_events:
        raise LimitExceeded(
            f"{len(scenario.events)} events, more than the limit {limits.max_events}",
            field="events",
        )
    if len(scenario.hazards) > limits.max_hazards:
        raise LimitExceeded(
            f"{len(scenario.hazards)} hazards, more than the limit {limits.max_hazards}",
            field="hazards",
        )
    check_members(scenario, limits)


_SAMPLE = np.indices((17, 17), dtype=np.float64).reshape(2, -1)


def _choose_heuristic(
    registry: Registry, scenario: Scenario, moves: Moves, costs: FloatArray, cost_kind: CostKind
) -> tuple[HeuristicPlugin, str, float]:
    spec = scenario.planner.heuristic
    offsets = moves.offsets
    if spec is not None:
        plugin = cast(
            HeuristicPlugin,
            registry.build("caplan.heuristics", spec.name, spec.params, field="planner.heuristic"),
        )
        with plugin_call(plugin, "admissibility_factor", field="planner.heuristic"):
            factor = float(plugin.admissibility_factor(offsets, costs))
            per_move = np.asarray(
                plugin.estimate(
                    np.abs(offsets[:, 0]).astype(float), np.abs(offsets[:, 1]).astype(float)
                )
            )
        if factor > 1.0 + 1e-9 and not scenario.planner.allow_inadmissible:
            worst = int(np.argmax(per_move / costs))
            raise ScenarioError(
                f"heuristic {spec.name!r} is not admissible for {cost_kind} with this robot: it "
                f"overestimates move [{offsets[worst, 0]}, {offsets[worst, 1]}] by a factor "
                f"{factor:.4g}; choose another or set planner.allow_inadmissible: true",
                field="planner.heuristic",
            )
        return plugin, spec.name, 1.0
    # Default: the tightest built-in once each is scaled down to admissibility.
    best: tuple[float, str, HeuristicPlugin, float] | None = None
    for entry in registry.plugins:
        if (
            entry.entry.group != "caplan.heuristics"
            or entry.cls is None
            or entry.entry.distribution != BUILTIN_DISTRIBUTION
        ):
            continue
        plugin = cast(HeuristicPlugin, entry.cls())
        factor = plugin.admissibility_factor(offsets, costs)
        scale = 1.0 / factor if factor > 1.0 else 1.0
        tight = float(np.sum(plugin.estimate(_SAMPLE[0], _SAMPLE[1]))) * scale
        key = (tight, entry.entry.name)
        if best is None or key[0] > best[0] + 1e-9:
            best = (tight, entry.entry.name, plugin, scale)
    if best is None:
        raise ScenarioError("no built-in heuristic is available", field="planner.heuristic")
    return best[2], best[1], best[3]


def _ensemble_fields(
    scenario: Scenario,
    walls: BoolGrid,
    known: list[ObstacleModel],
    hazards: list[list[IntArray]],
    arrivals: list[ObstacleArrival],
    event_obstacles: list[tuple[str, ObstacleModel]],
) -> tuple[IntArray, MemberFields]:
    """An ensemble's planning field T_q at t = 0 and each member's true field.

    T_q does not commute with adding an obstacle that varies by member, so each surprise's
    ``occupancy`` is set to T_q of everything known once it has arrived (the engine takes the
    minimum with it, which is then exact); arrivals are sorted by time.
    """
    members = scenario.ensemble
    q = scenario.planner.confidence
    per_member = [
        member_models(m, o, members) for m, o in zip(known, scenario.obstacles, strict=True)
    ]
    truth = member_fields(walls, per_member, hazards, members)
    known_field = truth.confidence_field(q)
    specs = {id(m): e.obstacle for e, (_, m) in zip(_added(scenario), event_obstacles, strict=True)}
    for j, arrival in enumerate(arrivals):
        models = member_models(arrival.obstacle, specs[id(arrival.obstacle)], members)
        if len(models) == 1:
            truth = truth.plus(arrival.occupancy)
        else:
            truth = truth.plus(None, *varying_obstacles(walls, [models]))
        arrivals[j] = ObstacleArrival(arrival.at, arrival.obstacle, truth.confidence_field(q))
    return known_field, truth


def _added(scenario: Scenario) -> list[AddObstacleEvent]:
    return [e for e in scenario.events if isinstance(e, AddObstacleEvent)]


def compile_world(
    scenario: Scenario,
    registry: Registry | None = None,
    limits: InputLimits | None = None,
) -> World:
    """Check ``scenario`` against itself and the installed plugins; build its arrays."""
    registry = registry or default_registry()
    limits = limits or InputLimits()
    _check_limits(scenario, limits)
    walls = walls_array(scenario.grid)
    height, width = walls.shape
    _check_cell(scenario.start, walls, "start", "start")
    _check_cell(scenario.goal, walls, "goal", "goal")
    max_time = scenario.limits.max_time
    if max_time > limits.max_time:
        raise LimitExceeded(
            f"max_time {max_time} is more than the limit {limits.max_time}", field="limits.max_time"
        )

    hoods: dict[str, NeighborhoodPlugin] = {}
    known = [
        _obstacle(registry, ob, walls, f"obstacles[{i}]", hoods)
        for i, ob in enumerate(scenario.obstacles)
    ]
    hazards: list[IntArray] = []
    hazard_members: list[list[IntArray]] = []  # one per member, or one shared by all
    for i, hz in enumerate(scenario.hazards):
        where = f"hazards[{i}].arrival" if hz.members is None else f"hazards[{i}].members"
        steps = []
        for what, rows_of in hz.rasters_named():
            rows, cols = len(rows_of), len(rows_of[0])
            if (rows, cols) != (height, width):
                raise ScenarioError(
                    f"{what} raster is {cols}x{rows} but the grid is {width}x{height}; "
                    "caplan does not resample",
                    field=where,
                )
            raw = np.array(rows_of, dtype=np.float64)  # None becomes NaN: never reached
            steps.append(hazard_occupancy(raw, hz.per_step))
        hazard_members.append(steps)
        hazards.append(np.minimum.reduce(steps))

    arrivals: list[ObstacleArrival] = []
    goal_changes: list[GoalChange] = []
    event_obstacles: list[tuple[str, ObstacleModel]] = []
    for i, event in enumerate(scenario.events):
        where = f"events[{i}]"
        if event.at > max_time:
            raise ScenarioError(
                f"event at t={event.at} is after limits.max_time={max_time}", field=f"{where}.at"
            )
        if isinstance(event, AddObstacleEvent):
            given = event.obstacle.appears_at
            if given not in (0, event.at):
                raise ScenarioError(
                    f"an added obstacle appears when its event happens (at={event.at}); "
                    f"got appears_at={given}",
                    field=f"{where}.obstacle.appears_at",
                )
            model = _obstacle(registry, event.obstacle, walls, f"{where}.obstacle", hoods, event.at)
            arrivals.append(ObstacleArrival(event.at, model, obstacle_occupancy(model, walls)))
            event_obstacles.append((f"{where}.obstacle", model))
        else:
            _check_cell(event.goal, walls, f"{where}.goal", "goal")
            goal_changes.append(GoalChange(event.at, event.goal))
    seen: dict[str, str] = {}
    named = [(f"obstacles[{i}]", m) for i, m in enumerate(known)] + event_obstacles
    for where, model in named:
        if model.id in seen:
            raise ScenarioError(
                f"obstacle id {model.id!r} is used twice (also by {seen[model.id]})",
                field=f"{where}.id",
            )
        seen[model.id] = where
    arrivals.sort(key=lambda a: a.at)
    goal_changes.sort(key=lambda g: g.at)

    members = scenario.ensemble
    if members > 1:
        known_field, member_true = _ensemble_fields(
            scenario, walls, known, hazard_members, arrivals, event_obstacles
        )
    else:
        known_field = build_field(walls, known, hazards)
        member_true = MemberFields(walls.shape, 1, known_field.reshape(-1))
    hazard_field = None
    if hazards:
        hazard_field = np.full(walls.shape, NEVER, dtype=np.int64)
        for hz_field in hazards:
            np.minimum(hazard_field, hz_field, out=hazard_field)
    true_field = known_field
    if members > 1:
        true_field = arrivals[-1].occupancy if arrivals else known_field
    elif arrivals:
        true_field = known_field.copy()
        for arrival in arrivals:
            np.minimum(true_field, arrival.occupancy, out=true_field)
        member_true = MemberFields(walls.shape, 1, true_field.reshape(-1))
    sx, sy = scenario.start
    if known_field[sy, sx] <= 0:
        raise ScenarioError(
            f"start [{sx}, {sy}] is occupied at t=0 (inside an obstacle's seed or a hazard)",
            field="start",
            code="START_OCCUPIED",
        )
    gx, gy = scenario.goal
    if known_field[gy, gx] <= 0:
        raise ScenarioError(
            f"goal [{gx}, {gy}] is occupied at t=0 (inside an obstacle's seed or a hazard)",
            field="goal",
            code="GOAL_OCCUPIED",
        )

    spec = scenario.robot.neighborhood
    robot_hood = _neighborhood(registry, spec.name, spec.params, "robot.neighborhood")
    offsets = np.asarray(robot_hood.offsets(), dtype=np.int64)
    length = offset_lengths(offsets)
    unit_diagonal = (np.abs(offsets[:, 0]) == 1) & (np.abs(offsets[:, 1]) == 1)
    moves = Moves(
        dx=np.ascontiguousarray(offsets[:, 0]),
        dy=np.ascontiguousarray(offsets[:, 1]),
        length=length,
        check_corners=unit_diagonal & (not scenario.robot.corner_cutting),
    )
    planner = scenario.planner
    cost_kind: CostKind = "steps" if planner.name == "exact_time" else "length"
    costs = np.ones(len(offsets)) if cost_kind == "steps" else length
    heuristic, heuristic_name, scale = _choose_heuristic(
        registry, scenario, moves, costs, cost_kind
    )
    policy = None
    if planner.name == "adaptive":
        sp = planner.step_policy
        policy = cast(
            StepPolicyPlugin,
            registry.build("caplan.step_policies", sp.name, sp.params, field="planner.step_policy"),
        )
    return World(
        scenario=scenario,
        walls=walls,
        known_obstacles=known,
        known_field=known_field,
        hazard_field=hazard_field,
        true_field=true_field,
        arrivals=arrivals,
        goal_changes=goal_changes,
        moves=moves,
        heuristic=heuristic,
        heuristic_name=heuristic_name,
        heuristic_scale=scale,
        cost_kind=cost_kind,
        step_policy=policy,
        max_time=max_time,
        member_fields=member_true,
    )

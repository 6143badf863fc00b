"""Compile a validated scenario into a World: plain arrays and built plugins, checked once.

``compile_world`` is a pipeline of small steps, each with one job: limits, walls and the two
endpoints, the fields (obstacles, hazard rasters, events), the cells free at t = 0, the robot's
moves, the planner, its heuristic. ``compile_fields`` is the part that needs no robot and no
planner: ``caplan.predict`` uses it alone. The checks that need several fields at once live here,
each raising ``ScenarioError`` with the field it is about.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, TypeVar, cast

import numpy as np
import numpy.typing as npt

from caplan.ensemble import (
    MemberFields,
    check_members,
    member_fields,
    member_models,
    varying_obstacles,
)
from caplan.errors import LimitExceeded, PluginError, ScenarioError
from caplan.field import (
    NEVER,
    ObstacleModel,
    build_field,
    hazard_occupancy,
    obstacle_occupancy,
)
from caplan.grid import walls_array
from caplan.limits import InputLimits
from caplan.margin import shift_field
from caplan.plugin import (
    CostKind,
    FleetOrder,
    HeuristicPlugin,
    NeighborhoodPlugin,
    ObstacleView,
    PlannerPlugin,
    PlannerSetup,
    StepPolicyPlugin,
    check_planner_kind,
    plugin_call,
)
from caplan.registry import BUILTIN_DISTRIBUTION, Registry, default_registry
from caplan.scenario import (
    AddObstacleEvent,
    Cell,
    Event,
    Hazard,
    Obstacle,
    PlannerSpec,
    PluginSpec,
    Robot,
    Scenario,
    check_own_goals,
    rate_fraction,
)
from caplan.search import KernelHeuristic, Moves

if TYPE_CHECKING:  # the fleet planners' package would load its kernels on import
    from caplan.multi.problem import AtGoal

__all__ = [
    "Fields",
    "Fleet",
    "GoalChange",
    "ObstacleArrival",
    "World",
    "build_neighborhood",
    "build_planner",
    "check_cell",
    "check_free_at_start",
    "check_limits",
    "check_max_time",
    "check_unique_ids",
    "choose_heuristic",
    "compile_events",
    "compile_fields",
    "compile_fleet",
    "compile_hazards",
    "compile_moves",
    "compile_obstacle",
    "compile_world",
    "endpoints",
    "learn_arrivals",
    "neighborhood_offsets",
]

_K = TypeVar("_K")
_V = TypeVar("_V")

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class ObstacleArrival:
    """An obstacle the planner learns of at ``at`` (a surprise)."""

    at: int
    obstacle: ObstacleModel
    occupancy: IntArray  # its T alone, computed once
    event_index: int = 0  # its event's place in the scenario's list

    @property
    def where(self) -> str:
        return f"events[{self.event_index}].obstacle"


@dataclass(frozen=True)
class GoalChange:
    at: int
    goal: Cell


@dataclass(frozen=True)
class Fields:
    """Everything that occupies cells over time: what is known at t = 0, and the truth.

    The planner's field is the planning field of SPEC sections 9 and 10: T_q of the known
    obstacles (T itself for one member), shifted m = ``robot.margin`` steps earlier. So every
    planner keeps the margin and the confidence by planning on it as it is, and each
    surprise's ``occupancy`` is what the planner's field becomes with it (the engine takes
    the minimum). ``true_field`` (T_q of everything, unshifted) is what the robot moves
    through; ``members`` is each member's truth, which the verdict checks.
    """

    walls: BoolGrid
    known_obstacles: tuple[ObstacleModel, ...]
    known_field: IntArray  # the planning field at t = 0: T_q - m of what is known
    hazard_field: IntArray | None  # T of the hazard rasters alone (earliest member)
    true_field: IntArray  # T_q of everything, surprises included (the robot's world)
    arrivals: tuple[ObstacleArrival, ...]  # surprises, by time
    goal_changes: tuple[GoalChange, ...]  # by time
    members: MemberFields  # each member's T of everything, surprises included
    margin: int = 0  # robot.margin: known_field is T_q - margin


@dataclass(frozen=True)
class Fleet:
    """The agents of a scenario (SPEC section 11), checked: ids, starts, goals, rules."""

    ids: tuple[str, ...]
    starts: tuple[Cell, ...]
    goals: tuple[tuple[Cell, ...], ...]  # each agent's goals (any one will do)
    at_goal: AtGoal
    order: FleetOrder
    max_expansions: int | None

    def __len__(self) -> int:
        return len(self.ids)


@dataclass
class World:
    """A scenario compiled: what the engine runs and what it verifies against.

    With agents, ``fleet`` holds them and ``start``/``goal`` are the first agent's start and
    first goal (what a single-robot reader of the world, such as a picture, may show).
    """

    fields: Fields
    start: Cell
    goal: Cell
    moves: Moves
    corner_cutting: bool
    planner: PlannerPlugin
    planner_name: str
    heuristic: HeuristicPlugin
    heuristic_name: str
    heuristic_scale: float  # the factor that makes the heuristic admissible for the cost
    max_time: int
    fleet: Fleet | None = None
    _h_cache: dict[Cell, FloatArray] = field(default_factory=dict, repr=False)
    # The heuristic's kernel form, asked once per plan (a declaration, not a per-goal answer).
    _in_kernel: list[KernelHeuristic | None] = field(default_factory=list, repr=False)

    # The fields' arrays under their usual names (every caller reads them).
    @property
    def walls(self) -> BoolGrid:
        return self.fields.walls

    @property
    def known_field(self) -> IntArray:
        return self.fields.known_field

    @property
    def true_field(self) -> IntArray:
        return self.fields.true_field

    @property
    def hazard_field(self) -> IntArray | None:
        return self.fields.hazard_field

    @property
    def member_fields(self) -> MemberFields:
        return self.fields.members

    @property
    def margin(self) -> int:
        return self.fields.margin

    @property
    def known_obstacles(self) -> tuple[ObstacleModel, ...]:
        return self.fields.known_obstacles

    @property
    def arrivals(self) -> tuple[ObstacleArrival, ...]:
        return self.fields.arrivals

    @property
    def goal_changes(self) -> tuple[GoalChange, ...]:
        return self.fields.goal_changes

    @property
    def height(self) -> int:
        return int(self.walls.shape[0])

    @property
    def width(self) -> int:
        return int(self.walls.shape[1])

    def search_heuristic(self, goal: Cell) -> FloatArray | KernelHeuristic:
        """What the searches take: a norm the kernels compute (declared by the plugin's
        ``kernel_form``), else the plugin's estimate as an array over the grid."""
        if not self._in_kernel:
            self._in_kernel.append(self._kernel_heuristic())
        in_kernel = self._in_kernel[0]
        return in_kernel if in_kernel is not None else self.heuristic_to(goal)

    def _kernel_heuristic(self) -> KernelHeuristic | None:
        with plugin_call(self.heuristic, "kernel_form", field="planner.heuristic"):
            form = self.heuristic.kernel_form()
        if form is None:
            return None
        return KernelHeuristic.named(form.norm, form.weight * self.heuristic_scale)

    def heuristic_to(self, goal: Cell) -> FloatArray:
        """The heuristic's estimate from every cell to ``goal``, flat, scaled to admissibility.

        Checked where it is used: a plugin's NaN, infinite or negative estimate, or one of the
        wrong size, is a ``PluginError`` naming it, never a search on garbage.
        """
        cached = self._h_cache.get(goal)
        if cached is None:
            ys, xs = np.indices(self.walls.shape, dtype=np.float64)
            with plugin_call(self.heuristic, "estimate", field="planner.heuristic"):
                est = self.heuristic.estimate(np.abs(xs - goal[0]), np.abs(ys - goal[1]))
                values = np.asarray(est, dtype=np.float64)
            cached = np.ascontiguousarray(values.reshape(-1) * self.heuristic_scale)
            _check_estimates(self.heuristic_name, values, self.walls.shape)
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


def _check_estimates(name: str, values: FloatArray, shape: tuple[int, ...]) -> None:
    where = "planner.heuristic"
    if values.shape != shape:
        raise PluginError(
            f"heuristic {name!r} returned estimates of shape {values.shape} for a grid of "
            f"shape {shape}; expected one estimate per cell",
            field=where,
        )
    bad = ~np.isfinite(values) | (values < 0)
    if bad.any():
        y, x = (int(v) for v in np.argwhere(bad)[0])
        raise PluginError(
            f"heuristic {name!r} estimated {values[y, x]!r} at [{x}, {y}] "
            f"({int(bad.sum())} bad cells); expected finite estimates >= 0",
            field=where,
        )


# -- the steps ------------------------------------------------------------------------------


def compile_world(
    scenario: Scenario,
    registry: Registry | None = None,
    limits: InputLimits | None = None,
) -> World:
    """Check ``scenario`` against itself and the installed plugins; build its arrays."""
    registry = registry or default_registry()
    fields = compile_fields(scenario, registry, limits)
    fleet = compile_fleet(scenario)
    moves = compile_moves(scenario.robot, registry)
    planner = build_planner(scenario.planner, registry, moves, scenario.limits.max_time)
    check_planner_kind(planner, scenario.planner.name, agents=scenario.agents is not None)
    heuristic, heuristic_name, scale = choose_heuristic(
        scenario.planner, registry, moves, planner.cost
    )
    start, goal = (
        (scenario.robot_start, scenario.robot_goal)
        if fleet is None
        else (fleet.starts[0], fleet.goals[0][0])
    )
    return World(
        fields=fields,
        start=start,
        goal=goal,
        fleet=fleet,
        moves=moves,
        corner_cutting=scenario.robot.corner_cutting,
        planner=planner,
        planner_name=scenario.planner.name,
        heuristic=heuristic,
        heuristic_name=heuristic_name,
        heuristic_scale=scale,
        max_time=scenario.limits.max_time,
    )


def compile_fields(
    scenario: Scenario,
    registry: Registry | None = None,
    limits: InputLimits | None = None,
) -> Fields:
    """The walls and every occupancy-time field, start and goal checked on them: no robot, no
    planner (``caplan.predict`` needs nothing more)."""
    limits = limits or InputLimits()
    check_limits(scenario, limits)
    walls = walls_array(scenario.grid)
    for cell, where, what in endpoints(scenario):
        check_cell(cell, walls, where, what)
    check_max_time(scenario, limits)
    fields = _compile_fields(scenario, walls, registry or default_registry())
    check_free_at_start(scenario, fields)
    return fields


def compile_fleet(scenario: Scenario) -> Fleet | None:
    """The scenario's agents as a ``Fleet`` (None for one robot); their cells are checked
    against the grid and the field by ``compile_fields``, the rules between agents here."""
    if scenario.agents is None:
        return None
    agents = scenario.agents
    _check_distinct_starts(scenario)
    if scenario.multi.at_goal == "stay":
        check_own_goals([agent.goals for agent in scenario.agents or []])
    for i, event in enumerate(scenario.events):
        if not isinstance(event, AddObstacleEvent):
            raise ScenarioError(
                "move_goal events are for one robot; with agents give each agent its goals "
                "(or several exits) instead",
                field=f"events[{i}]",
            )
    return Fleet(
        ids=tuple(str(a.id) for a in agents),
        starts=tuple(a.start for a in agents),
        goals=tuple(tuple(a.goals) for a in agents),
        at_goal=scenario.multi.at_goal,
        order=scenario.multi.order,
        max_expansions=scenario.limits.max_expansions,
    )


def _check_distinct_starts(scenario: Scenario) -> None:
    seen: dict[Cell, int] = {}
    for i, agent in enumerate(scenario.agents or []):
        if agent.start in seen:
            raise ScenarioError(
                f"start {list(agent.start)} is also agents[{seen[agent.start]}]'s start; "
                "agents start on distinct cells",
                field=f"agents[{i}].start",
            )
        seen[agent.start] = i


def _compile_fields(scenario: Scenario, walls: BoolGrid, registry: Registry) -> Fields:
    hoods = _Neighborhoods(registry)
    known = tuple(
        compile_obstacle(ob, walls, f"obstacles[{i}]", hoods)
        for i, ob in enumerate(scenario.obstacles)
    )
    hazards = compile_hazards(scenario.hazards, walls.shape)
    arrivals, goal_changes = compile_events(scenario.events, walls, hoods, scenario.limits.max_time)
    check_unique_ids(known, arrivals)
    if scenario.ensemble > 1:
        known_field, members, arrivals = _ensemble_fields(scenario, walls, known, hazards, arrivals)
        true_field = arrivals[-1].occupancy if arrivals else known_field
    else:
        known_field = build_field(walls, known, [h[0] for h in hazards])
        true_field = _with_arrivals(known_field, arrivals)
        members = MemberFields(walls.shape, 1, true_field.reshape(-1))
    margin = scenario.robot.margin
    return Fields(
        walls=walls,
        known_obstacles=known,
        known_field=shift_field(known_field, margin),
        hazard_field=_min_of([np.minimum.reduce(h) for h in hazards], walls.shape),
        true_field=true_field,
        arrivals=_shifted(arrivals, margin),
        goal_changes=goal_changes,
        members=members,
        margin=margin,
    )


def _ensemble_fields(
    scenario: Scenario,
    walls: BoolGrid,
    known: tuple[ObstacleModel, ...],
    hazards: list[list[IntArray]],
    arrivals: tuple[ObstacleArrival, ...],
) -> tuple[IntArray, MemberFields, tuple[ObstacleArrival, ...]]:
    """An ensemble's T_q at t = 0, each member's truth, and the surprises as T_q so far.

    T_q does not commute with adding an obstacle that varies by member, so each surprise's
    ``occupancy`` becomes T_q of everything known once it has arrived (arrivals are sorted by
    time; the engine's minimum with it is then exact).
    """
    k, q = scenario.ensemble, scenario.planner.confidence
    per_member = [member_models(m, o, k) for m, o in zip(known, scenario.obstacles, strict=True)]
    truth = member_fields(walls, per_member, hazards, k)
    known_field = truth.confidence_field(q)
    out = []
    for arrival in arrivals:
        spec = scenario.events[arrival.event_index]
        assert isinstance(spec, AddObstacleEvent)
        models = member_models(arrival.obstacle, spec.obstacle, k)
        if len(models) == 1:
            truth = truth.plus(arrival.occupancy)
        else:
            truth = truth.plus(None, *varying_obstacles(walls, [models]))
        out.append(replace(arrival, occupancy=truth.confidence_field(q)))
    return known_field, truth, tuple(out)


def _shifted(arrivals: tuple[ObstacleArrival, ...], margin: int) -> tuple[ObstacleArrival, ...]:
    """Each surprise as the planner's field sees it: m steps earlier."""
    if margin == 0:
        return arrivals
    return tuple(replace(a, occupancy=shift_field(a.occupancy, margin)) for a in arrivals)


def check_limits(scenario: Scenario, limits: InputLimits) -> None:
    height, width = scenario.grid.shape
    if height * width > limits.max_cells:
        raise LimitExceeded(
            f"the grid has {width}x{height} = {width * height} cells, more than the limit "
            f"{limits.max_cells}",
            field="grid",
        )
    for what, count, limit in (
        ("obstacles", len(scenario.obstacles), limits.max_obstacles),
        ("events", len(scenario.events), limits.max_events),
        ("hazards", len(scenario.hazards), limits.max_hazards),
    ):
        if count > limit:
            raise LimitExceeded(f"{count} {what}, more than the limit {limit}", field=what)
    check_members(scenario, limits)
    agents = len(scenario.agents or [])
    if agents > limits.max_agents:
        raise LimitExceeded(
            f"{agents} agents, more than the limit {limits.max_agents}", field="agents"
        )


def check_max_time(scenario: Scenario, limits: InputLimits) -> None:
    if scenario.limits.max_time > limits.max_time:
        raise LimitExceeded(
            f"max_time {scenario.limits.max_time} is more than the limit {limits.max_time}",
            field="limits.max_time",
        )


def _inside(cell: Cell, walls: BoolGrid) -> bool:
    height, width = walls.shape
    return bool(0 <= cell[0] < width and 0 <= cell[1] < height)


def check_cell(cell: Cell, walls: BoolGrid, where: str, what: str) -> None:
    """``cell`` is on the grid and not on a wall (``what`` names it in the message)."""
    height, width = walls.shape
    if not _inside(cell, walls):
        raise ScenarioError(
            f"{what} [{cell[0]}, {cell[1]}] is outside the {width}x{height} grid "
            f"(x must be 0..{width - 1}, y 0..{height - 1})",
            field=where,
            code="OUTSIDE_GRID",
        )
    if walls[cell[1], cell[0]]:
        code = {"start": "START_OCCUPIED", "goal": "GOAL_OCCUPIED"}.get(what, "INVALID_SCENARIO")
        raise ScenarioError(f"{what} [{cell[0]}, {cell[1]}] is on a wall", field=where, code=code)


def check_free_at_start(scenario: Scenario, fields: Fields) -> None:
    """Start and goal are free at t = 0 in the known world; the start also within the margin
    (SPEC section 9: T(start) > m, on the planning field)."""
    m = fields.margin
    for cell, where, what in endpoints(scenario):
        code = "START_OCCUPIED" if what == "start" else "GOAL_OCCUPIED"
        planning = int(fields.known_field[cell[1], cell[0]])  # T_q - m
        unshifted = planning + m if planning < NEVER else planning
        if (unshifted if what == "goal" else planning) > 0:
            continue
        if what == "start" and m > 0 and unshifted > 0:
            raise ScenarioError(
                f"{where} [{cell[0]}, {cell[1]}] is occupied at t={unshifted}, within the "
                f"robot's margin of {m} steps (robot.margin); a start needs T(start) > {m}",
                field="robot.margin" if where == "start" else where,
                code=code,
            )
        raise ScenarioError(
            f"{what} [{cell[0]}, {cell[1]}] is occupied at t=0 (inside an obstacle's seed "
            "or a hazard)",
            field=where,
            code=code,
        )


def endpoints(scenario: Scenario) -> list[tuple[Cell, str, str]]:
    """Every start and goal with the field naming it and what it is (start or goal): the
    robot's two, or each agent's start and goals (``agents[3].start``, ``agents[1].goal[0]``)."""
    if scenario.agents is None:
        return [(scenario.robot_start, "start", "start"), (scenario.robot_goal, "goal", "goal")]
    out: list[tuple[Cell, str, str]] = []
    for i, agent in enumerate(scenario.agents):
        out.append((agent.start, f"agents[{i}].start", "start"))
        out.extend((g, agent.goal_field(i, j), "goal") for j, g in enumerate(agent.goals))
    return out


class _Neighborhoods:
    """Neighbourhood plugins built once per distinct spec (obstacles share a few), with their
    offsets asked for and checked once: the compiled obstacles carry those offsets."""

    def __init__(self, registry: Registry) -> None:
        self.registry = registry
        self._built: dict[str, tuple[NeighborhoodPlugin, IntArray]] = {}

    def get(self, spec: PluginSpec, where: str) -> tuple[NeighborhoodPlugin, IntArray]:
        # Most obstacles name a neighbourhood without parameters: no JSON per obstacle then.
        key = (
            spec.name
            if not spec.params
            else json.dumps([spec.name, spec.params], sort_keys=True, default=str)
        )
        built = self._built.get(key)
        if built is None:
            hood = build_neighborhood(self.registry, spec, where)
            built = self._built[key] = (hood, neighborhood_offsets(hood, where))
        return built


def build_neighborhood(registry: Registry, spec: PluginSpec, where: str) -> NeighborhoodPlugin:
    """The neighbourhood plugin of ``spec`` (its offsets are checked where they are used)."""
    return cast(
        NeighborhoodPlugin,
        registry.build("caplan.neighborhoods", spec.name, spec.params, field=where),
    )


# Checked offsets of neighbourhoods that declare ``pure_offsets``, by (class, parameters):
# every request names the same few, and np.unique is the dearest part of compiling a small one.
_CHECKED_OFFSETS: dict[tuple[type, str], IntArray] = {}
_CACHE_SIZE = 256


def _remember(cache: dict[_K, _V], key: _K, value: _V) -> _V:
    """Put ``value`` in a bounded cache (emptied when full: the keys in use come back)."""
    if len(cache) >= _CACHE_SIZE:
        cache.clear()
    cache[key] = value
    return value


def neighborhood_offsets(plugin: NeighborhoodPlugin, where: str) -> IntArray:
    """``plugin.offsets()`` checked where it is used: (n, 2) integers, no [0, 0], no repeats.

    For a plugin with ``pure_offsets`` the check runs once per parameters; each caller still
    gets an array of its own (a copy), as if the plugin had been asked.
    """
    if not getattr(plugin, "pure_offsets", False):
        return _checked_offsets(plugin, where)
    key = (type(plugin), repr(plugin.params))
    cached = _CHECKED_OFFSETS.get(key)
    if cached is None:
        cached = _remember(_CHECKED_OFFSETS, key, _checked_offsets(plugin, where))
    return cached.copy()


def _checked_offsets(plugin: NeighborhoodPlugin, where: str) -> IntArray:
    with plugin_call(plugin, "offsets", field=where):
        raw = np.asarray(plugin.offsets())
    name = plugin.name
    if raw.ndim != 2 or raw.shape[1:] != (2,) or len(raw) == 0:
        raise PluginError(
            f"neighbourhood {name!r} gave offsets of shape {raw.shape}, expected (n, 2), n >= 1",
            field=where,
        )
    if not np.issubdtype(raw.dtype, np.integer):
        raise PluginError(
            f"neighbourhood {name!r} gave offsets of type {raw.dtype}, expected integers",
            field=where,
        )
    offsets = raw.astype(np.int64)
    if np.any((offsets[:, 0] == 0) & (offsets[:, 1] == 0)):
        raise PluginError(f"neighbourhood {name!r} includes [0, 0]", field=where)
    # A set of pairs, not np.unique(axis=0): that imports numpy.ma on its first call (~15 ms of
    # a command's start).
    if len(set(zip(offsets[:, 0].tolist(), offsets[:, 1].tolist(), strict=True))) != len(offsets):
        raise PluginError(f"neighbourhood {name!r} repeats an offset", field=where)
    return offsets


def _seed_on_grid(cells: list[Cell], walls: BoolGrid, where: str) -> IntArray:
    """The seed cells as an (n, 2) array, each checked to be on the grid (all at once: a seed
    may have thousands of cells); the first one outside is the error."""
    height, width = walls.shape
    try:
        seed = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    except OverflowError:  # beyond int64: surely outside; a loop names the first such cell
        first = next(i for i, cell in enumerate(cells) if not _inside(cell, walls))
    else:
        xs, ys = seed[:, 0], seed[:, 1]
        outside = np.flatnonzero((xs < 0) | (xs >= width) | (ys < 0) | (ys >= height))
        if not len(outside):
            return seed
        first = int(outside[0])
    cell = cells[first]
    raise ScenarioError(
        f"seed cell [{cell[0]}, {cell[1]}] is outside the {width}x{height} grid",
        field=f"{where}.cells[{first}]",
        code="OUTSIDE_GRID",
    )


def compile_obstacle(
    obstacle: Obstacle,
    walls: BoolGrid,
    where: str,
    hoods: _Neighborhoods,
    appears_at: int | None = None,
) -> ObstacleModel:
    seed = _seed_on_grid(obstacle.cells, walls, where)
    assert obstacle.id is not None  # Scenario fills every id
    hood, offsets = hoods.get(obstacle.neighborhood, f"{where}.neighborhood")
    # In an ensemble the model stands for its fastest, earliest member (what a step policy
    # sees); caplan.ensemble.member_models gives each member's own.
    rates = obstacle.rate if isinstance(obstacle.rate, list) else [obstacle.rate]
    times = obstacle.appears_at if isinstance(obstacle.appears_at, list) else [obstacle.appears_at]
    return ObstacleModel(
        id=obstacle.id,
        seed=seed,
        rate=max(rate_fraction(r) for r in rates),
        neighborhood=hood,
        appears_at=min(times) if appears_at is None else appears_at,
        max_extent=obstacle.max_extent,
        through_walls=obstacle.through_walls,
        checked_offsets=offsets,
    )


def compile_hazards(hazards: list[Hazard], shape: tuple[int, int]) -> list[list[IntArray]]:
    """Each hazard's occupancy times: one raster, or one per member (``members``). Each must
    cover the grid exactly."""
    height, width = shape
    out: list[list[IntArray]] = []
    for i, hz in enumerate(hazards):
        where = f"hazards[{i}].arrival" if hz.members is None else f"hazards[{i}].members"
        steps = []
        for what, raster in hz.rasters_named():
            rows, cols = len(raster), len(raster[0])
            if (rows, cols) != (height, width):
                raise ScenarioError(
                    f"{what} raster is {cols}x{rows} but the grid is {width}x{height}; "
                    "caplan does not resample",
                    field=where,
                )
            raw = np.array(raster, dtype=np.float64)  # None becomes NaN: never reached
            steps.append(hazard_occupancy(raw, hz.per_step))
        out.append(steps)
    return out


def compile_events(
    events: list[Event], walls: BoolGrid, hoods: _Neighborhoods, max_time: int
) -> tuple[tuple[ObstacleArrival, ...], tuple[GoalChange, ...]]:
    """The surprises and goal moves, each checked, in time order."""
    arrivals: list[ObstacleArrival] = []
    goal_changes: list[GoalChange] = []
    for i, event in enumerate(events):
        where = f"events[{i}]"
        if event.at > max_time:
            raise ScenarioError(
                f"event at t={event.at} is after limits.max_time={max_time}", field=f"{where}.at"
            )
        if isinstance(event, AddObstacleEvent):
            arrivals.append(_arrival(event, walls, hoods, i))
        else:
            check_cell(event.goal, walls, f"{where}.goal", "goal")
            goal_changes.append(GoalChange(event.at, event.goal))
    arrivals.sort(key=lambda a: a.at)
    goal_changes.sort(key=lambda g: g.at)
    return tuple(arrivals), tuple(goal_changes)


def _arrival(
    event: AddObstacleEvent, walls: BoolGrid, hoods: _Neighborhoods, index: int
) -> ObstacleArrival:
    where = f"events[{index}]"
    given = event.obstacle.appears_at
    if given not in (0, event.at):
        raise ScenarioError(
            f"an added obstacle appears when its event happens (at={event.at}); "
            f"got appears_at={given}",
            field=f"{where}.obstacle.appears_at",
        )
    model = compile_obstacle(event.obstacle, walls, f"{where}.obstacle", hoods, event.at)
    return ObstacleArrival(event.at, model, obstacle_occupancy(model, walls), index)


def check_unique_ids(
    known: tuple[ObstacleModel, ...], arrivals: tuple[ObstacleArrival, ...]
) -> None:
    """Obstacle ids are unique over the scenario's obstacles and its surprises."""
    named = [(f"obstacles[{i}]", m) for i, m in enumerate(known)]
    named += [(a.where, a.obstacle) for a in sorted(arrivals, key=lambda a: a.event_index)]
    seen: dict[str, str] = {}
    for where, model in named:
        if model.id in seen:
            raise ScenarioError(
                f"obstacle id {model.id!r} is used twice (also by {seen[model.id]})",
                field=f"{where}.id",
            )
        seen[model.id] = where


def _min_of(fields: list[IntArray], shape: tuple[int, int]) -> IntArray | None:
    if not fields:
        return None
    out = np.full(shape, NEVER, dtype=np.int64)
    for one in fields:
        np.minimum(out, one, out=out)
    return out


def _with_arrivals(known: IntArray, arrivals: tuple[ObstacleArrival, ...]) -> IntArray:
    if not arrivals:
        return known
    out = known.copy()
    for arrival in arrivals:
        np.minimum(out, arrival.occupancy, out=out)
    return out


def compile_moves(robot: Robot, registry: Registry) -> Moves:
    hood = build_neighborhood(registry, robot.neighborhood, "robot.neighborhood")
    offsets = neighborhood_offsets(hood, "robot.neighborhood")
    return Moves.from_offsets(offsets, corner_cutting=robot.corner_cutting)


def build_planner(
    spec: PlannerSpec, registry: Registry, moves: Moves, max_time: int
) -> PlannerPlugin:
    """The planner plugin ``spec.name``, set up for this plan."""
    planner = cast(
        PlannerPlugin, registry.build("caplan.planners", spec.name, spec.params, field="planner")
    )

    def step_policy() -> StepPolicyPlugin:
        sp = spec.step_policy
        return cast(
            StepPolicyPlugin,
            registry.build("caplan.step_policies", sp.name, sp.params, field="planner.step_policy"),
        )

    with plugin_call(planner, "setup", field="planner"):
        planner.setup(PlannerSetup(step_policy=step_policy, moves=moves, max_time=max_time))
    return planner


_SAMPLE = np.indices((17, 17), dtype=np.float64).reshape(2, -1)


def choose_heuristic(
    spec: PlannerSpec, registry: Registry, moves: Moves, cost: CostKind
) -> tuple[HeuristicPlugin, str, float]:
    """The heuristic the scenario names (refused if not admissible for ``cost``), else the
    tightest built-in once each is scaled down to admissibility."""
    costs = np.ones(len(moves.dx)) if cost == "steps" else moves.length
    if spec.heuristic is not None:
        plugin = cast(
            HeuristicPlugin,
            registry.build(
                "caplan.heuristics", spec.heuristic.name, spec.heuristic.params,
                field="planner.heuristic",
            ),
        )  # fmt: skip
        _check_admissible(plugin, spec, moves, costs, cost)
        return plugin, spec.heuristic.name, 1.0
    return _tightest_builtin(registry, moves, costs)


def _check_admissible(
    plugin: HeuristicPlugin, spec: PlannerSpec, moves: Moves, costs: FloatArray, cost: CostKind
) -> None:
    offsets = moves.offsets
    with plugin_call(plugin, "admissibility_factor", field="planner.heuristic"):
        factor = float(plugin.admissibility_factor(offsets, costs))
        per_move = np.asarray(
            plugin.estimate(
                np.abs(offsets[:, 0]).astype(float), np.abs(offsets[:, 1]).astype(float)
            )
        )
    if factor > 1.0 + 1e-9 and not spec.allow_inadmissible:
        assert spec.heuristic is not None
        worst = int(np.argmax(per_move / costs))
        raise ScenarioError(
            f"heuristic {spec.heuristic.name!r} is not admissible for {cost} with this robot: "
            f"it overestimates move [{offsets[worst, 0]}, {offsets[worst, 1]}] by a factor "
            f"{factor:.4g}; choose another or set planner.allow_inadmissible: true",
            field="planner.heuristic",
        )


_BuiltinHeuristics = tuple[tuple[str, type[HeuristicPlugin]], ...]
# The tightest built-in for (the built-ins, the moves, their costs): the same few every request.
_TIGHTEST: dict[tuple[_BuiltinHeuristics, bytes, bytes], tuple[int, float]] = {}


def _tightest_builtin(
    registry: Registry, moves: Moves, costs: FloatArray
) -> tuple[HeuristicPlugin, str, float]:
    builtins = _builtin_heuristics(registry)
    offsets = moves.offsets
    key = (builtins, offsets.tobytes(), np.asarray(costs, dtype=np.float64).tobytes())
    chosen = _TIGHTEST.get(key)
    if chosen is None:
        chosen = _remember(_TIGHTEST, key, _tightest_of(builtins, offsets, costs))
    index, scale = chosen
    name, cls = builtins[index]
    return cls(), name, scale


def _builtin_heuristics(registry: Registry) -> _BuiltinHeuristics:
    """The built-in heuristics of ``registry``: (name, class), in entry order."""
    out: list[tuple[str, type[HeuristicPlugin]]] = []
    for entry in registry.group("caplan.heuristics"):
        if (
            entry.entry.group != "caplan.heuristics"
            or entry.cls is None
            or entry.entry.distribution != BUILTIN_DISTRIBUTION
        ):
            continue
        out.append((entry.entry.name, cast(type[HeuristicPlugin], entry.cls)))
    return tuple(out)


def _tightest_of(
    builtins: _BuiltinHeuristics, offsets: IntArray, costs: FloatArray
) -> tuple[int, float]:
    """The place and scale of the built-in with the largest estimates once scaled admissible."""
    best: tuple[float, int, float] | None = None
    for index, (_, cls) in enumerate(builtins):
        plugin = cls()
        factor = plugin.admissibility_factor(offsets, costs)
        scale = 1.0 / factor if factor > 1.0 else 1.0
        tight = float(np.sum(plugin.estimate(_SAMPLE[0], _SAMPLE[1]))) * scale
        if best is None or tight > best[0] + 1e-9:
            best = (tight, index, scale)
    if best is None:
        raise ScenarioError("no built-in heuristic is available", field="planner.heuristic")
    return best[1], best[2]


def learn_arrivals(
    known: IntArray, arrivals: list[ObstacleArrival], now: int
) -> tuple[IntArray, list[ObstacleArrival]]:
    """Take the surprises due by ``now`` off the front of ``arrivals`` (sorted by time) and fold
    them into the known field: a new array when any came (the old version stays as it was, for
    whoever still holds it), ``known`` itself when none did. Returns the field and those taken."""
    taken: list[ObstacleArrival] = []
    while arrivals and arrivals[0].at <= now:
        taken.append(arrivals.pop(0))
    if not taken:
        return known, taken
    field = known.copy()
    for arrival in taken:
        np.minimum(field, arrival.occupancy, out=field)
    return field, taken

"""What a picture shows, gathered once: the true world of a scenario and the runs of its planners.

A ``Scene`` is plain data (numpy arrays and results); both the matplotlib figure and the Pillow
animation draw from it, so the two always agree. Building it plans the scenario; drawing it
plans nothing.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from caplan.core import prepare
from caplan.engine import run
from caplan.ensemble import MemberFields
from caplan.errors import PlanningTimeout, ScenarioError
from caplan.field import NEVER
from caplan.limits import InputLimits
from caplan.registry import Registry, default_registry
from caplan.result import Interval, Result
from caplan.scenario import Cell, Scenario, load_scenario
from caplan.verify import interval_margins

__all__ = [
    "Fleet",
    "ObstacleInfo",
    "Progress",
    "Route",
    "Scene",
    "active_interval",
    "build_scene",
    "fleet_of",
    "frame_times",
    "parse_planners",
    "step_margins",
]

IntArray = npt.NDArray[np.int64]
BoolGrid = npt.NDArray[np.bool_]
Progress = Callable[[int, int], None]
"""``progress(done, total)``: called as work is done, for a progress bar kept outside drawing."""


@dataclass(frozen=True)
class ObstacleInfo:
    """One obstacle as the world really had it, with its own occupancy time."""

    id: str
    seed: IntArray  # (n, 2) of (x, y)
    appears_at: int
    surprise: bool  # added by an event: the planner learned of it only at ``appears_at``


@dataclass(frozen=True)
class Route:
    """One planner's run, and the margin it kept at each step (``step_margins``)."""

    planner: str
    result: Result
    margins: tuple[int | None, ...] = ()

    @property
    def trajectory(self) -> list[Cell]:
        """The robot's trajectory; for a fleet (drawn in full by the agents' layer), the first
        agent's."""
        agents = self.result.agents
        return self.result.trajectory or (agents[0].trajectory if agents else [])

    @property
    def end_time(self) -> int:
        return len(self.trajectory) - 1

    def position_at(self, t: int) -> Cell:
        """Where the robot stands at ``t`` (it stays at its last cell after the run ends)."""
        traj = self.trajectory
        return traj[min(max(t, 0), len(traj) - 1)]


@dataclass(frozen=True)
class Fleet:
    """Many agents' runs as plain lists (SPEC section 11), what the pictures draw of a fleet.

    ``trajectories[i]`` is agent i's cell at t = 0, 1, ... up to its arrival or the run's end;
    ``arrivals[i]`` its arrival time (None: it did not arrive); ``exits`` every agent's goals;
    with ``leave`` an agent that arrived is gone from the step after its arrival, otherwise
    it stays where its trajectory ends.
    """

    ids: tuple[str, ...]
    trajectories: tuple[tuple[Cell, ...], ...]
    arrivals: tuple[int | None, ...]
    exits: tuple[Cell, ...]
    leave: bool = True
    makespan: int | None = None

    def __post_init__(self) -> None:
        if not len(self.ids) == len(self.trajectories) == len(self.arrivals):
            raise ValueError("ids, trajectories and arrivals are one per agent")
        if any(not traj for traj in self.trajectories):
            raise ValueError("every agent's trajectory has at least its start")

    @property
    def size(self) -> int:
        return len(self.ids)

    @property
    def end_time(self) -> int:
        """The last step any agent's trajectory reaches."""
        return max(len(traj) - 1 for traj in self.trajectories)

    def position_at(self, i: int, t: int) -> Cell | None:
        """Where agent i is at t; None once it has left through its exit."""
        arrival = self.arrivals[i]
        if self.leave and arrival is not None and t > arrival:
            return None
        traj = self.trajectories[i]
        return traj[min(max(t, 0), len(traj) - 1)]

    def trail(self, i: int, t: int, length: int) -> tuple[Cell, ...]:
        """Agent i's cells from t - length to t (fewer near t = 0; none once it has left)."""
        if self.position_at(i, t) is None:
            return ()
        traj = self.trajectories[i]
        last = min(t, len(traj) - 1)
        return tuple(traj[max(0, last - length) : last + 1])

    def out_by(self, t: int) -> int:
        """How many agents have arrived by t."""
        return sum(1 for a in self.arrivals if a is not None and a <= t)


@dataclass(frozen=True)
class Scene:
    name: str
    walls: BoolGrid
    field: IntArray  # the true occupancy time T, surprises included
    surprise_field: IntArray | None  # T of the obstacles added by events alone
    obstacles: tuple[ObstacleInfo, ...]
    has_hazards: bool
    start: Cell | None  # None for a fleet: its agents have their own
    goals: tuple[tuple[int, Cell], ...]  # (from time, goal), the first at t = 0; () for a fleet
    routes: tuple[Route, ...]
    members: MemberFields | None = None  # each member's true field; None for one world
    confidence: float = 1.0  # planner.confidence: ``field`` is T_q at this q
    margin: int = 0  # robot.margin the planners kept
    fleet: Fleet | None = None  # the agents of a multi-agent run (then routes hold its result)

    @property
    def ensemble(self) -> int:
        """K, the number of member worlds (1 without an ensemble)."""
        return 1 if self.members is None else self.members.members

    @property
    def margin_colours(self) -> bool:
        """Whether the trajectory is drawn in its margin's colours rather than its planner's:
        one route, where margins are the point (an ensemble, a margin kept, max_margin)."""
        if len(self.routes) != 1 or self.fleet is not None:
            return False
        return self.ensemble > 1 or self.margin > 0 or self.routes[0].planner == "max_margin"

    def probability_at(self, t: int) -> npt.NDArray[np.float64] | None:
        """P(occupied at t) over the members, cell by cell (None for one world)."""
        return None if self.members is None else self.members.probability_at(t)

    @property
    def height(self) -> int:
        return int(self.walls.shape[0])

    @property
    def width(self) -> int:
        return int(self.walls.shape[1])

    @property
    def end_time(self) -> int:
        """The last time any route or agent is simulated to (at least 1, so scales are never
        empty)."""
        fleet = [] if self.fleet is None else [self.fleet.end_time]
        return max([1, *(r.end_time for r in self.routes), *fleet])

    def goal_at(self, t: int) -> Cell:
        assert self.goals, "a single robot's scene"
        goal = self.goals[0][1]
        for since, cell in self.goals:
            if since <= t:
                goal = cell
        return goal


def parse_planners(text: str, registry: Registry | None = None) -> tuple[str, ...]:
    """``"adaptive,exact_time"`` -> ``("adaptive", "exact_time")``, checked, without repeats."""
    known = (registry or default_registry()).names("caplan.planners")
    names: list[str] = []
    for part in text.split(","):
        name = part.strip()
        if not name:
            continue
        if name not in known:
            raise ScenarioError(
                f"unknown planner {name!r} in --compare; expected names from {', '.join(known)}",
                field="compare",
                code="UNKNOWN_PLUGIN",
            )
        if name not in names:
            names.append(name)
    if not names:
        raise ScenarioError("--compare needs at least one planner name", field="compare")
    return tuple(names)


def build_scene(
    scenario: Scenario | dict[str, Any],
    planners: Sequence[str | None] = (None,),
    *,
    name: str | None = None,
    registry: Registry | None = None,
    limits: InputLimits | None = None,
    timeout: float | None = None,
    progress: Progress | None = None,
) -> Scene:
    """Plan ``scenario`` with each planner (``None``: the scenario's own) and gather the scene."""
    model = load_scenario(scenario)
    deadline = None if timeout is None else time.monotonic() + timeout
    routes: list[Route] = []
    world = None
    for i, planner in enumerate(planners):
        if deadline is not None and time.monotonic() > deadline:
            raise PlanningTimeout()
        world = prepare(model, planner=planner, registry=registry, limits=limits)
        result = run(world, deadline=deadline)
        margins = step_margins(result.trajectory, world.member_fields, world.corner_cutting)
        routes.append(Route(planner=result.planner, result=result, margins=margins))
        if progress is not None:
            progress(i + 1, len(planners))
    assert world is not None, "at least one planner"
    obstacles = [ObstacleInfo(o.id, o.seed, o.appears_at, False) for o in world.known_obstacles]
    obstacles += [ObstacleInfo(a.obstacle.id, a.obstacle.seed, a.at, True) for a in world.arrivals]
    surprise_field = None
    if world.arrivals:
        surprise_field = np.full(world.walls.shape, NEVER, dtype=np.int64)
        for arrival in world.arrivals:
            np.minimum(surprise_field, arrival.occupancy, out=surprise_field)
    fleet = None if not model.agents else fleet_of(model, routes[0].result)
    goals = [] if fleet else [(0, model.robot_goal)] + [(g.at, g.goal) for g in world.goal_changes]
    return Scene(
        name=name or model.name or "scenario",
        walls=world.walls,
        field=world.true_field,
        surprise_field=surprise_field,
        obstacles=tuple(obstacles),
        has_hazards=world.hazard_field is not None,
        start=None if fleet else model.robot_start,
        goals=tuple(goals),
        routes=tuple(routes),
        members=world.member_fields if world.member_fields.members > 1 else None,
        confidence=float(model.planner.confidence),
        margin=world.margin,
        fleet=fleet,
    )


def fleet_of(model: Scenario, result: Result) -> Fleet:
    """The fleet of a multi-agent scenario and its result, as the pictures take it."""
    agents = result.agents or []
    exits: list[Cell] = []
    for agent in model.agents or []:
        exits += [g for g in agent.goals if g not in exits]
    return Fleet(
        ids=tuple(a.id for a in agents),
        trajectories=tuple(tuple(a.trajectory) for a in agents),
        arrivals=tuple(a.arrival_time if a.status == "reached" else None for a in agents),
        exits=tuple(exits),
        leave=model.multi.at_goal == "leave",
        makespan=result.makespan,
    )


def step_margins(
    trajectory: Sequence[Cell], members: MemberFields, corner_cutting: bool
) -> tuple[int | None, ...]:
    """The margin T(c) - t - 1 kept at each step t, least over the cells checked at t and the
    earliest member at each (SPEC section 9: the verdict's own computation, one step a span);
    None where none of them is ever occupied. Their least is ``verified.min_margin``."""
    spans = [(t - 1, t) for t in range(len(trajectory))]
    return tuple(interval_margins(trajectory, members, corner_cutting, spans))


def active_interval(result: Result, t: int) -> Interval | None:
    """The interval whose plan the robot follows at ``t`` (the last one begun by then)."""
    found = None
    for interval in result.intervals:
        if interval.start_time <= t:
            found = interval
    return found


def frame_times(end: int, cap: int, keep: Sequence[int] = ()) -> list[int]:
    """The times an animation shows: every step up to ``cap`` frames, else an even subsample.

    The first and last steps are always shown, and so are the ``keep`` times (when surprises
    appear) as long as they fit within ``cap``.
    """
    if cap < 2:
        raise ScenarioError(f"frames must be at least 2, got {cap}", field="frames")
    if end + 1 <= cap:
        return list(range(end + 1))
    kept = sorted({k for k in keep if 0 < k < end})[: cap - 2]
    chosen = {0, end, *kept}
    spare = cap - len(chosen)
    if spare > 0:
        # Evenly spaced picks among the other steps; rounding collisions are topped up below.
        others = np.array([t for t in range(end + 1) if t not in chosen])
        picks = np.unique(np.round(np.linspace(0, len(others) - 1, spare)).astype(np.int64))
        chosen.update(int(v) for v in others[picks])
        rest = (int(t) for t in others if int(t) not in chosen)
        while len(chosen) < cap:
            chosen.add(next(rest))
    return sorted(chosen)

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
from caplan.errors import PlanningTimeout, ScenarioError
from caplan.field import NEVER
from caplan.limits import InputLimits
from caplan.registry import Registry, default_registry
from caplan.result import Interval, Result
from caplan.scenario import Cell, Scenario, load_scenario

__all__ = [
    "ObstacleInfo",
    "Progress",
    "Route",
    "Scene",
    "active_interval",
    "build_scene",
    "frame_times",
    "parse_planners",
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
    """One planner's run."""

    planner: str
    result: Result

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
class Scene:
    name: str
    walls: BoolGrid
    field: IntArray  # the true occupancy time T, surprises included
    surprise_field: IntArray | None  # T of the obstacles added by events alone
    obstacles: tuple[ObstacleInfo, ...]
    has_hazards: bool
    start: Cell
    goals: tuple[tuple[int, Cell], ...]  # (from time, goal), the first at t = 0
    routes: tuple[Route, ...]

    @property
    def height(self) -> int:
        return int(self.walls.shape[0])

    @property
    def width(self) -> int:
        return int(self.walls.shape[1])

    @property
    def end_time(self) -> int:
        """The last time any route is simulated to (at least 1, so scales are never empty)."""
        return max([1, *(r.end_time for r in self.routes)])

    def goal_at(self, t: int) -> Cell:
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
        routes.append(Route(planner=result.planner, result=result))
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
    goals = [(0, world.goal)] + [(g.at, g.goal) for g in world.goal_changes]
    return Scene(
        name=name or model.name or "scenario",
        walls=world.walls,
        field=world.true_field,
        surprise_field=surprise_field,
        obstacles=tuple(obstacles),
        has_hazards=world.hazard_field is not None,
        start=world.start,
        goals=tuple(goals),
        routes=tuple(routes),
    )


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

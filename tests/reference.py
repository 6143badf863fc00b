"""Slow, obviously correct twins of caplan's core, for the tests to hold caplan against.

Plain Python on plain JSON-like scenario dicts: no numpy, no numba, no scipy, nothing imported
from caplan. Each function reads the SPEC the long way round:

* ``Timeline`` - the cellular automaton of SPEC section 2, stepped one time step at a time:
  every obstacle keeps the set of cells it covers and grows it ring by ring (one neighbourhood
  step per ring) until it has ``min(floor(r * (t - a)), m)`` rings;
* ``earliest_arrival`` / ``least_length`` - brute-force sweeps over (cell, time) with waits;
* ``astar_static`` - a textbook heapq A* on a static 8-connected grid (MovingAI checks);
* ``check_trajectory`` - an independent safety check of a trajectory (SPEC section 3).
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

Cell = tuple[int, int]
Offsets = list[tuple[int, int]]

BLOCKED = set("@OTW")
PASSABLE = set(".GS")


# -- reading the scenario --------------------------------------------------------------------------


def exact(value: Any) -> Fraction:
    """A JSON number as the exact decimal it is written as."""
    return Fraction(str(value))


def offsets_of(spec: Any) -> Offsets:
    """The offsets of a neighbourhood spec ("moore", {"name": ..., "range": k}, custom)."""
    if isinstance(spec, str):
        spec = {"name": spec}
    name = spec["name"]
    if name == "custom":
        return [(int(dx), int(dy)) for dx, dy in spec["offsets"]]
    k = int(spec.get("range", 1))
    out: Offsets = []
    for dy in range(-k, k + 1):
        for dx in range(-k, k + 1):
            if (dx, dy) == (0, 0):
                continue
            if name == "moore" or (name == "von_neumann" and abs(dx) + abs(dy) <= k):
                out.append((dx, dy))
    return out


def walls_of(grid: dict[str, Any]) -> list[list[bool]]:
    """walls[y][x] is True on a static wall."""
    if grid.get("walls") is not None:
        rows = grid["walls"]
        for row in rows:
            assert set(row) <= BLOCKED | PASSABLE, row
        return [[ch in BLOCKED for ch in row] for row in rows]
    walls = [[False] * grid["width"] for _ in range(grid["height"])]
    for x, y in grid.get("blocked") or []:
        walls[y][x] = True
    return walls


# -- the cellular automaton ------------------------------------------------------------------------


@dataclass
class Spreader:
    """One obstacle growing ring by ring."""

    seed: list[Cell]
    rate: Fraction
    offsets: Offsets
    appears_at: int
    max_extent: int | None
    through_walls: bool
    walls: list[list[bool]]
    cells: set[Cell] = field(default_factory=set)
    frontier: set[Cell] = field(default_factory=set)
    rings: int = -1  # rings grown so far; -1 before it appears

    def wanted_rings(self, t: int) -> int:
        if t < self.appears_at:
            return -1
        grown = math.floor(self.rate * (t - self.appears_at))
        return grown if self.max_extent is None else min(grown, self.max_extent)

    def advance_to(self, t: int) -> bool:
        """Grow to the extent of time t; True if any cell was added."""
        want = self.wanted_rings(t)
        added = False
        if want >= 0 and self.rings < 0:
            self.cells = set(self.seed)
            # A seed on a wall is occupied (it is a wall) but spreads nothing without through_walls.
            self.frontier = {
                (x, y) for x, y in self.seed if self.through_walls or not self.walls[y][x]
            }
            self.rings = 0
            added = True
        height, width = len(self.walls), len(self.walls[0])
        while self.rings < want and self.frontier:
            ring: set[Cell] = set()
            for x, y in self.frontier:
                for dx, dy in self.offsets:
                    nx, ny = x + dx, y + dy
                    if not (0 <= nx < width and 0 <= ny < height):
                        continue  # steps go from grid cell to grid cell
                    if not self.through_walls and self.walls[ny][nx]:
                        continue
                    if (nx, ny) not in self.cells:
                        ring.add((nx, ny))
            self.cells |= ring
            self.frontier = ring
            self.rings += 1
            added = added or bool(ring)
        return added

    def settled(self, t: int) -> bool:
        """Nothing more can ever be added after time t."""
        return t >= self.appears_at and (
            not self.frontier or (self.max_extent is not None and self.rings >= self.max_extent)
        )


def spreaders_of(scenario: dict[str, Any], *, include_events: bool | int = True) -> list[Spreader]:
    """The obstacles, with the added ones of events (all of them, or those with at <= an int)."""
    walls = walls_of(scenario["grid"])
    obstacles = [(ob, int(ob.get("appears_at", 0))) for ob in scenario.get("obstacles", [])]
    if include_events is not False:
        for event in scenario.get("events", []):
            if include_events is not True and event["at"] > include_events:
                continue
            if event["type"] == "add_obstacle":
                obstacles.append((event["obstacle"], int(event["at"])))
    out = []
    for ob, appears in obstacles:
        out.append(
            Spreader(
                seed=[(int(x), int(y)) for x, y in ob["cells"]],
                rate=exact(ob["rate"]),
                offsets=offsets_of(ob.get("neighborhood", "moore")),
                appears_at=appears,
                max_extent=ob.get("max_extent"),
                through_walls=bool(ob.get("through_walls", True)),
                walls=walls,
            )
        )
    return out


def hazard_steps(hazard: dict[str, Any]) -> list[list[int | None]]:
    """floor(arrival / per_step) in exact decimals; None where the hazard never arrives."""
    dt = exact(hazard["per_step"])
    return [
        [None if v is None else math.floor(exact(v) / dt) for v in row] for row in hazard["arrival"]
    ]


class Timeline:
    """The occupied grid of a scenario at each time, found by stepping the automaton forwards.

    ``at(t)`` is a ``list[list[bool]]`` indexed ``[y][x]`` (shared between times at which nothing
    changed: treat it as read only). ``changes`` lists the times at which the grid changed.
    """

    def __init__(self, scenario: dict[str, Any], *, include_events: bool | int = True) -> None:
        self.walls = walls_of(scenario["grid"])
        self.height, self.width = len(self.walls), len(self.walls[0])
        self.spreaders = spreaders_of(scenario, include_events=include_events)
        self.hazards = [hazard_steps(h) for h in scenario.get("hazards", [])]
        self.hazard_times = {
            max(v, 0) for hz in self.hazards for row in hz for v in row if v is not None
        }
        self.hazard_last = max(self.hazard_times, default=-1)
        self.grids: list[list[list[bool]]] = []
        self.changes: list[int] = []
        self.final: int | None = None  # from this time on nothing changes

    def _compose(self, t: int) -> list[list[bool]]:
        grid = [row[:] for row in self.walls]
        for sp in self.spreaders:
            if sp.rings >= 0:
                for x, y in sp.cells:
                    grid[y][x] = True
        for hz in self.hazards:
            for y, row in enumerate(hz):
                for x, v in enumerate(row):
                    if v is not None and t >= v:
                        grid[y][x] = True
        return grid

    def _step(self) -> None:
        t = len(self.grids)
        changed = t == 0 or t in self.hazard_times
        for sp in self.spreaders:
            changed = sp.advance_to(t) or changed
        if changed:
            self.grids.append(self._compose(t))
            self.changes.append(t)
        else:
            self.grids.append(self.grids[-1])
        if t >= self.hazard_last and all(sp.settled(t) for sp in self.spreaders):
            self.final = t

    def at(self, t: int) -> list[list[bool]]:
        while self.final is None and len(self.grids) <= t:
            self._step()
        if self.final is not None and t >= self.final:
            return self.grids[self.final]
        return self.grids[t]

    def free(self, x: int, y: int, t: int) -> bool:
        return 0 <= x < self.width and 0 <= y < self.height and not self.at(t)[y][x]

    def settle(self, upto: int = 10**7) -> int:
        """Step until nothing can change any more; the time from which the grid is final."""
        while self.final is None and len(self.grids) <= upto:
            self._step()
        assert self.final is not None, "the automaton did not settle"
        return self.final


# -- the robot -------------------------------------------------------------------------------------


def move_ok(tl: Timeline, p: Cell, q: Cell, t: int, corner_cutting: bool) -> bool:
    """SPEC section 3: the move (or wait) p -> q from t to t + 1."""
    if not tl.free(q[0], q[1], t + 1):
        return False
    dx, dy = q[0] - p[0], q[1] - p[1]
    if not corner_cutting and abs(dx) == 1 and abs(dy) == 1:
        return tl.free(p[0] + dx, p[1], t + 1) and tl.free(p[0], p[1] + dy, t + 1)
    return True


def earliest_arrival(
    tl: Timeline,
    start: Cell,
    goal: Cell,
    moves: Offsets,
    corner_cutting: bool,
    horizon: int,
    t0: int = 0,
) -> int | None:
    """The first t <= horizon at which some safe trajectory (waits allowed) that stands on
    ``start`` at ``t0`` stands on the goal."""
    if not tl.free(start[0], start[1], t0):
        return None
    layer = {start}
    steps = [(0, 0), *moves]
    for t in range(t0, horizon + 1):
        if goal in layer:
            return t
        if not layer or t == horizon:
            return None
        layer = {
            (p[0] + dx, p[1] + dy)
            for p in layer
            for dx, dy in steps
            if move_ok(tl, p, (p[0] + dx, p[1] + dy), t, corner_cutting)
        }
    return None


def ever_arrives(
    tl: Timeline, start: Cell, goal: Cell, moves: Offsets, corner_cutting: bool, horizon: int
) -> bool:
    """Whether any safe trajectory reaches the goal at all (beyond any time limit)."""
    settled = tl.settle()
    cells = tl.width * tl.height
    return earliest_arrival(tl, start, goal, moves, corner_cutting, settled + cells + 1) is not None


def least_length(
    tl: Timeline,
    start: Cell,
    goal: Cell,
    moves: Offsets,
    corner_cutting: bool,
    max_time: int,
    t0: int = 0,
) -> tuple[float, int] | None:
    """Least path length (and the time of that arrival) over safe trajectories from ``start`` at
    ``t0`` ending at the goal by ``max_time``; a trajectory ends the first time it stands on the
    goal."""
    if not tl.free(start[0], start[1], t0):
        return None
    best: tuple[float, int] | None = None
    length = {start: 0.0}
    steps = [(0, 0), *moves]
    for t in range(t0, max_time + 1):
        if goal in length:
            here = length.pop(goal)
            if best is None or here < best[0]:
                best = (here, t)
        if t == max_time or not length:
            break
        nxt: dict[Cell, float] = {}
        for p, lp in length.items():
            for dx, dy in steps:
                q = (p[0] + dx, p[1] + dy)
                if move_ok(tl, p, q, t, corner_cutting):
                    cand = lp + math.hypot(dx, dy)
                    if cand < nxt.get(q, math.inf):
                        nxt[q] = cand
        length = nxt
    return best


def astar_static(
    walls: list[list[bool]], start: Cell, goal: Cell, *, corner_cutting: bool = False
) -> float | None:
    """Least 8-connected length on a static grid (octile heuristic, corner rule as SPEC 3)."""
    height, width = len(walls), len(walls[0])

    def free(x: int, y: int) -> bool:
        return 0 <= x < width and 0 <= y < height and not walls[y][x]

    def h(c: Cell) -> float:
        dx, dy = abs(c[0] - goal[0]), abs(c[1] - goal[1])
        return max(dx, dy) + (math.sqrt(2) - 1) * min(dx, dy)

    g = {start: 0.0}
    heap = [(h(start), 0.0, start)]
    done: set[Cell] = set()
    while heap:
        _, gc, c = heapq.heappop(heap)
        if c in done:
            continue
        if c == goal:
            return gc
        done.add(c)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                if (dx, dy) == (0, 0):
                    continue
                q = (c[0] + dx, c[1] + dy)
                if not free(*q):
                    continue
                if (
                    dx
                    and dy
                    and not corner_cutting
                    and not (free(c[0] + dx, c[1]) and free(c[0], c[1] + dy))
                ):
                    continue
                ng = gc + (math.sqrt(2) if dx and dy else 1.0)
                if ng < g.get(q, math.inf):
                    g[q] = ng
                    heapq.heappush(heap, (ng + h(q), ng, q))
    return None


# -- the independent safety check ------------------------------------------------------------------


@dataclass(frozen=True)
class Violation:
    time: int
    cells: tuple[Cell, ...]  # the occupied cell(s) the robot stood on or cut past
    kind: str  # "occupied", "corner", "illegal_move", "start"


def check_trajectory(
    scenario: dict[str, Any],
    trajectory: Sequence[Sequence[int]],
    *,
    include_events: bool = True,
) -> Violation | None:
    """The first violation of SPEC section 3 by ``trajectory`` (positions at t = 0, 1, ...)."""
    tl = Timeline(scenario, include_events=include_events)
    start = (int(scenario["start"][0]), int(scenario["start"][1]))
    return check_agent(scenario, tl, start, trajectory)


def trajectory_length(trajectory: Iterable[Sequence[int]]) -> float:
    pts = [tuple(p) for p in trajectory]
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(pts))


# -- many agents (SPEC section 11) -----------------------------------------------------------------


def agents_of(scenario: dict[str, Any]) -> list[tuple[str, Cell, list[Cell]]]:
    """Each agent's id (its list position by default), start and goals."""
    out = []
    for i, agent in enumerate(scenario["agents"]):
        goal = agent["goal"]
        goals = [tuple(g) for g in goal] if isinstance(goal[0], list | tuple) else [tuple(goal)]
        out.append((str(agent.get("id", i)), tuple(agent["start"]), goals))
    return out  # type: ignore[return-value]


def standing(trajectory: Sequence[Cell], stays: bool, t: int) -> Cell | None:
    """Where an agent is at t: its trajectory, then its last cell (stays) or gone (None)."""
    if t < len(trajectory):
        return trajectory[t]
    return trajectory[-1] if stays else None


def fleet_conflicts(
    trajectories: Sequence[Sequence[Cell]], stays: Sequence[bool]
) -> list[tuple[int, int, int, str]]:
    """Every (t, a, b, kind) with a < b: "vertex" the first t of a run of steps on one cell,
    "edge" a swap between t and t + 1; by brute force over all pairs and times."""
    n = len(trajectories)
    horizon = max((len(tr) for tr in trajectories), default=0)
    out = []
    for a in range(n):
        for b in range(a + 1, n):
            together_before = False
            for t in range(horizon):
                pa = standing(trajectories[a], stays[a], t)
                pb = standing(trajectories[b], stays[b], t)
                together = pa is not None and pa == pb
                if together and not together_before:
                    out.append((t, a, b, "vertex"))
                together_before = together
                if t + 1 < horizon and pa is not None and pb is not None and pa != pb:
                    na = standing(trajectories[a], stays[a], t + 1)
                    nb = standing(trajectories[b], stays[b], t + 1)
                    if na == pb and nb == pa:
                        out.append((t, a, b, "edge"))
    return sorted(out, key=lambda c: (c[0], c[1], c[2], c[3] == "edge"))


def check_agent(
    scenario: dict[str, Any], tl: Timeline, start: Cell, trajectory: Sequence[Sequence[int]]
) -> Violation | None:
    """SPEC section 3 for one agent's trajectory (hazards bind it until its trajectory ends)."""
    robot = scenario.get("robot", {})
    moves = set(offsets_of(robot.get("neighborhood", "moore"))) | {(0, 0)}
    corner_cutting = bool(robot.get("corner_cutting", False))
    traj = [(int(x), int(y)) for x, y in trajectory]
    if not traj or traj[0] != start:
        return Violation(0, tuple(traj[:1]), "start")
    if not tl.free(traj[0][0], traj[0][1], 0):
        return Violation(0, (traj[0],), "occupied")
    for t in range(1, len(traj)):
        p, q = traj[t - 1], traj[t]
        dx, dy = q[0] - p[0], q[1] - p[1]
        if (dx, dy) not in moves:
            return Violation(t, (q,), "illegal_move")
        if not tl.free(q[0], q[1], t):
            return Violation(t, (q,), "occupied")
        if not corner_cutting and abs(dx) == 1 and abs(dy) == 1:
            sides = tuple(c for c in ((p[0] + dx, p[1]), (p[0], p[1] + dy)) if not tl.free(*c, t))
            if sides:
                return Violation(t, sides, "corner")
    return None


def joint_least_cost(scenario: dict[str, Any], horizon: int) -> int | None:
    """The least sum of arrival times of all agents together, by a layered joint search over
    (every agent's cell or gone, which agents are done), or None if no joint plan arrives by
    ``horizon``. With ``stay`` an agent on a goal may end there (then never moves again and
    no one else may enter the cell); with ``leave`` it ends at once and is gone."""
    tl = Timeline(scenario)
    robot = scenario.get("robot", {})
    steps = [(0, 0), *offsets_of(robot.get("neighborhood", "moore"))]
    corner_cutting = bool(robot.get("corner_cutting", False))
    stay = scenario.get("multi", {}).get("at_goal", "leave") == "stay"
    agents = agents_of(scenario)
    n = len(agents)
    state_type = tuple[tuple[Cell | None, ...], tuple[bool, ...]]

    def endings(cells: tuple[Cell | None, ...], done: tuple[bool, ...]) -> list[state_type]:
        choices: list[list[tuple[Cell | None, bool]]] = []
        for i, c in enumerate(cells):
            if done[i] or c not in agents[i][2]:
                choices.append([(c, done[i])])
            elif stay:
                choices.append([(c, False), (c, True)])
            else:
                choices.append([(None, True)])
        return [
            (tuple(c for c, _ in combo), tuple(d for _, d in combo))
            for combo in itertools.product(*choices)
        ]

    def clash(before: tuple[Cell | None, ...], after: tuple[Cell | None, ...]) -> bool:
        for i in range(n):
            for j in range(i + 1, n):
                if after[i] is None or after[j] is None:
                    continue
                if after[i] == after[j]:
                    return True
                if before[i] == after[j] and before[j] == after[i] and before[i] != before[j]:
                    return True
        return False

    starts = tuple(a[1] for a in agents)
    if any(not tl.free(c[0], c[1], 0) for c in starts):
        return None
    layer: dict[state_type, int] = {s: 0 for s in endings(starts, (False,) * n)}
    best: int | None = None
    for t in range(horizon + 1):
        for (_, done), cost in layer.items():
            if all(done) and (best is None or cost < best):
                best = cost
        pending = [cost + sum(not d for d in st[1]) for st, cost in layer.items() if not all(st[1])]
        if best is not None and all(c >= best for c in pending):
            return best
        if t == horizon:
            break
        nxt: dict[state_type, int] = {}
        for (cells, done), cost in layer.items():
            if all(done):
                continue
            step_cost = cost + sum(not d for d in done)
            options = []
            for i in range(n):
                c = cells[i]
                if done[i] or c is None:
                    options.append([c])
                    continue
                options.append(
                    [
                        (c[0] + dx, c[1] + dy)
                        for dx, dy in steps
                        if move_ok(tl, c, (c[0] + dx, c[1] + dy), t, corner_cutting)
                    ]
                )
            for combo in itertools.product(*options):
                if clash(cells, combo):
                    continue
                for state in endings(combo, done):
                    if nxt.get(state, 10**18) > step_cost:
                        nxt[state] = step_cost
        layer = nxt
    return best

"""The replanning loop: plan, execute until the next replan or event, learn, repeat.

The loop keeps two worlds apart. The planner sees ``known``: the occupancy-time field of what it
has been told (obstacles listed in the scenario from t = 0, surprises from their event time on).
Execution moves the robot through the true world, so a surprise that lands on the robot is a
collision, reported as one.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from caplan.errors import PlanningTimeout, PluginError
from caplan.plugin import (
    MultiPlannerPlugin,
    ObstacleView,
    Proposal,
    Situation,
    move_offsets,
    plugin_call,
)
from caplan.result import Interval, Result, Stats, Status
from caplan.scenario import Cell
from caplan.search import Moves, PaddedGrid, padded_grid
from caplan.verify import (
    CELLS_PER_CALL,
    SHORT_TRAJECTORY,
    cells_array,
    min_margin,
    path_length,
    verify_members,
)
from caplan.world import World, learn_arrivals

__all__ = ["IntervalCallback", "proposal_problem", "run", "situation_in"]

IntArray = npt.NDArray[np.int64]
IntervalCallback = Callable[[Interval], None]


class _Run:
    def __init__(self, world: World, deadline: float | None, on_interval: IntervalCallback | None):
        self.world = world
        self.deadline = deadline
        self.on_interval = on_interval
        self.t = 0
        self.pos: Cell = world.start
        self.goal: Cell = world.goal
        self.known_field = world.known_field
        self.grid = padded_grid(self.known_field, world.moves)
        self.views = [world.obstacle_view(o) for o in world.known_obstacles]
        self.trajectory: list[Cell] = [self.pos]
        self.intervals: list[Interval] = []
        self.expanded = 0
        self.planning_s = 0.0
        self.remaining_plan: IntArray | None = None
        self.arrivals = list(world.arrivals)
        self.goal_changes = list(world.goal_changes)

    # -- learning ---------------------------------------------------------------------------
    def next_event_time(self) -> int:
        times = [a.at for a in self.arrivals[:1]] + [g.at for g in self.goal_changes[:1]]
        return min(times) if times else math.inf  # type: ignore[return-value]

    def learn(self) -> None:
        """Take in every event due at the current time."""
        self.known_field, taken = learn_arrivals(self.known_field, self.arrivals, self.t)
        self.views += [self.world.obstacle_view(arrival.obstacle) for arrival in taken]
        if taken:  # a new version of the field: pad it once for every search on it
            self.grid = padded_grid(self.known_field, self.world.moves)
        while self.goal_changes and self.goal_changes[0].at <= self.t:
            self.goal = self.goal_changes.pop(0).goal
            self.remaining_plan = None

    # -- planning ---------------------------------------------------------------------------
    def situation(self) -> Situation:
        return situation_in(
            self.world,
            time=self.t,
            position=self.pos,
            goal=self.goal,
            field=(self.known_field, self.grid),
            obstacles=tuple(self.views),
            previous_plan=self.remaining_plan,
            deadline=self.deadline,
        )

    def propose(self) -> Proposal:
        planner = self.world.planner
        situation = self.situation()
        with plugin_call(planner, "propose", field="planner"):
            proposal = planner.propose(situation)
        problem = proposal_problem(proposal, situation, self.world.walls.shape)
        if problem is not None:
            raise PluginError(f"planner {self.world.planner_name!r}: {problem}", field="planner")
        return proposal

    # -- the loop ---------------------------------------------------------------------------
    def run(self) -> Result:
        status: Status = "time_limit"
        message: str | None = None
        self.learn()
        sx, sy = self.pos
        if self.world.true_field[sy, sx] <= self.t:
            # Only a surprise at t = 0 can cover the start (validation saw the known world).
            message = f"a surprise obstacle covers the start {list(self.pos)} at t={self.t}"
            return self._result("collision", message)
        while True:
            if self.pos == self.goal:
                status = "reached"
                break
            if self.t >= self.world.max_time:
                status, message = "time_limit", f"not at the goal by max_time={self.world.max_time}"
                break
            PlanningTimeout.check(self.deadline)
            began = time.perf_counter()
            proposal = self.propose()
            self.planning_s += time.perf_counter() - began
            self.expanded += proposal.expanded
            if proposal.path is None:
                if proposal.time_cut:
                    status = "time_limit"
                    message = f"no safe path from {list(self.pos)} reaches the goal by max_time"
                else:
                    status = "no_path"
                    message = f"no safe path from {list(self.pos)} at t={self.t}"
                self._record(proposal, 0)
                break
            executed = min(
                proposal.step,
                len(proposal.path) - 1,
                int(min(self.next_event_time() - self.t, 2**62)),
            )
            cells = self._record(proposal, executed)
            self._check_deadline()
            self.remaining_plan = proposal.path[executed:]
            collided = self._execute(cells[1 : executed + 1])
            self._check_deadline()
            if collided:
                status = "collision"
                message = f"a surprise obstacle reached the robot at {list(self.pos)}, t={self.t}"
                break
            self.learn()
        return self._result(status, message)

    def _check_deadline(self) -> None:
        # Also between the O(path) steps after a search: a path of 10^5 moves takes seconds.
        PlanningTimeout.check(self.deadline)

    def _as_cells(self, path: IntArray) -> list[Cell]:
        """A path as a list of cells, converted in blocks with the deadline checked between.

        A path of 10^6 cells takes about a second to turn into Python objects, and numpy's
        ``tolist`` holds the GIL while it runs; blocks keep both the deadline and the service's
        event loop responsive.
        """
        out: list[Cell] = []
        for i in range(0, len(path), CELLS_PER_CALL):
            xs, ys = path[i : i + CELLS_PER_CALL].T.tolist()
            out.extend(zip(xs, ys, strict=True))
            self._check_deadline()
        return out

    def _record(self, proposal: Proposal, executed: int) -> list[Cell]:
        """Record the interval; returns its plan as cells (what the robot then executes)."""
        plan = [] if proposal.path is None else self._as_cells(proposal.path)
        # model_construct: the data is ours and already typed; validating a 10^5-cell plan would
        # hold the GIL for a good part of a second and stall the service's event loop.
        interval = Interval.model_construct(
            start_time=self.t,
            step=proposal.step,
            policy_step=proposal.policy_step,
            horizon=proposal.horizon,
            plan=plan,
            executed=executed,
            obstacles_considered=list(proposal.considered),
            expanded=proposal.expanded,
            margin=self._planned_margin(plan, proposal.path, executed),
        )
        self.intervals.append(interval)
        if self.on_interval is not None:
            self.on_interval(interval)
        return plan

    def _planned_margin(self, plan: list[Cell], path: IntArray | None, executed: int) -> int | None:
        """The least margin of the moves to execute, on the field the planner knew (unshifted:
        the planning field is T_q - m, so its margins are m less). ``plan`` is ``path`` as
        cells: a few are checked as Python ints, many as the array (no list to convert back)."""
        if executed < 1 or path is None:
            return None
        cells = plan if executed + 1 <= SHORT_TRAJECTORY else path
        own = min_margin(cells[: executed + 1], self.known_field, self.world.corner_cutting)
        return None if own is None else own - self.t + self.world.margin

    def _execute(self, moves: list[Cell]) -> bool:
        """Move the robot through the true world; True if it is hit. ``moves`` are Python
        ints (the recorded plan): numpy scalars would cost more than the checks themselves."""
        truth = self.world.true_field
        corner_cutting = self.world.corner_cutting
        for i, (x, y) in enumerate(moves):
            if i & 4095 == 4095:
                self._check_deadline()
            px, py = self.pos
            self.t += 1
            self.pos = (x, y)
            self.trajectory.append(self.pos)
            hit = truth.item(y, x) <= self.t
            if not corner_cutting and abs(x - px) == 1 and abs(y - py) == 1:
                hit = hit or truth.item(py, x) <= self.t or truth.item(y, px) <= self.t
            if hit:
                return True
            if self.pos == self.goal:
                return False
        return False

    def _result(self, status: Status, message: str | None) -> Result:
        cells = cells_array(self.trajectory)
        self._check_deadline()
        return Result.model_construct(
            status=status,
            arrival_time=self.t if status == "reached" else None,
            path_length=path_length(cells),
            trajectory=self.trajectory,
            intervals=self.intervals,
            verified=verify_members(cells, self.world.member_fields, self.world.corner_cutting),
            stats=Stats(
                planning_ms=self.planning_s * 1000.0,
                expanded=self.expanded,
                replans=max(0, len(self.intervals) - 1),
            ),
            planner=self.world.planner_name,
            message=message,
        )


def situation_in(
    world: World,
    *,
    time: int = 0,
    position: Cell | None = None,
    goal: Cell | None = None,
    field: tuple[IntArray, PaddedGrid] | None = None,
    obstacles: tuple[ObstacleView, ...] | None = None,
    previous_plan: IntArray | None = None,
    deadline: float | None = None,
) -> Situation:
    """A planner's situation in ``world``; by default the robot at its start at t = 0, on the
    field known then (``field`` is a version of it with its padded grid)."""
    goal = world.goal if goal is None else goal
    known, grid = field if field is not None else (world.known_field, None)
    return Situation(
        time=time,
        position=world.start if position is None else position,
        goal=goal,
        field=known,
        grid=grid if grid is not None else padded_grid(known, world.moves),
        moves=world.moves,
        heuristic=world.search_heuristic(goal),
        obstacles=obstacles
        if obstacles is not None
        else tuple(world.obstacle_view(o) for o in world.known_obstacles),
        hazard_field=world.hazard_field,
        previous_plan=previous_plan,
        max_time=world.max_time,
        deadline=deadline,
    )


def proposal_problem(proposal: object, situation: Situation, shape: tuple[int, int]) -> str | None:
    """What is wrong with a planner's proposal, in words, or None: it is a ``Proposal`` whose
    path starts at the robot and moves by the robot's moves (or waits) over grid cells."""
    if not isinstance(proposal, Proposal):
        return f"propose() returned {type(proposal).__name__}, expected a caplan.plugin.Proposal"
    if isinstance(proposal.step, bool) or not isinstance(proposal.step, int | np.integer):
        return f"step is {proposal.step!r}, expected an int"
    if proposal.path is None:
        return None
    path = np.asarray(proposal.path)
    if path.ndim != 2 or path.shape[1:] != (2,) or len(path) == 0:
        return f"path has shape {path.shape}, expected (n, 2) cells"
    if not np.issubdtype(path.dtype, np.integer):
        return f"path holds {path.dtype} values, expected integer cells"
    if tuple(int(v) for v in path[0]) != situation.position:
        return f"path starts at {path[0].tolist()}, not at the robot {list(situation.position)}"
    height, width = shape
    if path.min() < 0 or path[:, 0].max() >= width or path[:, 1].max() >= height:
        x, y = path[:, 0], path[:, 1]
        outside = (x < 0) | (x >= width) | (y < 0) | (y >= height)
        return f"path leaves the grid at {path[int(np.argmax(outside))].tolist()}"
    bad = _bad_move(path[1:] - path[:-1], situation.moves)
    if bad is not None:
        return f"path moves from {path[bad].tolist()} to {path[bad + 1].tolist()}: not a robot move"
    if len(path) < 2 or proposal.step < 1:  # the robot is not at the goal: nothing would happen
        return f"the proposal moves nothing (path of {len(path)} cells, step {proposal.step})"
    return None


# Up to this many steps a set lookup per step is faster than numpy's (steps x moves) compare.
_FEW_STEPS = 256


def _bad_move(steps: IntArray, moves: Moves) -> int | None:
    """Index of the first step that is neither a wait nor one of ``moves``, or None."""
    if len(steps) == 0:
        return None
    if len(steps) <= _FEW_STEPS:  # a set of moves beats numpy's cost per call on a few steps
        moves_or_wait = {(0, 0), *map(tuple, move_offsets(moves).tolist())}
        taken = map(tuple, steps.tolist())
        return next((i for i, step in enumerate(taken) if step not in moves_or_wait), None)
    allowed = move_offsets(moves)
    ok = (steps[:, None, :] == allowed[None, :, :]).all(axis=2).any(axis=1)
    ok |= ~steps.any(axis=1)  # a wait
    return None if ok.all() else int(np.argmin(ok))


def run(
    world: World,
    *,
    deadline: float | None = None,
    on_interval: IntervalCallback | None = None,
) -> Result:
    """Simulate the scenario of ``world`` to its end and return the result (SPEC section 6);
    a fleet (a planner for many agents) runs through its own loop (SPEC section 11)."""
    if isinstance(world.planner, MultiPlannerPlugin):
        # Imported here: a single robot's run never loads the fleet search or its kernels.
        from caplan.multi.run import run_fleet

        return run_fleet(world, deadline=deadline, on_interval=on_interval)
    return _Run(world, deadline, on_interval).run()

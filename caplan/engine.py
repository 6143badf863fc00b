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
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from caplan.errors import PlanningTimeout, PluginError
from caplan.field import ObstacleModel
from caplan.plugin import StepContext, StepDecision, plugin_call
from caplan.result import Interval, Result, Stats, Status
from caplan.scenario import Cell
from caplan.search import SearchOutcome, search_cells, search_labels
from caplan.verify import verify_members
from caplan.world import World

__all__ = ["IntervalCallback", "run"]

IntArray = npt.NDArray[np.int64]
IntervalCallback = Callable[[Interval], None]


@dataclass
class _Proposal:
    path: IntArray | None  # (n, 2), positions at t, t+1, ...
    step: int
    horizon: int
    considered: list[str]
    expanded: int
    time_cut: bool
    policy_step: int | None = None


class _Run:
    def __init__(self, world: World, deadline: float | None, on_interval: IntervalCallback | None):
        self.world = world
        self.deadline = deadline
        self.on_interval = on_interval
        scenario = world.scenario
        self.t = 0
        self.pos: Cell = scenario.start
        self.goal: Cell = scenario.goal
        self.known_field = world.known_field
        self.known: list[ObstacleModel] = list(world.known_obstacles)
        self.views = [world.obstacle_view(o) for o in self.known]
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
        changed = False
        while self.arrivals and self.arrivals[0].at <= self.t:
            arrival = self.arrivals.pop(0)
            if not changed:
                self.known_field = self.known_field.copy()
                changed = True
            np.minimum(self.known_field, arrival.occupancy, out=self.known_field)
            self.known.append(arrival.obstacle)
            self.views.append(self.world.obstacle_view(arrival.obstacle))
        while self.goal_changes and self.goal_changes[0].at <= self.t:
            self.goal = self.goal_changes.pop(0).goal
            self.remaining_plan = None

    # -- planning ---------------------------------------------------------------------------
    def _cells(self, *, flowing: bool, horizon: int = 0) -> SearchOutcome:
        return search_cells(
            self.known_field,
            self.world.moves,
            self.world.search_heuristic(self.goal),
            self.pos,
            self.goal,
            flowing=flowing,
            horizon=horizon,
            t0=self.t,
            max_time=self.world.max_time,
            deadline=self.deadline,
        )

    def _known_ids(self) -> list[str]:
        return [o.id for o in self.known]

    def propose(self) -> _Proposal:
        name = self.world.scenario.planner.name
        if name == "exact_time":
            out = self._cells(flowing=True)
            return self._exact(out)
        if name == "exact_length":
            out = search_labels(
                self.known_field,
                self.world.moves,
                self.world.search_heuristic(self.goal),
                self.pos,
                self.goal,
                t0=self.t,
                max_time=self.world.max_time,
                deadline=self.deadline,
            )
            return self._exact(out)
        return self._adaptive()

    def _exact(self, out: SearchOutcome) -> _Proposal:
        step = 0 if out.path is None else len(out.path) - 1
        return _Proposal(
            out.path, step, self.t + step, self._known_ids(), out.expanded, out.time_cut
        )

    def _adaptive(self) -> _Proposal:
        expanded = 0
        hint = self.remaining_plan
        if hint is None or len(hint) < 2:
            # No plan yet (or the goal moved): the robot's path is A* on the present map.
            first = self._cells(flowing=False, horizon=self.t)
            expanded += first.expanded
            hint = first.path if first.path is not None else np.array([self.pos, self.goal])
        ctx = StepContext(
            time=self.t,
            position=self.pos,
            goal=self.goal,
            path=hint,
            obstacles=tuple(self.views),
            occupancy=self.known_field,
            hazard_occupancy=self.world.hazard_field,
            robot_offsets=self.world.moves.offsets,
            max_time=self.world.max_time,
        )
        assert self.world.step_policy is not None
        with plugin_call(self.world.step_policy, "choose", field="planner.step_policy"):
            decision = self.world.step_policy.choose(ctx)
        steps, considered = _read_decision(decision, self.world.scenario.planner.step_policy.name)
        ts = max(1, min(steps, self.world.max_time - self.t))
        while True:
            out = self._cells(flowing=False, horizon=self.t + ts)
            expanded += out.expanded
            if out.path is not None or ts == 1:
                break
            # Nothing is open on the map predicted that far ahead: predict less far.
            ts = max(1, ts // 2)
        return _Proposal(out.path, ts, self.t + ts, considered, expanded, out.time_cut, steps)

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
            self._check_deadline()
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
            self._record(proposal, executed)
            self._check_deadline()
            self.remaining_plan = proposal.path[executed:]
            collided = self._execute(proposal.path[1 : executed + 1])
            self._check_deadline()
            if collided:
                status = "collision"
                message = f"a surprise obstacle reached the robot at {list(self.pos)}, t={self.t}"
                break
            self.learn()
        return self._result(status, message)

    def _check_deadline(self) -> None:
        # Also between the O(path) steps after a search: a path of 10^5 moves takes seconds.
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise PlanningTimeout("planning did not finish within the deadline")

    def _as_cells(self, path: IntArray) -> list[Cell]:
        """A path as a list of cells, converted in blocks with the deadline checked between.

        A path of 10^6 cells takes about a second to turn into Python objects, and numpy's
        ``tolist`` holds the GIL while it runs; blocks keep both the deadline and the service's
        event loop responsive.
        """
        out: list[Cell] = []
        for i in range(0, len(path), 32_768):
            out.extend(map(tuple, path[i : i + 32_768].tolist()))
            self._check_deadline()
        return out

    def _record(self, proposal: _Proposal, executed: int) -> None:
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
            obstacles_considered=proposal.considered,
            expanded=proposal.expanded,
        )
        self.intervals.append(interval)
        if self.on_interval is not None:
            self.on_interval(interval)

    def _execute(self, moves: IntArray) -> bool:
        """Move the robot through the true world; True if it is hit."""
        truth = self.world.true_field
        corner_cutting = self.world.scenario.robot.corner_cutting
        for i, (x, y) in enumerate(moves):
            if i & 4095 == 4095:
                self._check_deadline()
            px, py = self.pos
            self.t += 1
            self.pos = (int(x), int(y))
            self.trajectory.append(self.pos)
            hit = truth[self.pos[1], self.pos[0]] <= self.t
            if not corner_cutting and abs(x - px) == 1 and abs(y - py) == 1:
                hit = hit or truth[py, x] <= self.t or truth[y, px] <= self.t
            if hit:
                return True
            if self.pos == self.goal:
                return False
        return False

    def _result(self, status: Status, message: str | None) -> Result:
        traj = np.asarray(self.trajectory, dtype=np.float64)
        length = float(np.hypot(*np.diff(traj, axis=0).T).sum()) if len(traj) > 1 else 0.0
        self._check_deadline()
        return Result.model_construct(
            status=status,
            arrival_time=self.t if status == "reached" else None,
            path_length=length,
            trajectory=self.trajectory,
            intervals=self.intervals,
            verified=verify_members(
                self.trajectory,
                self.world.member_fields,
                self.world.scenario.robot.corner_cutting,
            ),
            stats=Stats(
                planning_ms=self.planning_s * 1000.0,
                expanded=self.expanded,
                replans=max(0, len(self.intervals) - 1),
            ),
            planner=self.world.scenario.planner.name,
            message=message,
        )


def _read_decision(decision: object, name: str) -> tuple[int, list[str]]:
    if isinstance(decision, StepDecision):
        steps, considered = decision.steps, [str(c) for c in decision.considered]
    else:
        steps, considered = decision, []  # type: ignore[assignment]
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        raise PluginError(
            f"step policy {name!r} returned {steps!r}; expected an int >= 1",
            field="planner.step_policy",
        )
    return int(steps), considered


def run(
    world: World,
    *,
    deadline: float | None = None,
    on_interval: IntervalCallback | None = None,
) -> Result:
    """Simulate the scenario of ``world`` to its end and return the result (SPEC section 6)."""
    return _Run(world, deadline, on_interval).run()

"""The run loop for a fleet (SPEC section 11): plan every agent, execute, learn, replan.

The engine hands a world over to this loop when its planner is a ``MultiPlannerPlugin``. At
t = 0 every agent is planned from its start; the plans are executed through the true world up to
the next surprise (``add_obstacle`` event), where the planner learns of it and every agent still
moving is planned again from where it stands, keeping what was executed. Agents that stopped
are reserved for the others: with ``stay`` an arrived agent on its goal for ever, and an agent
hit by a hazard on its cell for ever; with ``leave`` an arrived agent is gone.

An agent the planner finds no path for waits on its cell and is planned again at the next
surprise (its waits until then are checked against the truth); when nothing is left to execute
it ends ``no_path``, its trajectory ending where it last got stuck (as a single robot's
does). A hazard that reaches an agent before it arrives stops it there: ``collision``. The
result is verified independently (``caplan.verify.verify_fleet``), from the trajectories alone.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from caplan.errors import PluginError
from caplan.multi.problem import MultiOutcome, MultiProblem
from caplan.multi.reservations import Reservations
from caplan.multi.space import Space, make_space
from caplan.plugin import MultiPlannerPlugin, MultiSituation, plugin_call
from caplan.result import AgentResult, Interval, Result, Stats, Status, Verified
from caplan.scenario import Cell
from caplan.verify import cells_array, checked_pairs, path_length, verify_fleet
from caplan.world import Fleet, World, learn_arrivals

__all__ = ["FleetIntervalCallback", "first_hit", "fleet_status", "outcome_problem", "run_fleet"]

IntArray = npt.NDArray[np.int64]
FleetIntervalCallback = Callable[[Interval], None]


@dataclass
class _Agent:
    """One agent's run so far."""

    id: str
    goals: tuple[Cell, ...]
    trajectory: list[Cell]
    plan: list[Cell] = field(default_factory=list)  # positions from now on (plan[0]: now)
    reaches: bool = False  # the plan ends on a goal (False: the agent has no path and waits)
    status: Status | None = None  # None while the agent is still moving
    arrival: int | None = None

    @property
    def here(self) -> Cell:
        return self.trajectory[-1]

    @property
    def moving(self) -> bool:
        return self.status is None


class _FleetRun:
    def __init__(
        self, world: World, deadline: float | None, on_interval: FleetIntervalCallback | None
    ) -> None:
        assert world.fleet is not None
        assert isinstance(world.planner, MultiPlannerPlugin)
        self.world = world
        self.fleet: Fleet = world.fleet
        self.planner: MultiPlannerPlugin = world.planner
        self.deadline = deadline
        self.on_interval = on_interval
        self.t = 0
        self.agents = [
            _Agent(i, g, [s])
            for i, s, g in zip(self.fleet.ids, self.fleet.starts, self.fleet.goals, strict=True)
        ]
        self.known_field = world.known_field
        self.space: Space | None = None  # built once per version of the known field
        self.arrivals = list(world.arrivals)
        self.intervals: list[Interval] = []
        self.expanded = 0
        self.planning_s = 0.0
        self.cut_message: str | None = None

    # -- learning ---------------------------------------------------------------------------
    def next_event_time(self) -> float:
        return self.arrivals[0].at if self.arrivals else math.inf

    def learn(self) -> None:
        """Take in every surprise due now: the planning field gets it (shifted by the margin)."""
        self.known_field, taken = learn_arrivals(self.known_field, self.arrivals, self.t)
        if taken or self.space is None:
            self.space = make_space(self.known_field, self.world.moves)

    # -- planning ---------------------------------------------------------------------------
    def reserved(self, space: Space) -> Reservations:
        """What the moving agents keep out of the way of: agents stopped for ever."""
        table = Reservations()
        for agent in self.agents:
            if agent.moving:
                continue
            if agent.status == "reached" and self.fleet.at_goal == "leave":
                continue  # gone through its exit
            t_end = len(agent.trajectory) - 1
            table.reserve_stay(space.flat(agent.here), t_end)
        return table

    def situation(self, moving: list[int]) -> MultiSituation:
        space = self.space
        assert space is not None
        problem = MultiProblem(
            space=space,
            starts=[space.flat(self.agents[i].here) for i in moving],
            goals=[[space.flat(g) for g in self.agents[i].goals] for i in moving],
            at_goal=self.fleet.at_goal,
            t0=self.t,
            max_time=self.world.max_time,
            reserved=self.reserved(space),
        )
        return MultiSituation(
            time=self.t,
            problem=problem,
            agents=tuple(moving),
            ids=tuple(self.agents[i].id for i in moving),
            order=self.fleet.order,
            max_expansions=self.budget(),
            deadline=self.deadline,
        )

    def budget(self) -> int | None:
        limit = self.fleet.max_expansions
        return None if limit is None else max(1, limit - self.expanded)

    def propose(self, situation: MultiSituation) -> MultiOutcome:
        began = time.perf_counter()
        with plugin_call(self.planner, "propose_all", field="planner"):
            outcome = self.planner.propose_all(situation)
        self.planning_s += time.perf_counter() - began
        problem = outcome_problem(outcome, situation.problem)
        if problem is not None:
            raise PluginError(f"planner {self.world.planner_name!r}: {problem}", field="planner")
        self.expanded += int(outcome.expanded)
        return outcome

    def adopt(self, moving: list[int], outcome: MultiOutcome, space: Space) -> None:
        for i, plan in zip(moving, outcome.plans, strict=True):
            agent = self.agents[i]
            agent.plan = [space.xy(c) for c in plan.path]
            agent.reaches = plan.status == "reached"
            if agent.reaches and len(agent.plan) == 1:  # already on a goal: arrived now
                agent.status, agent.arrival = "reached", self.t

    # -- the loop ---------------------------------------------------------------------------
    def run(self) -> Result:
        self.learn()
        self.hit_at_start()
        while True:
            moving = [i for i, a in enumerate(self.agents) if a.moving]
            if not moving:
                break
            if self.t >= self.world.max_time:
                self.finish("time_limit")
                break
            if self.past_deadline():
                self.cut_message = "the deadline passed"
                self.finish("time_limit")
                break
            moving = self.catch_up(moving)
            if not moving:
                break
            situation = self.situation(moving)
            outcome = self.propose(situation)
            assert self.space is not None
            self.adopt(moving, outcome, self.space)
            if outcome.status == "time_limit":
                self.record(situation, outcome, 0)
                self.cut_message = self.cut_reason()
                self.finish("time_limit")
                break
            steps = self.steps_to_execute()
            self.record(situation, outcome, steps)
            self.execute(steps)
            if steps == 0 or not math.isfinite(self.next_event_time()):
                self.finish_after_plans()
                break
            self.learn()
        return self.result()

    def catch_up(self, moving: list[int]) -> list[int]:
        """Agents that had no path waited where they stood: their waits up to now, checked
        against the truth (a hazard may reach them), before they are planned again."""
        still = []
        for i in moving:
            agent = self.agents[i]
            now = len(agent.trajectory) - 1
            for t in range(now + 1, self.t + 1):
                agent.trajectory.append(agent.here)
                if self.hit_at(agent.here, agent.here, t):
                    agent.status = "collision"
                    break
            if agent.moving:
                still.append(i)
        return still

    def past_deadline(self) -> bool:
        return self.deadline is not None and time.monotonic() > self.deadline

    def cut_reason(self) -> str:
        limit = self.fleet.max_expansions
        if limit is not None and self.expanded >= limit:
            return f"the planner stopped at limits.max_expansions={limit}"
        return "the planner stopped at the deadline"

    def hit_at_start(self) -> None:
        """Only a surprise at t = 0 can cover a start (validation saw the known world)."""
        truth = self.world.true_field
        for agent in self.agents:
            x, y = agent.here
            if truth[y, x] <= 0:
                agent.status = "collision"

    def steps_to_execute(self) -> int:
        """Up to the next surprise, the end of the longest plan, or max_time."""
        longest = max((len(a.plan) - 1 for a in self.agents if a.moving and a.reaches), default=0)
        until_event = self.next_event_time() - self.t
        return int(min(longest, until_event, self.world.max_time - self.t))

    def execute(self, steps: int) -> None:
        """Move every moving agent up to ``steps`` steps through the true world: along its
        plan until it arrives or the truth reaches it (one numpy pass per agent)."""
        t0 = self.t
        for agent in self.agents:
            if agent.moving and agent.reaches:
                self.advance(agent, t0, min(steps, len(agent.plan) - 1))
        self.t = t0 + steps

    def advance(self, agent: _Agent, t0: int, n: int) -> None:
        segment = agent.plan[: n + 1]
        hit = first_hit(segment, self.world.true_field, t0, self.world.corner_cutting)
        if hit is not None:
            agent.trajectory.extend(segment[1 : hit + 1])
            agent.status = "collision"
            return
        agent.trajectory.extend(segment[1:])
        if n == len(agent.plan) - 1:
            agent.status, agent.arrival = "reached", t0 + n

    def hit_at(self, before: Cell, here: Cell, t: int) -> bool:
        """The move before -> here into ``t`` meets the true world (SPEC section 3)."""
        truth = self.world.true_field
        x, y = here
        if truth[y, x] <= t:
            return True
        px, py = before
        if not self.world.corner_cutting and abs(x - px) == 1 and abs(y - py) == 1:
            return bool(truth[py, x] <= t or truth[y, px] <= t)
        return False

    def finish_after_plans(self) -> None:
        """Nothing left to execute: agents with a plan cut by max_time, the others stuck."""
        for agent in self.agents:
            if agent.moving:
                agent.status = "time_limit" if agent.reaches else "no_path"

    def finish(self, status: Status) -> None:
        for agent in self.agents:
            if agent.moving:
                agent.status = status

    # -- the record -------------------------------------------------------------------------
    def record(self, situation: MultiSituation, outcome: MultiOutcome, executed: int) -> None:
        plans = {self.agents[i].id: self.agents[i].plan for i in situation.agents}
        latest = max((p.arrival for p in outcome.plans if p.arrival is not None), default=self.t)
        interval = Interval.model_construct(
            start_time=self.t,
            step=executed,
            policy_step=None,
            horizon=latest,
            plan=[],
            plans=plans,
            executed=executed,
            obstacles_considered=self.known_ids(),
            expanded=int(outcome.expanded),
            margin=None,
        )
        self.intervals.append(interval)
        if self.on_interval is not None:
            self.on_interval(interval)

    def known_ids(self) -> list[str]:
        ids = [o.id for o in self.world.known_obstacles]
        ids += [a.obstacle.id for a in self.world.arrivals if a.at <= self.t]
        return ids

    def result(self) -> Result:
        stays = [self.fleet.at_goal == "stay" or a.status != "reached" for a in self.agents]
        fleet_verdict, own = verify_fleet(
            [a.trajectory for a in self.agents],
            stays,
            [a.id for a in self.agents],
            self.world.member_fields,
            self.world.corner_cutting,
        )
        agents = [self.agent_result(a, v) for a, v in zip(self.agents, own, strict=True)]
        arrived = [a.arrival for a in self.agents if a.arrival is not None]
        status = fleet_status([a.status or "time_limit" for a in self.agents])
        return Result.model_construct(
            status=status,
            arrival_time=max(arrived) if status == "reached" else None,
            path_length=float(sum(a.path_length for a in agents)),
            trajectory=[],
            intervals=self.intervals,
            verified=fleet_verdict,
            stats=Stats(
                planning_ms=self.planning_s * 1000.0,
                expanded=self.expanded,
                replans=max(0, len(self.intervals) - 1),
            ),
            planner=self.world.planner_name,
            message=self.message(status),
            agents=agents,
            sum_of_costs=sum(arrived),
            makespan=max(arrived) if arrived else None,
        )

    def agent_result(self, agent: _Agent, verdict: Verified) -> AgentResult:
        return AgentResult.model_construct(
            id=agent.id,
            status=agent.status or "time_limit",
            arrival_time=agent.arrival,
            path_length=path_length(cells_array(agent.trajectory)),
            trajectory=agent.trajectory,
            goal=agent.here if agent.status == "reached" else None,
            verified=verdict,
        )

    def message(self, status: Status) -> str | None:
        if status == "reached":
            return None
        counts: dict[str, int] = {}
        for agent in self.agents:
            if agent.status != "reached":
                key = agent.status or "time_limit"
                counts[key] = counts.get(key, 0) + 1
        words = {
            "no_path": "found no safe path",
            "collision": "were reached by a surprise hazard",
            "time_limit": "did not arrive by max_time or the planner's limit",
        }
        parts = [f"{n} of {len(self.agents)} agents {words[k]}" for k, n in counts.items()]
        text = "; ".join(parts)
        return f"{text} ({self.cut_message})" if self.cut_message else text


def first_hit(segment: list[Cell], truth: IntArray, t0: int, corner_cutting: bool) -> int | None:
    """The first k >= 1 at which moving along ``segment`` (its cell k at t0 + k) meets the
    truth: the cell stood on, or a unit diagonal's side cells (SPEC section 3)."""
    if len(segment) < 2:
        return None
    pairs = checked_pairs(segment, corner_cutting)
    later = pairs.time > 0  # the cell at t0 was checked when the agent got there
    occupied = truth[pairs.y[later], pairs.x[later]] <= pairs.time[later] + t0
    if not occupied.any():
        return None
    return int(pairs.time[later][int(np.argmax(occupied))])


def fleet_status(statuses: list[Status]) -> Status:
    """``reached`` only when every agent arrived; else the gravest: collision, time_limit,
    no_path."""
    for worst in ("collision", "time_limit", "no_path"):
        if worst in statuses:
            return worst
    return "reached"


def outcome_problem(outcome: object, problem: MultiProblem) -> str | None:
    """What is wrong with a planner's outcome, in words, or None: one plan per agent, each
    starting on the agent's cell and moving by the robot's moves or waiting, over grid cells,
    a reached one ending on one of the agent's goals at its arrival time."""
    if not isinstance(outcome, MultiOutcome):
        return f"propose_all() returned {type(outcome).__name__}, expected a MultiOutcome"
    if len(outcome.plans) != len(problem.starts):
        return f"{len(outcome.plans)} plans for {len(problem.starts)} agents"
    space = problem.space
    allowed = {0, *space.steps}
    for k, plan in enumerate(outcome.plans):
        path = plan.path
        if not path or path[0] != problem.starts[k]:
            return f"plan {k} does not start on the agent's cell"
        if any(not space.inside(space.xy(c)) for c in path):
            return f"plan {k} leaves the grid"
        if any(b - a not in allowed for a, b in itertools.pairwise(path)):
            return f"plan {k} makes a move that is not one of the robot's"
        if plan.status == "reached" and (
            path[-1] not in problem.goals[k] or plan.arrival != problem.t0 + len(path) - 1
        ):
            return f"plan {k} is reached but does not end on a goal at its arrival time"
    return None


def run_fleet(
    world: World,
    *,
    deadline: float | None = None,
    on_interval: FleetIntervalCallback | None = None,
) -> Result:
    """Simulate a fleet's scenario to its end (SPEC section 11)."""
    return _FleetRun(world, deadline, on_interval).run()

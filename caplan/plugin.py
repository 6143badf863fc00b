"""What a plugin implements: the three kinds of caplan plugin and the data they are given.

A plugin is a class. It declares ``name``, a one-line ``description`` and ``Params``, a pydantic
model of its parameters; caplan validates the parameters written in the scenario into ``Params``
and builds the plugin with them, so ``self.params`` is always valid. Register the class under one of
the entry-point groups in ``GROUPS``::

    [project.entry-points."caplan.heuristics"]
    diagonal2 = "my_package.heuristics:Diagonal2"

A minimal heuristic (estimates are the planner's own cost to the goal; ``dx``, ``dy`` are the
absolute column and row differences, as float arrays)::

    import numpy as np
    from caplan.plugin import HeuristicPlugin

    class Diagonal2(HeuristicPlugin):
        name = "diagonal2"
        description = "Half the Chebyshev distance: admissible for length and steps alike."

        def estimate(self, dx, dy):
            return 0.5 * np.maximum(dx, dy)
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict

from caplan.errors import BrokenPluginError, CaplanError, ScenarioError
from caplan.search import (
    KernelHeuristic,
    Moves,
    PaddedGrid,
    SearchOutcome,
    search_cells,
    search_labels,
)

if TYPE_CHECKING:  # the fleet planners' types; importing them would load their kernels
    from caplan.multi.problem import MultiOutcome, MultiProblem

__all__ = [
    "API_VERSION",
    "GROUPS",
    "CostKind",
    "FleetOrder",
    "HeuristicPlugin",
    "KernelForm",
    "MultiPlannerPlugin",
    "MultiSituation",
    "NeighborhoodPlugin",
    "NoParams",
    "ObstacleView",
    "PlannerPlugin",
    "PlannerSetup",
    "Plugin",
    "Proposal",
    "Situation",
    "StepContext",
    "StepDecision",
    "StepPolicyPlugin",
    "check_planner_kind",
    "move_offsets",
    "offset_lengths",
    "plugin_call",
    "step_context",
    "step_decision_problem",
]

API_VERSION = 1
"""The plugin API this caplan speaks; a plugin declaring another ``api_version`` is refused."""

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]
CostKind = Literal["length", "steps"]
"""What a planner minimises, so what its heuristic must not overestimate: path length or steps."""


class NoParams(BaseModel):
    """The parameters of a plugin that takes none."""

    model_config = ConfigDict(extra="forbid")


class Plugin:
    """Common base: name, description, parameters."""

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    Params: ClassVar[type[BaseModel]] = NoParams
    api_version: ClassVar[int] = API_VERSION
    kind: ClassVar[str] = ""

    def __init__(self, params: BaseModel | None = None) -> None:
        self.params: Any = params if params is not None else self.Params()


class NeighborhoodPlugin(Plugin):
    """A neighbourhood: a set of ``(dx, dy)`` offsets, used for obstacle spread and robot moves."""

    kind = "neighborhood"
    pure_offsets: ClassVar[bool] = False
    """Declare True when ``offsets()`` depends on the parameters alone: caplan then computes it
    once per distinct parameters instead of once per obstacle and request."""

    def offsets(self) -> IntArray:
        """An ``(n, 2)`` int array of ``(dx, dy)``, no ``(0, 0)``, no repeats."""
        raise NotImplementedError

    def distance_through_walls(self, seeds: BoolGrid) -> IntArray | None:
        """Optional fast path: steps from the nearest seed to every cell, walls ignored.

        Return ``None`` (the default) to let caplan run its breadth-first search over
        ``offsets()``; the contract checks hold any override equal to that search.
        """
        return None


@dataclass(frozen=True, slots=True)
class KernelForm:
    """A heuristic that is exactly ``weight`` times a norm the search kernels know.

    ``norm`` is one of ``caplan.search.KERNEL_NORMS`` (octile, euclidean, chebyshev, manhattan,
    zero). The search then computes the estimate inside the compiled loop, with no per-goal
    array over the grid; ``caplan.testing.check_heuristic`` holds ``estimate`` equal to it.
    """

    norm: str
    weight: float = 1.0


class HeuristicPlugin(Plugin):
    """An estimate of the planner's cost from a cell to the goal."""

    kind = "heuristic"

    def kernel_form(self) -> KernelForm | None:
        """Declare the estimate as a weighted built-in norm to take the fast path (default: no)."""
        return None

    def estimate(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        """Estimated cost for absolute differences ``dx`` (columns) and ``dy`` (rows)."""
        raise NotImplementedError

    def admissibility_factor(self, offsets: IntArray, costs: FloatArray) -> float:
        """How far the estimate can overshoot: ``max(estimate(move) / cost(move))`` over moves.

        For an estimate that obeys the triangle inequality (every norm does) a factor <= 1 means
        admissible for any grid: a path's cost is the sum of its moves' costs, each at least the
        estimate of that move. Override for estimates that are not subadditive.
        """
        dx = np.abs(offsets[:, 0]).astype(np.float64)
        dy = np.abs(offsets[:, 1]).astype(np.float64)
        est = np.asarray(self.estimate(dx, dy), dtype=np.float64)
        return float(np.max(est / costs)) if len(costs) else 0.0


def _ring_reach(offsets: IntArray) -> float:
    """The longest offset (Euclidean); obstacles of one neighbourhood share one offsets array."""
    known = _REACH.get(id(offsets))
    if known is not None and known[0] is offsets:
        return known[1]
    reach = float(np.max(np.hypot(offsets[:, 0], offsets[:, 1])))
    if len(_REACH) > 256:
        _REACH.clear()
    _REACH[id(offsets)] = (offsets, reach)
    return reach


_REACH: dict[int, tuple[IntArray, float]] = {}


@dataclass(frozen=True, slots=True)
class ObstacleView:
    """What a step policy knows of one obstacle."""

    id: str
    seed: IntArray  # (n, 2) of (x, y)
    rate: Fraction
    offsets: IntArray
    appears_at: int
    max_extent: int | None
    centroid: tuple[float, float] = field(init=False)
    seed_radius: float = field(init=False)
    ring_reach: float = field(init=False)

    def __post_init__(self) -> None:
        if len(self.seed) == 1:  # the common single-cell seed, without array reductions
            cx, cy = float(self.seed[0, 0]), float(self.seed[0, 1])
            radius = 0.0
        else:
            seed = self.seed.astype(np.float64)
            cx, cy = float(seed[:, 0].mean()), float(seed[:, 1].mean())
            radius = float(np.max(np.hypot(seed[:, 0] - cx, seed[:, 1] - cy)))
        object.__setattr__(self, "centroid", (cx, cy))
        object.__setattr__(self, "seed_radius", radius)
        object.__setattr__(self, "ring_reach", _ring_reach(self.offsets))

    def rings(self, t: int) -> int:
        """Neighbourhood steps grown by time ``t`` (``-1`` before it appears)."""
        if t < self.appears_at:
            return -1
        # floor(r * (t - a)) in integers: r = p / q (Fraction arithmetic is slow in a hot loop).
        grown = (self.rate.numerator * (t - self.appears_at)) // self.rate.denominator
        return grown if self.max_extent is None else min(grown, self.max_extent)

    def radius(self, t: int) -> float:
        """A disc around the centroid that holds the obstacle at ``t`` (Euclidean, cells)."""
        return self.seed_radius + max(self.rings(t), 0) * self.ring_reach

    def still_growing(self, t: int) -> bool:
        return self.max_extent is None or self.rings(t) < self.max_extent


@dataclass(frozen=True, slots=True)
class StepContext:
    """The world as the planner knows it at a replanning time."""

    time: int
    position: tuple[int, int]
    goal: tuple[int, int]
    path: IntArray  # (n, 2): the robot's current plan, from its position on
    obstacles: tuple[ObstacleView, ...]
    occupancy: IntArray  # the known occupancy time T, (height, width); read only
    hazard_occupancy: IntArray | None  # T from hazard rasters alone, if any
    robot_offsets: IntArray
    max_time: int


@dataclass(frozen=True, slots=True)
class StepDecision:
    """A step policy's answer: Ts >= 1 and the obstacles it took into account."""

    steps: int
    considered: tuple[str, ...] = ()


class StepPolicyPlugin(Plugin):
    """Chooses Ts, how far ahead the adaptive planner predicts and how long it executes."""

    kind = "step_policy"

    def choose(self, ctx: StepContext) -> StepDecision:
        raise NotImplementedError


def step_decision_problem(answer: object, known_ids: set[str]) -> tuple[str, str] | None:
    """What is wrong with a step policy's answer - (the rule it breaks, in words) - or None."""
    steps, considered = _decision_parts(answer)
    if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
        return "steps >= 1", (
            f"choose() returned {answer!r}; expected a StepDecision (or int) with steps an int >= 1"
        )
    unknown = [c for c in considered if c not in known_ids]
    if unknown:
        return "considered", f"considered names {unknown!r}, which are not obstacles of the context"
    return None


def _decision_parts(answer: object) -> tuple[object, tuple[str, ...]]:
    if isinstance(answer, StepDecision):
        return answer.steps, tuple(str(c) for c in answer.considered)
    return answer, ()


@dataclass(frozen=True, slots=True)
class Proposal:
    """A planner's answer at a replanning time.

    ``path`` holds the positions at t, t+1, ... from the robot's position (a repeated cell is a
    wait), or None when there is no safe path. The engine executes up to ``step`` of its moves
    (fewer when the goal is reached or an event comes first), then asks again.
    """

    path: IntArray | None
    step: int
    horizon: int  # the time whose map the search treated as frozen (the arrival for exact ones)
    considered: tuple[str, ...] = ()  # the obstacles the answer took into account
    expanded: int = 0  # search nodes expanded
    time_cut: bool = False  # the search gave up beyond max_time: time_limit rather than no_path
    policy_step: int | None = None  # the step policy's own Ts, where there is one

    @classmethod
    def whole(cls, outcome: SearchOutcome, situation: Situation) -> Proposal:
        """Execute all of a search's path (the exact planners: replan only at events)."""
        step = 0 if outcome.path is None else len(outcome.path) - 1
        return cls(
            outcome.path,
            step,
            situation.time + step,
            tuple(o.id for o in situation.obstacles),
            outcome.expanded,
            outcome.time_cut,
        )


@dataclass(frozen=True)
class Situation:
    """What a planner sees at a replanning time: the world as known then, and the robot in it.

    The arrays are shared with the engine: read them, never write them. The ``search_*``
    methods run caplan's own searches on this situation (its padded grid, its heuristic, its
    deadline), so a planner built on them is as fast as the built-in ones.
    """

    time: int
    position: tuple[int, int]
    goal: tuple[int, int]
    field: IntArray  # the known occupancy time T (height, width)
    grid: PaddedGrid  # the same field padded for the searches, built once per version of it
    moves: Moves
    heuristic: FloatArray | KernelHeuristic  # for this goal, admissible for the planner's cost
    obstacles: tuple[ObstacleView, ...]  # the obstacles known now
    hazard_field: IntArray | None  # T of the hazard rasters alone, if any
    previous_plan: IntArray | None  # the unexecuted rest of the last proposal (None: none)
    max_time: int
    deadline: float | None  # a time.monotonic() value; the searches raise PlanningTimeout past it

    def search_frozen(self, horizon: int) -> SearchOutcome:
        """Shortest path on the map predicted at ``horizon`` (cells with T > horizon open)."""
        return search_cells(
            self.grid, self.moves, self.heuristic, self.position, self.goal,
            flowing=False, horizon=horizon, t0=self.time, max_time=self.max_time,
            deadline=self.deadline,
        )  # fmt: skip

    def search_earliest(self) -> SearchOutcome:
        """Earliest safe arrival through time (ties: shorter), by ``max_time``."""
        return search_cells(
            self.grid, self.moves, self.heuristic, self.position, self.goal,
            flowing=True, t0=self.time, max_time=self.max_time, deadline=self.deadline,
        )  # fmt: skip

    def search_shortest(self) -> SearchOutcome:
        """Least path length through time, entering cells only while they are free."""
        return search_labels(
            self.grid, self.moves, self.heuristic, self.position, self.goal,
            t0=self.time, max_time=self.max_time, deadline=self.deadline,
        )  # fmt: skip


def move_offsets(moves: Moves) -> IntArray:
    """``moves.offsets`` (n, 2), read only, built once per ``Moves`` rather than at every call
    (a plan keeps one ``Moves``; each replan asks for its offsets again)."""
    known = _MOVE_OFFSETS.get(id(moves))
    if known is not None and known[0] is moves:
        return known[1]
    offsets = moves.offsets
    offsets.setflags(write=False)
    if len(_MOVE_OFFSETS) > 256:
        _MOVE_OFFSETS.clear()
    _MOVE_OFFSETS[id(moves)] = (moves, offsets)
    return offsets


_MOVE_OFFSETS: dict[int, tuple[Moves, IntArray]] = {}


def step_context(situation: Situation, path: IntArray) -> StepContext:
    """The step policy's view of ``situation`` with the robot's current plan ``path``."""
    return StepContext(
        time=situation.time,
        position=situation.position,
        goal=situation.goal,
        path=path,
        obstacles=situation.obstacles,
        occupancy=situation.field,
        hazard_occupancy=situation.hazard_field,
        robot_offsets=move_offsets(situation.moves).copy(),  # the policy's own, as before
        max_time=situation.max_time,
    )


@dataclass(frozen=True)
class PlannerSetup:
    """What a planner may use once, when a plan starts (``PlannerPlugin.setup``)."""

    step_policy: Callable[[], StepPolicyPlugin]  # builds the scenario's planner.step_policy
    moves: Moves
    max_time: int


class PlannerPlugin(Plugin):
    """A planner: proposes the robot's next moves from what it knows; the engine runs it.

    The engine calls ``setup`` once, then ``propose`` at t = 0 and again whenever the moves it
    proposed are used up, an event arrives or the goal moves. A proposal's path is checked when
    it is used (it starts at the robot, each move is one of the robot's or a wait) and executed
    through the true world; every result is verified independently of the planner.
    """

    kind = "planner"
    cost: ClassVar[CostKind] = "length"
    """What the planner minimises: its default heuristic is the tightest admissible for this."""

    def setup(self, setup: PlannerSetup) -> None:
        """Once per plan, before the first proposal (build helpers, e.g. a step policy)."""

    def propose(self, situation: Situation) -> Proposal:
        raise NotImplementedError


FleetOrder = Literal["given", "far_first"]


@dataclass(frozen=True)
class MultiSituation:
    """What a planner for many agents is given at each replanning time (SPEC section 11).

    ``problem`` holds the agents still moving, each from where it stands at ``time`` (its
    ``t0``), on the planning field known then (T_q - m, surprises so far included), with the
    agents that already stopped reserved (``problem.reserved``: with ``stay`` the arrived ones
    on their goals for ever, and any agent left without a path on its cell). ``agents`` gives
    each planned agent's position in the scenario's list and ``ids`` its id.
    """

    time: int
    problem: MultiProblem
    agents: tuple[int, ...]
    ids: tuple[str, ...]
    order: FleetOrder  # multi.order
    max_expansions: int | None  # limits.max_expansions
    deadline: float | None  # a time.monotonic() value


class MultiPlannerPlugin(PlannerPlugin):
    """A planner for many agents: plans every moving agent at once (``propose_all``).

    The engine runs a fleet with it when the scenario gives ``agents`` (and refuses it
    without them); a planner of this kind is chosen by what it is, never by its name. Its
    outcome holds one plan per agent of ``situation.problem``, in that order, each starting on
    the agent's cell at ``situation.time``; the engine checks the plans, executes them through
    the true world up to the next surprise, and verifies the whole run independently.
    """

    cost = "steps"

    def propose_all(self, situation: MultiSituation) -> MultiOutcome:
        raise NotImplementedError

    def propose(self, situation: Situation) -> Proposal:
        raise CaplanError(
            f"planner {self.name!r} plans many agents: give the scenario agents", field="planner"
        )


def check_planner_kind(planner: PlannerPlugin, name: str, *, agents: bool) -> None:
    """A planner for many agents takes agents, any other one robot: told apart by what the
    planner is (``MultiPlannerPlugin``), never by its name."""
    many = isinstance(planner, MultiPlannerPlugin)
    if many and not agents:
        raise ScenarioError(
            f"planner {name!r} plans many agents; give the scenario agents (or choose a "
            "single-robot planner)",
            field="planner.name",
        )
    if not many and agents:
        raise ScenarioError(
            f"planner {name!r} plans one robot; with agents choose a planner for many agents "
            "(see caplan plugins), or leave planner.name unset",
            field="planner.name",
        )


GROUPS: dict[str, type[Plugin]] = {
    "caplan.neighborhoods": NeighborhoodPlugin,
    "caplan.heuristics": HeuristicPlugin,
    "caplan.step_policies": StepPolicyPlugin,
    "caplan.planners": PlannerPlugin,
}
"""Entry-point group -> the base class its plugins derive from."""


def offset_lengths(offsets: IntArray) -> FloatArray:
    """Euclidean length of each move."""
    return np.hypot(offsets[:, 0], offsets[:, 1]).astype(np.float64)


@contextmanager
def plugin_call(plugin: Plugin, method: str, *, field: str | None = None) -> Iterator[None]:
    """Run a plugin's method; anything it raises becomes a ``BrokenPluginError`` naming it.

    Foreign code failing at run time must read as that plugin's fault, with its name and module,
    never as an internal error of caplan (or a 500 from the service).
    """
    try:
        yield
    except CaplanError:
        raise
    except Exception as exc:
        who = plugin.name or type(plugin).__name__
        raise BrokenPluginError(
            f"{plugin.kind or 'plugin'} plugin {who!r} ({type(plugin).__module__}) failed in "
            f"{method}(): {type(exc).__name__}: {exc}",
            field=field,
        ) from exc

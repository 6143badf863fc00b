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

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict

from caplan.errors import BrokenPluginError, CaplanError

__all__ = [
    "API_VERSION",
    "GROUPS",
    "HeuristicPlugin",
    "NeighborhoodPlugin",
    "NoParams",
    "ObstacleView",
    "Plugin",
    "StepContext",
    "StepDecision",
    "StepPolicyPlugin",
    "offset_lengths",
    "plugin_call",
]

API_VERSION = 1
"""The plugin API this caplan speaks; a plugin declaring another ``api_version`` is refused."""

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]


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

    def offsets(self) -> IntArray:
        """An ``(n, 2)`` int array of ``(dx, dy)``, no ``(0, 0)``, no repeats."""
        raise NotImplementedError

    def distance_through_walls(self, seeds: BoolGrid) -> IntArray | None:
        """Optional fast path: steps from the nearest seed to every cell, walls ignored.

        Return ``None`` (the default) to let caplan run its breadth-first search over
        ``offsets()``; the contract checks hold any override equal to that search.
        """
        return None


class HeuristicPlugin(Plugin):
    """An estimate of the planner's cost from a cell to the goal."""

    kind = "heuristic"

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
        seed = self.seed.astype(np.float64)
        cx, cy = float(seed[:, 0].mean()), float(seed[:, 1].mean())
        object.__setattr__(self, "centroid", (cx, cy))
        radius = float(np.max(np.hypot(seed[:, 0] - cx, seed[:, 1] - cy)))
        object.__setattr__(self, "seed_radius", radius)
        reach = float(np.max(np.hypot(self.offsets[:, 0], self.offsets[:, 1])))
        object.__setattr__(self, "ring_reach", reach)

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


GROUPS: dict[str, type[Plugin]] = {
    "caplan.neighborhoods": NeighborhoodPlugin,
    "caplan.heuristics": HeuristicPlugin,
    "caplan.step_policies": StepPolicyPlugin,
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

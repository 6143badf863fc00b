"""Contract checks for plugin authors: call them from your own tests.

Each check builds the plugin the way caplan does (parameters validated into ``Params``), runs it
on small random cases and raises ``ContractError`` - an ``AssertionError``, so pytest shows it as
a plain test failure - naming the plugin, the check and the case that failed::

    from caplan.testing import check_heuristic

    def test_contract():
        check_heuristic(MyHeuristic, robot="moore", cost="length")

``caplan plugins --check`` runs the same checks on every installed plugin. ``registry_with`` puts
plugin classes into a registry without installing them, to try them in ``caplan.plan`` at once.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from pydantic import ValidationError
from scipy import sparse
from scipy.sparse import csgraph

from caplan.field import NEVER, bfs_steps
from caplan.plugin import (
    GROUPS,
    HeuristicPlugin,
    NeighborhoodPlugin,
    PlannerPlugin,
    Plugin,
    StepContext,
    StepDecision,
    StepPolicyPlugin,
    offset_lengths,
    step_context,
    step_decision_problem,
)
from caplan.registry import (
    LoadedPlugin,
    PluginEntry,
    Registry,
    check_plugin_class,
    default_registry,
)

__all__ = [
    "ContractError",
    "NotAdmissibleError",
    "check_declaration",
    "check_heuristic",
    "check_neighborhood",
    "check_planner",
    "check_plugin",
    "check_step_policy",
    "example_params",
    "group_of",
    "registry_with",
]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]
CostKind = Literal["length", "steps"]
Params = Mapping[str, Any] | None

LOCAL_DISTRIBUTION = "<local>"
_TOLERANCE = 1e-9


class ContractError(AssertionError):
    """A plugin broke its contract: ``plugin``, ``check`` and ``case`` say where."""

    def __init__(self, plugin: type[Plugin], check: str, case: str, detail: str) -> None:
        self.plugin = plugin
        self.check = check
        self.case = case
        self.detail = detail
        super().__init__(f"plugin {_label(plugin)} fails check {check!r} ({case}): {detail}")


class NotAdmissibleError(ContractError):
    """A heuristic's own ``admissibility_factor`` is above 1 for the robot and cost checked."""

    def __init__(
        self, plugin: type[Plugin], check: str, case: str, detail: str, factor: float
    ) -> None:
        super().__init__(plugin, check, case, detail)
        self.factor = factor


def _label(cls: type[Plugin]) -> str:
    return f"{cls.name or '?'!r} ({cls.__module__}.{cls.__qualname__})"


def group_of(plugin_cls: type[Plugin]) -> str:
    """The entry-point group a plugin class belongs in, from its base class."""
    for group, base in GROUPS.items():
        if isinstance(plugin_cls, type) and issubclass(plugin_cls, base):
            return group
    raise TypeError(
        f"{plugin_cls!r} derives from none of {', '.join(b.__name__ for b in GROUPS.values())}"
    )


def check_declaration(plugin_cls: type[Plugin]) -> None:
    """What the registry checks at load time: base class, name, description, Params, API version."""
    group = group_of(plugin_cls)
    if not plugin_cls.name:
        raise ContractError(plugin_cls, "declaration", "class attributes", "`name` is empty")
    problem = check_plugin_class(plugin_cls, group, plugin_cls.name)
    if problem is not None:
        raise ContractError(plugin_cls, "declaration", "class attributes", problem)


def example_params(plugin_cls: type[Plugin]) -> list[dict[str, Any]]:
    """Parameter sets to check with: the ``examples`` of its Params schema, else the defaults.

    Declare examples with ``model_config = ConfigDict(json_schema_extra={"examples": [...]})``;
    a plugin whose parameters have no defaults and no examples gives ``[]``.
    """
    schema = plugin_cls.Params.model_json_schema()
    examples = schema.get("examples")
    if isinstance(examples, list) and examples and all(isinstance(e, dict) for e in examples):
        return [dict(e) for e in examples]
    try:
        plugin_cls.Params.model_validate({})
    except ValidationError:
        return []
    return [{}]


def _build(plugin_cls: type[Plugin], params: Params) -> Any:
    check_declaration(plugin_cls)
    try:
        validated = plugin_cls.Params.model_validate(dict(params or {}))
    except ValidationError as exc:
        raise ContractError(
            plugin_cls,
            "params",
            f"params={dict(params or {})!r}",
            f"Params rejected them: {exc.errors(include_url=False)[0]['msg']}",
        ) from None
    try:
        return plugin_cls(validated)
    except Exception as exc:
        raise ContractError(
            plugin_cls,
            "params",
            f"params={dict(params or {})!r}",
            f"the constructor raised {type(exc).__name__}: {exc}",
        ) from None


def _random_seeds(rng: np.random.Generator, shape: tuple[int, int]) -> BoolGrid:
    seeds = rng.random(shape) < rng.uniform(0.0, 0.15)
    seeds[rng.integers(shape[0]), rng.integers(shape[1])] = True
    return seeds


_SHAPES: tuple[tuple[int, int], ...] = (
    (1, 1),
    (1, 9),
    (7, 1),
    (9, 13),
    (16, 16),
    (5, 21),
    (23, 6),
    (12, 12),
)


def check_neighborhood(
    plugin_cls: type[NeighborhoodPlugin], params: Params = None, *, cases: int = 8, seed: int = 0
) -> IntArray:
    """Offsets are an ``(n, 2)`` int array, never ``(0, 0)``, no repeats, the same at every call;
    any ``distance_through_walls`` override equals ``caplan.field.bfs_steps`` over the offsets.

    Returns the offsets.
    """
    plugin = _build(plugin_cls, params)
    case = f"params={dict(params or {})!r}"
    raw = plugin.offsets()
    if not isinstance(raw, np.ndarray):
        raise ContractError(
            plugin_cls,
            "offsets type",
            case,
            f"offsets() returned {type(raw).__name__}, expected a numpy array",
        )
    if raw.dtype.kind not in "iu":
        raise ContractError(
            plugin_cls,
            "offsets dtype",
            case,
            f"dtype is {raw.dtype}, expected an integer dtype (int64)",
        )
    if raw.ndim != 2 or raw.shape[1] != 2 or raw.shape[0] == 0:
        raise ContractError(
            plugin_cls, "offsets shape", case, f"shape is {raw.shape}, expected (n, 2) with n >= 1"
        )
    offsets = raw.astype(np.int64)
    zero = np.flatnonzero((offsets[:, 0] == 0) & (offsets[:, 1] == 0))
    if zero.size:
        raise ContractError(
            plugin_cls, "no (0, 0)", case, f"row {zero[0]} is [0, 0]; a step must move"
        )
    unique, counts = np.unique(offsets, axis=0, return_counts=True)
    if np.any(counts > 1):
        dup = unique[np.argmax(counts > 1)]
        raise ContractError(
            plugin_cls,
            "no duplicates",
            case,
            f"offset [{dup[0]}, {dup[1]}] is listed {counts.max()} times",
        )
    for again in (plugin.offsets(), _build(plugin_cls, params).offsets()):
        if not np.array_equal(np.asarray(again), raw):
            raise ContractError(
                plugin_cls,
                "deterministic",
                case,
                "offsets() gave a different answer on a second call",
            )
    rng = np.random.default_rng(seed)
    for i in range(cases):
        shape = _SHAPES[i % len(_SHAPES)]
        seeds = _random_seeds(rng, shape)
        fast = plugin.distance_through_walls(seeds.copy())
        if fast is None:
            continue
        where = f"{case}, random grid {i} of shape {shape}, seed={seed}"
        got = np.asarray(fast)
        if got.shape != shape or got.dtype.kind not in "iu":
            raise ContractError(
                plugin_cls,
                "distance_through_walls",
                where,
                f"returned shape {got.shape} dtype {got.dtype}, expected {shape} ints",
            )
        want = bfs_steps(seeds, offsets)
        got = np.where(got >= NEVER, NEVER, got.astype(np.int64))
        bad = np.argwhere(got != want)
        if bad.size:
            y, x = bad[0]
            raise ContractError(
                plugin_cls,
                "distance_through_walls",
                where,
                f"cell [{x}, {y}] is {got[y, x]} steps, bfs_steps over offsets() says {want[y, x]}",
            )
    return offsets


def _robot_offsets(robot: str | Mapping[str, Any] | IntArray, registry: Registry) -> IntArray:
    if isinstance(robot, np.ndarray):
        return robot.astype(np.int64).reshape(-1, 2)
    spec: dict[str, Any] = {"name": robot} if isinstance(robot, str) else dict(robot)
    name = str(spec.pop("name"))
    hood = registry.build("caplan.neighborhoods", name, spec, field="robot.neighborhood")
    assert isinstance(hood, NeighborhoodPlugin)
    return np.asarray(hood.offsets(), dtype=np.int64)


def _cost_to_goal(
    free: BoolGrid, offsets: IntArray, costs: FloatArray, goal: tuple[int, int]
) -> FloatArray:
    """Least cost from every cell to ``goal`` over the robot's moves (corner rule ignored, so a
    lower bound of what caplan's planners can do: a heuristic under it is under theirs too)."""
    height, width = free.shape
    index = np.arange(height * width).reshape(height, width)
    rows: list[IntArray] = []
    cols: list[IntArray] = []
    vals: list[FloatArray] = []
    ys, xs = np.nonzero(free)
    for (dx, dy), cost in zip(offsets, costs, strict=True):
        nx, ny = xs + dx, ys + dy
        ok = (nx >= 0) & (nx < width) & (ny >= 0) & (ny < height)
        ok[ok] &= free[ny[ok], nx[ok]]
        # Reversed edges: a search from the goal over them gives the cost *to* the goal.
        rows.append(index[ny[ok], nx[ok]])
        cols.append(index[ys[ok], xs[ok]])
        vals.append(np.full(int(ok.sum()), cost))
    n = height * width
    graph = sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )
    dist = csgraph.dijkstra(graph, directed=True, indices=index[goal[1], goal[0]])
    return np.asarray(dist, dtype=np.float64).reshape(height, width)


def _estimate(
    plugin: HeuristicPlugin, plugin_cls: type[Plugin], dx: FloatArray, dy: FloatArray, case: str
) -> FloatArray:
    out = np.asarray(plugin.estimate(dx, dy))
    if out.shape != dx.shape:
        raise ContractError(
            plugin_cls,
            "estimate shape",
            case,
            f"estimate(dx, dy) gave shape {out.shape} for inputs of shape {dx.shape}",
        )
    if out.dtype.kind not in "fiu":
        raise ContractError(plugin_cls, "estimate dtype", case, f"dtype {out.dtype} is not numeric")
    est = out.astype(np.float64)
    if not np.all(np.isfinite(est)) or np.any(est < 0):
        raise ContractError(
            plugin_cls,
            "estimate finite",
            case,
            "estimates must be finite and >= 0 (got NaN, inf or a negative value)",
        )
    return est


def check_heuristic(
    plugin_cls: type[HeuristicPlugin],
    params: Params = None,
    *,
    robot: str | Mapping[str, Any] | IntArray = "moore",
    cost: CostKind = "length",
    cases: int = 8,
    seed: int = 0,
    registry: Registry | None = None,
) -> float:
    """Admissible and consistent for ``robot`` (a neighbourhood spec or an offsets array) and
    ``cost`` ("length": Euclidean move lengths; "steps": 1 a move), against true costs computed by
    Dijkstra on random walled grids; ``admissibility_factor`` must agree (<= 1). Deterministic.

    Returns the admissibility factor. Raises ``NotAdmissibleError`` (a ``ContractError``) when
    the factor itself is above 1 - the plugin is honest, just not for this robot and cost - and a
    plain ``ContractError`` when the factor claims admissibility that the grids disprove.
    """
    registry = registry or default_registry()
    plugin = _build(plugin_cls, params)
    offsets = _robot_offsets(robot, registry)
    costs = offset_lengths(offsets) if cost == "length" else np.ones(len(offsets))
    label = robot if not isinstance(robot, np.ndarray) else f"offsets {offsets.tolist()}"
    base = f"robot={label!r}, cost={cost!r}, params={dict(params or {})!r}"
    _check_kernel_form(plugin_cls, plugin, base)
    factor = float(plugin.admissibility_factor(offsets, costs))
    if not np.isfinite(factor) or factor > 1.0 + _TOLERANCE:
        raise NotAdmissibleError(
            plugin_cls,
            "admissible",
            base,
            f"admissibility_factor is {factor:.6g} > 1: caplan refuses it for "
            "this robot unless planner.allow_inadmissible is true",
            factor,
        )
    rng = np.random.default_rng(seed)
    for i in range(cases):
        height, width = _SHAPES[(i + 3) % len(_SHAPES)]
        free = rng.random((height, width)) >= rng.uniform(0.0, 0.3)
        gy, gx = rng.integers(height), rng.integers(width)
        free[gy, gx] = True
        case = f"{base}, random grid {i} ({width}x{height}, goal [{gx}, {gy}], seed={seed})"
        ys, xs = np.indices((height, width), dtype=np.float64)
        dx, dy = np.abs(xs - gx), np.abs(ys - gy)
        est = _estimate(plugin, plugin_cls, dx, dy, case)
        again = _estimate(_build(plugin_cls, params), plugin_cls, dx.copy(), dy.copy(), case)
        if not np.array_equal(est, again):
            raise ContractError(
                plugin_cls, "deterministic", case, "two calls gave different estimates"
            )
        true = _cost_to_goal(free, offsets, costs, (int(gx), int(gy)))
        over = free & np.isfinite(true) & (est > true + _TOLERANCE)
        if over.any():
            y, x = np.argwhere(over)[0]
            raise ContractError(
                plugin_cls,
                "admissibility_factor",
                case,
                f"estimate {est[y, x]:.6g} at [{x}, {y}] exceeds the true cost "
                f"{true[y, x]:.6g}, yet admissibility_factor says {factor:.6g} (<= 1: admissible)",
            )
        # Consistency: h(p) <= cost(p -> q) + h(q) on every move, which caplan's A* (a closed
        # set, no reopening) needs to return least-cost paths.
        for (ox, oy), c in zip(offsets, costs, strict=True):
            qx, qy = xs + ox, ys + oy
            inside = (qx >= 0) & (qx < width) & (qy >= 0) & (qy < height)
            hq = np.full(est.shape, np.inf)
            hq[inside] = est[qy[inside].astype(int), qx[inside].astype(int)]
            bad = inside & (est > c + hq + _TOLERANCE)
            if bad.any():
                y, x = np.argwhere(bad)[0]
                raise ContractError(
                    plugin_cls,
                    "consistent",
                    case,
                    f"h([{x}, {y}]) = {est[y, x]:.6g} > cost {c:.6g} of move "
                    f"[{ox}, {oy}] + h of the cell it reaches ({hq[y, x]:.6g})",
                )
    return factor


_NORMS: dict[str, Callable[[FloatArray, FloatArray], FloatArray]] = {
    "octile": lambda dx, dy: dx + dy + (np.sqrt(2.0) - 2.0) * np.minimum(dx, dy),
    "euclidean": np.hypot,
    "chebyshev": np.maximum,
    "manhattan": lambda dx, dy: dx + dy,
    "zero": lambda dx, dy: np.zeros_like(dx),
}


def _check_kernel_form(plugin_cls: type[Plugin], plugin: HeuristicPlugin, case: str) -> None:
    """A declared ``kernel_form`` is a promise: the kernels will compute that norm instead."""
    form = plugin.kernel_form()
    if form is None:
        return
    norm = _NORMS.get(form.norm)
    if norm is None:
        raise ContractError(
            plugin_cls, "kernel_form", case,
            f"norm {form.norm!r} is not one the kernels know ({', '.join(_NORMS)})",
        )  # fmt: skip
    dy, dx = np.indices((21, 21), dtype=np.float64).reshape(2, -1)
    expect = form.weight * norm(dx, dy)
    got = np.asarray(plugin.estimate(dx, dy), dtype=np.float64)
    if got.shape != expect.shape or not np.allclose(got, expect, rtol=1e-9, atol=1e-9):
        raise ContractError(
            plugin_cls, "kernel_form", case,
            f"estimate() differs from {form.weight} x {form.norm}, which kernel_form declares",
        )  # fmt: skip


def _random_scenario(rng: np.random.Generator) -> dict[str, Any]:
    width, height = int(rng.integers(6, 20)), int(rng.integers(6, 20))
    walls = rng.random((height, width)) < 0.12
    free = np.argwhere(~walls)
    picks = rng.choice(len(free), size=min(len(free), 6), replace=False)
    (sy, sx), (gy, gx), *seeds = (tuple(int(v) for v in free[p]) for p in picks)
    obstacles = []
    for k, (oy, ox) in enumerate(seeds[: int(rng.integers(0, 5))]):
        obstacles.append(
            {
                "id": f"o{k}",
                "cells": [[ox, oy]],
                "rate": [0.25, 0.5, 1, 2, 0.3][int(rng.integers(5))],
                "neighborhood": ["moore", "von_neumann"][int(rng.integers(2))],
                "appears_at": int(rng.integers(0, 3)) * int(rng.integers(0, 2)),
                "max_extent": None if rng.random() < 0.7 else int(rng.integers(1, 4)),
            }
        )
    scenario: dict[str, Any] = {
        "grid": {"walls": ["".join("@" if w else "." for w in row) for row in walls]},
        "start": [sx, sy],
        "goal": [gx, gy],
        "obstacles": obstacles,
        "robot": {"neighborhood": ["moore", "von_neumann"][int(rng.integers(2))]},
    }
    if rng.random() < 0.3:  # a hazard raster now and then, so hazard_occupancy is not always None
        arrival = rng.uniform(5, 60, size=(height, width)).round(1)
        arrival[sy, sx] = 100.0
        scenario["hazards"] = [{"id": "h", "arrival": arrival.tolist(), "per_step": 2.0}]
    return scenario


def _contexts(rng: np.random.Generator, registry: Registry) -> tuple[str, StepContext]:
    from caplan.core import prepare  # the engine's own world compilation
    from caplan.engine import situation_in

    scenario = _random_scenario(rng)
    world = prepare(scenario, registry=registry)
    t = int(rng.integers(0, 6))
    open_now = np.argwhere(world.known_field > t + 1)
    if len(open_now) == 0:  # everything is taken by then: ask at the start instead
        t, open_now = 0, np.array([[scenario["start"][1], scenario["start"][0]]])
    y, x = (int(v) for v in open_now[rng.integers(len(open_now))])
    situation = situation_in(world, time=t, position=(x, y))
    found = situation.search_frozen(t)
    path = found.path if found.path is not None else np.array([(x, y), world.goal])
    ctx = step_context(situation, np.asarray(path, dtype=np.int64))
    w, h = world.width, world.height
    where = (
        f"random world {w}x{h}, {len(ctx.obstacles)} obstacles, t={t}, robot at [{x}, {y}], "
        f"goal {list(world.goal)}"
    )
    return where, ctx


def _read(
    plugin_cls: type[Plugin], answer: object, case: str, ctx: StepContext
) -> tuple[int, tuple[str, ...]]:
    problem = step_decision_problem(answer, {o.id for o in ctx.obstacles})
    if problem is not None:
        raise ContractError(plugin_cls, problem[0], case, problem[1])
    if isinstance(answer, StepDecision):
        return int(answer.steps), tuple(str(c) for c in answer.considered)
    return int(answer), ()  # type: ignore[call-overload]


def check_step_policy(
    plugin_cls: type[StepPolicyPlugin],
    params: Params = None,
    *,
    cases: int = 8,
    seed: int = 0,
    registry: Registry | None = None,
) -> list[int]:
    """``choose`` answers steps >= 1 (an int, or a StepDecision naming known obstacles) on random
    worlds compiled by caplan itself, the same answer twice, and leaves the context untouched.

    Returns the steps chosen, one per case.
    """
    registry = registry or default_registry()
    plugin = _build(plugin_cls, params)
    rng = np.random.default_rng(seed)
    chosen: list[int] = []
    for i in range(cases):
        where, ctx = _contexts(rng, registry)
        case = f"params={dict(params or {})!r}, case {i}: {where}, seed={seed}"
        before = (ctx.occupancy.copy(), ctx.path.copy())
        try:
            first = _read(plugin_cls, plugin.choose(ctx), case, ctx)
            second = _read(plugin_cls, _build(plugin_cls, params).choose(ctx), case, ctx)
            third = _read(plugin_cls, plugin.choose(ctx), case, ctx)
        except ContractError:
            raise
        except Exception as exc:
            raise ContractError(
                plugin_cls, "choose", case, f"raised {type(exc).__name__}: {exc}"
            ) from exc
        if not first == second == third:
            raise ContractError(
                plugin_cls, "deterministic", case, f"three calls gave {first}, {second}, {third}"
            )
        if not (np.array_equal(before[0], ctx.occupancy) and np.array_equal(before[1], ctx.path)):
            raise ContractError(
                plugin_cls, "read only", case, "choose() changed ctx.occupancy or ctx.path in place"
            )
        chosen.append(first[0])
    return chosen


def check_planner(
    plugin_cls: type[PlannerPlugin],
    params: Params = None,
    *,
    cases: int = 12,
    seed: int = 0,
    registry: Registry | None = None,
) -> list[str]:
    """Plans of random worlds compiled by caplan (walls, spreading obstacles, hazard rasters,
    4- and 8-connected robots, no surprises): each ends without an error, its trajectory passes
    the independent verifier (legal moves, never on an occupied cell, at the goal when it says
    reached), and the same scenario gives the same result twice.

    Returns the status of each case.
    """
    from caplan.core import plan, prepare

    registry = registry_with(plugin_cls, base=registry)
    rng = np.random.default_rng(seed)
    statuses: list[str] = []
    for i in range(cases):
        scenario = _random_scenario(rng)
        scenario["planner"] = {"name": plugin_cls.name, **dict(params or {})}
        case = f"params={dict(params or {})!r}, case {i}: {_describe(scenario)}, seed={seed}"
        first, second = (_plan_checked(plugin_cls, plan, scenario, registry, case) for _ in "ab")
        if first.model_dump(exclude={"stats"}) != second.model_dump(exclude={"stats"}):
            raise ContractError(plugin_cls, "deterministic", case, "two runs gave two results")
        world = prepare(scenario, registry=registry)
        problem = _trajectory_problem(first, world)
        if problem is not None:
            raise ContractError(plugin_cls, "verified", case, problem)
        statuses.append(first.status)
    return statuses


def _describe(scenario: dict[str, Any]) -> str:
    rows = scenario["grid"]["walls"]
    return (
        f"random world {len(rows[0])}x{len(rows)}, {len(scenario['obstacles'])} obstacles, "
        f"start {scenario['start']}, goal {scenario['goal']}"
    )


def _plan_checked(
    plugin_cls: type[Plugin], plan: Any, scenario: dict[str, Any], registry: Registry, case: str
) -> Any:
    from caplan.errors import CaplanError

    try:
        return plan(scenario, registry=registry)
    except CaplanError as exc:
        raise ContractError(plugin_cls, "plans", case, f"{exc.code}: {exc}") from exc
    except Exception as exc:  # pragma: no cover - plugin_call turns these into CaplanErrors
        raise ContractError(plugin_cls, "plans", case, f"{type(exc).__name__}: {exc}") from exc


def _trajectory_problem(result: Any, world: Any) -> str | None:
    from caplan.verify import illegal_move, verify

    trajectory = [tuple(c) for c in result.trajectory]
    bad = illegal_move(trajectory, world.moves.offsets)
    if bad is not None:
        return (
            f"the move to t={bad} ({trajectory[bad - 1]} -> {trajectory[bad]}) is not a robot move"
        )
    verdict = verify(trajectory, world.true_field, world.corner_cutting)
    if not verdict.collision_free:
        hit = verdict.first_collision
        assert hit is not None
        return f"the trajectory enters an occupied cell {list(hit.cell)} at t={hit.time}"
    if result.status == "reached" and trajectory[-1] != world.goal:
        return f"status reached but the trajectory ends at {trajectory[-1]}, not the goal"
    return None


def check_plugin(plugin_cls: type[Plugin], params: Params = None, **options: Any) -> object:
    """The check for the plugin's kind (``robot=``/``cost=`` apply to heuristics)."""
    if issubclass(plugin_cls, NeighborhoodPlugin):
        return check_neighborhood(plugin_cls, params, **options)
    if issubclass(plugin_cls, HeuristicPlugin):
        return check_heuristic(plugin_cls, params, **options)
    if issubclass(plugin_cls, StepPolicyPlugin):
        return check_step_policy(plugin_cls, params, **options)
    if issubclass(plugin_cls, PlannerPlugin):
        return check_planner(plugin_cls, params, **options)
    raise TypeError(f"{plugin_cls!r} is not a caplan plugin class")


def registry_with(*plugin_classes: type[Plugin], base: Registry | None = None) -> Registry:
    """A registry holding ``base`` (default: the installed plugins) plus these classes, as if a
    distribution called ``<local>`` had installed them. Pass it as ``caplan.plan(..., registry=)``.
    """
    base = base or default_registry()
    extra: list[LoadedPlugin] = []
    for cls in plugin_classes:
        group = group_of(cls)
        problem = check_plugin_class(cls, group, cls.name)
        entry = PluginEntry(
            group, cls.name, f"{cls.__module__}:{cls.__qualname__}", LOCAL_DISTRIBUTION, "0"
        )
        extra.append(
            LoadedPlugin(entry, None if problem else cls, problem, "broken" if problem else "ok")
        )
    return Registry([*base.plugins, *extra])

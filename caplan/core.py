"""The two calls most users need: ``plan`` and ``predict``."""

from __future__ import annotations

import time
from typing import Any, Literal, overload

import numpy as np
import numpy.typing as npt

from caplan.engine import IntervalCallback, run
from caplan.field import NEVER, occupied_at
from caplan.limits import InputLimits
from caplan.plugin import MultiPlannerPlugin
from caplan.registry import BUILTIN_DISTRIBUTION, Registry, default_registry
from caplan.result import Result
from caplan.scenario import Scenario, check_time, load_scenario
from caplan.world import World, compile_fields, compile_world

__all__ = ["occupancy_times", "plan", "predict", "prepare", "warm_up"]


def prepare(
    scenario: Scenario | dict[str, Any],
    *,
    planner: str | None = None,
    registry: Registry | None = None,
    limits: InputLimits | None = None,
) -> World:
    """Validate and compile a scenario (``planner`` overrides ``scenario.planner.name``)."""
    model = load_scenario(scenario)
    if planner is not None:  # an unknown name is UNKNOWN_PLUGIN, from the registry
        spec = model.planner.model_copy(update={"name": planner})
        model = model.model_copy(update={"planner": spec})
    return compile_world(model, registry, limits)


def plan(
    scenario: Scenario | dict[str, Any],
    *,
    planner: str | None = None,
    registry: Registry | None = None,
    limits: InputLimits | None = None,
    timeout: float | None = None,
    on_interval: IntervalCallback | None = None,
) -> Result:
    """Plan and simulate ``scenario``; ``result.model_dump(mode="json")`` is SPEC section 6.

    ``timeout`` (seconds) bounds the planning; past it ``PlanningTimeout`` is raised.
    ``on_interval`` is called with each interval as soon as it is planned.
    """
    deadline = None if timeout is None else time.monotonic() + timeout
    world = prepare(scenario, planner=planner, registry=registry, limits=limits)
    return run(world, deadline=deadline, on_interval=on_interval)


@overload
def predict(
    scenario: Scenario | dict[str, Any],
    at: int,
    *,
    probability: Literal[False] = False,
    registry: Registry | None = None,
    limits: InputLimits | None = None,
) -> npt.NDArray[np.bool_]: ...


@overload
def predict(
    scenario: Scenario | dict[str, Any],
    at: int,
    *,
    probability: Literal[True],
    registry: Registry | None = None,
    limits: InputLimits | None = None,
) -> npt.NDArray[np.float64]: ...


def predict(
    scenario: Scenario | dict[str, Any],
    at: int,
    *,
    probability: bool = False,
    registry: Registry | None = None,
    limits: InputLimits | None = None,
) -> npt.NDArray[np.bool_] | npt.NDArray[np.float64]:
    """The occupancy map at time ``at``: bool ``(height, width)``, True = occupied.

    It includes every obstacle of the scenario that exists by then, event obstacles too. In an
    ensemble the map is that of the planning field T_q (``planner.confidence``); with
    ``probability=True`` it is instead, cell by cell, the fraction of members occupying the cell
    (float, SPEC section 10; 0.0 or 1.0 for a single world).
    """
    at = check_time(int(at) if isinstance(at, np.integer) else at)
    # Past every finite occupancy time the map no longer changes; keep clear of the sentinel.
    at = min(int(at), int(NEVER) - 1)
    if probability:
        fields = compile_fields(load_scenario(scenario), registry, limits)
        return fields.members.probability_at(at)
    return occupied_at(occupancy_times(scenario, registry=registry, limits=limits), at)


def occupancy_times(
    scenario: Scenario | dict[str, Any],
    *,
    registry: Registry | None = None,
    limits: InputLimits | None = None,
) -> npt.NDArray[np.int64]:
    """The true occupancy-time field T (SPEC section 2), surprises included: int64 ``(H, W)``.

    Cell c is occupied at t exactly when ``t >= T[c]``; ``caplan.field.NEVER`` marks cells
    nothing ever reaches. A viewer shades any time from it without asking again.
    """
    fields = compile_fields(load_scenario(scenario), registry, limits)  # no robot, no planner
    return fields.true_field


def warm_up(registry: Registry | None = None) -> float:
    """Compile (or load from the on-disk cache) every kernel once; returns the seconds it took.

    The service calls this at start so that the first request does not pay for compilation.
    """
    began = time.perf_counter()
    tiny: dict[str, Any] = {
        "grid": {"walls": ["....", ".@..", "...."]},
        "start": [0, 0],
        "goal": [3, 2],
        # Alike obstacles, one spreading around walls and a custom one: every field kernel.
        "obstacles": [
            {"cells": [[3, 0]], "rate": 0.5},
            {"cells": [[0, 2]], "rate": 0.5, "max_extent": 1},
            {"cells": [[2, 2]], "rate": 0.25, "through_walls": False},
            {"cells": [[2, 0]], "rate": 0.2, "neighborhood": "von_neumann"},
            {
                "cells": [[1, 0]],
                "rate": 0.1,
                "neighborhood": {"name": "custom", "offsets": [[1, 0], [0, 1]]},
            },
        ],
    }
    # A planner for many agents warms up on the same grid with two agents (SPEC section 11).
    fleet = {k: v for k, v in tiny.items() if k not in ("start", "goal")}
    fleet["agents"] = [{"start": [0, 0], "goal": [3, 2]}, {"start": [3, 2], "goal": [0, 0]}]
    # An ensemble (SPEC section 10), below q = 1: the kernels of the members' order statistic.
    ensemble = {
        **tiny,
        "ensemble": 3,
        "obstacles": [
            {"cells": [[3, 0]], "rate": [0.5, 0.25, 1.0]},
            {"cells": [[0, 2]], "rate": 0.5, "appears_at": [0, 1, 2]},
        ],
        "planner": {"confidence": 0.5},
    }
    # The obstacles above close the goal before anyone gets there; a slow one lets every planner
    # reach it, so the kernels that trace a found path are compiled too.
    calm = {**tiny, "obstacles": [{"cells": [[0, 2]], "rate": 0.01}]}
    registry = registry or default_registry()
    predict(ensemble, 1, probability=True, registry=registry)
    plan(ensemble, registry=registry)  # T_q
    for name in registry.names("caplan.planners"):
        if registry.distribution_of("caplan.planners", name) == BUILTIN_DISTRIBUTION:
            many = issubclass(registry.get("caplan.planners", name), MultiPlannerPlugin)
            for scenario in (fleet,) if many else (tiny, calm):
                plan(scenario, planner=name, registry=registry)
    return time.perf_counter() - began

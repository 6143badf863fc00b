"""The work a request does in a planning thread: parse, validate, plan. Plain synchronous code.

Parsing and validation run here too, not on the event loop: validating a 4-million-cell grid
or a hazard raster takes long enough to stall ``/healthz`` if it ran there.
"""

from __future__ import annotations

import time
from typing import Any

from caplan.core import plan, predict, prepare
from caplan.engine import IntervalCallback, run
from caplan.errors import PlanningTimeout, ScenarioError
from caplan.grid import walls_rows
from caplan.result import Result
from caplan.scenario import Scenario, check_time, load_scenario
from caplan.world import World

from .body import parse_json
from .service import Service

__all__ = ["plan_job", "predict_job", "prepare_job", "run_job"]


def _remaining(deadline: float) -> float:
    left = deadline - time.monotonic()
    if left <= 0:
        raise PlanningTimeout("planning did not finish within the deadline")
    return left


def _scenario_data(raw: bytes, service: Service) -> Any:
    data = parse_json(raw, service.settings.max_json_depth)
    if not isinstance(data, dict):
        raise ScenarioError(f"a scenario is a JSON object, got {type(data).__name__}")
    return data


def plan_job(raw: bytes, service: Service, deadline: float) -> tuple[Scenario, Result]:
    """The validated scenario (exports need its grid) and its result."""
    scenario = load_scenario(_scenario_data(raw, service))
    result = plan(
        scenario,
        registry=service.registry,
        limits=service.settings.limits(),
        timeout=_remaining(deadline),
    )
    return scenario, result


def prepare_job(raw: bytes, service: Service) -> World:
    """Everything before the search, so that bad input is a 4xx before a stream starts."""
    data = _scenario_data(raw, service)
    return prepare(data, registry=service.registry, limits=service.settings.limits())


def run_job(world: World, deadline: float, on_interval: IntervalCallback) -> Result:
    _remaining(deadline)
    return run(world, deadline=deadline, on_interval=on_interval)


def _prefixed(exc: ScenarioError, prefix: str) -> ScenarioError:
    field = f"{prefix}.{exc.field}" if exc.field else prefix
    details = [
        {**d, "field": f"{prefix}.{d['field']}" if d.get("field") else prefix} for d in exc.details
    ]
    out = type(exc)(exc.message, field=field, code=exc.code, details=details)
    return out


def predict_job(raw: bytes, service: Service) -> dict[str, Any]:
    """``{"time": T, "occupied": [...]}`` for a body ``{"scenario": {...}, "at": T}``; with
    ``"probability": true``, ``{"time": T, "probability": [[p, ...], ...]}`` (SPEC 10)."""
    data = parse_json(raw, service.settings.max_json_depth)
    if not isinstance(data, dict):
        raise ScenarioError(
            f'the body is a JSON object {{"scenario": ..., "at": T}}, got {type(data).__name__}'
        )
    unknown = sorted(set(data) - {"scenario", "at", "probability"})
    if unknown:
        raise ScenarioError(
            f"unknown field {unknown[0]!r}; expected only scenario, at and probability",
            field=unknown[0],
        )
    chance = data.get("probability", False)
    if not isinstance(chance, bool):
        raise ScenarioError(f"probability is true or false, got {chance!r}", field="probability")
    for key in ("scenario", "at"):
        if key not in data:
            raise ScenarioError(f"{key} is required", field=key)
    at = check_time(data["at"])
    scenario = data["scenario"]
    if not isinstance(scenario, dict):
        raise ScenarioError(
            f"a scenario is a JSON object, got {type(scenario).__name__}", field="scenario"
        )
    limits = service.settings.limits()
    try:
        if chance:
            values = predict(
                scenario, at, probability=True, registry=service.registry, limits=limits
            )
            return {"time": at, "probability": [[float(v) for v in row] for row in values]}
        occupied = predict(scenario, at, registry=service.registry, limits=limits)
    except ScenarioError as exc:
        raise _prefixed(exc, "scenario") from None
    return {"time": at, "occupied": walls_rows(occupied)}

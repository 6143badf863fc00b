"""The work a request does in a planning thread: parse, validate, plan. Plain synchronous code.

Parsing and validation run here too, not on the event loop: validating a 4-million-cell grid
or a hazard raster takes long enough to stall ``/healthz`` if it ran there.
"""

from __future__ import annotations

import time
from typing import Annotated, Any

from pydantic import TypeAdapter, ValidationError

from caplan.core import plan, predict, prepare
from caplan.engine import IntervalCallback, run
from caplan.errors import PlanningTimeout, ScenarioError
from caplan.grid import walls_rows
from caplan.result import Result
from caplan.scenario import MAX_STEPS, Scenario, load_scenario
from caplan.world import World

from .body import parse_json
from .models import PredictRequest
from .service import Service

__all__ = ["plan_job", "predict_job", "prepare_job", "run_job", "time_left"]


def time_left(deadline: float) -> float:
    """Seconds left before ``deadline`` (monotonic); none left is the TIMEOUT error."""
    left = deadline - time.monotonic()
    if left <= 0:
        raise PlanningTimeout()
    return left


def _scenario_data(raw: bytes, service: Service) -> Any:
    # Whether it is a JSON object is the library's check (load_scenario), not repeated here.
    return parse_json(raw, service.settings.max_json_depth)


def plan_job(raw: bytes, service: Service, deadline: float) -> tuple[Scenario, Result]:
    """The validated scenario (exports need its grid) and its result."""
    scenario = load_scenario(_scenario_data(raw, service))
    result = plan(
        scenario,
        registry=service.registry,
        limits=service.settings.limits(),
        timeout=time_left(deadline),
    )
    return scenario, result


def prepare_job(raw: bytes, service: Service) -> World:
    """Everything before the search, so that bad input is a 4xx before a stream starts."""
    data = _scenario_data(raw, service)
    return prepare(data, registry=service.registry, limits=service.settings.limits())


def run_job(world: World, deadline: float, on_interval: IntervalCallback) -> Result:
    time_left(deadline)
    return run(world, deadline=deadline, on_interval=on_interval)


def _prefixed(exc: ScenarioError, prefix: str) -> ScenarioError:
    field = f"{prefix}.{exc.field}" if exc.field else prefix
    details = [
        {**d, "field": f"{prefix}.{d['field']}" if d.get("field") else prefix} for d in exc.details
    ]
    out = type(exc)(exc.message, field=field, code=exc.code, details=details)
    return out


# ``at`` checked by PredictRequest's own field (its bounds and strictness are declared there once);
# the scenario is validated by the library, with the registry and limits of this service.
_AT = TypeAdapter(Annotated[int, PredictRequest.model_fields["at"]])
_KEYS = tuple(PredictRequest.model_fields)


def _predict_at(value: object) -> int:
    try:
        return _AT.validate_python(value)
    except ValidationError:
        raise ScenarioError(
            f"at must be an integer time step from 0 to {MAX_STEPS}, got {value!r}", field="at"
        ) from None


def predict_job(raw: bytes, service: Service) -> dict[str, Any]:
    """``{"time": T, "occupied": [...]}`` for a body ``{"scenario": {...}, "at": T}``; with
    ``"probability": true``, ``{"time": T, "probability": [[p, ...], ...]}`` (SPEC 10)."""
    data = parse_json(raw, service.settings.max_json_depth)
    if not isinstance(data, dict):
        raise ScenarioError(
            f'the body is a JSON object {{"scenario": ..., "at": T}}, got {type(data).__name__}'
        )
    unknown = sorted(set(data) - set(_KEYS))
    if unknown:
        raise ScenarioError(
            f"unknown field {unknown[0]!r}; expected only {', '.join(_KEYS)}", field=unknown[0]
        )
    chance = data.get("probability", False)
    if not isinstance(chance, bool):
        raise ScenarioError(f"probability is true or false, got {chance!r}", field="probability")
    for key in ("scenario", "at"):
        if key not in data:
            raise ScenarioError(f"{key} is required", field=key)
    at = _predict_at(data["at"])
    scenario = data["scenario"]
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

"""Uncertain spread as an ensemble of K worlds (SPEC section 10).

A scenario with ``ensemble: K`` is K member worlds. Where a value is uncertain it is given once
per member (an obstacle's ``rate`` / ``appears_at`` as a list, a hazard's ``members``); member
i's occupancy time T_i follows SPEC section 2 with member i's values. Obstacles and hazards
given once are the same in every member, so their part of the field is built once and shared.

From the member fields:

* the planning field T_q (``planner.confidence`` q) is, cell by cell, the
  (K - ceil(q K) + 1)-th smallest of T_0 .. T_{K-1}: a path safe on it is, cell by cell, safe
  in at least ceil(q K) members;
* the probability map at t is the fraction of members occupying each cell at t.

``sample`` turns a scenario with ranges (``uncertain``) into an explicit K-member one, seeded,
so that runs are reproducible and the service stays deterministic.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from fractions import Fraction
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from caplan._jit import njit
from caplan.errors import LimitExceeded, ScenarioError
from caplan.field import ObstacleModel, build_field
from caplan.limits import InputLimits
from caplan.scenario import MAX_RATE, MAX_STEPS, Obstacle, Scenario, load_scenario, rate_fraction

__all__ = [
    "UNCERTAIN_KEYS",
    "check_members",
    "confidence_field",
    "confidence_rank",
    "member_fields",
    "member_models",
    "member_scenario",
    "member_value",
    "order_statistic",
    "probability_at",
    "sample",
]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]
T = TypeVar("T")

UNCERTAIN_KEYS = ("rate", "appears_at")
"""What an obstacle's ``uncertain`` object may give to ``sample``: a fraction, a step count."""


# -- one member's values ----------------------------------------------------------------------


def member_value(value: T | list[T], member: int) -> T:
    """Member ``member``'s value of a field given once or as one value per member."""
    return value[member] if isinstance(value, list) else value


def _member_obstacle(obstacle: Obstacle, member: int) -> Obstacle:
    return obstacle.model_copy(
        update={
            "rate": member_value(obstacle.rate, member),
            "appears_at": member_value(obstacle.appears_at, member),
        }
    )


def member_scenario(scenario: Scenario, member: int) -> Scenario:
    """Member ``member`` as a scenario of its own (``ensemble: 1``, every value single)."""
    if not 0 <= member < scenario.ensemble:
        raise ScenarioError(
            f"member {member} is not one of 0..{scenario.ensemble - 1}", field="ensemble"
        )
    events = []
    for event in scenario.events:
        obstacle = getattr(event, "obstacle", None)
        if obstacle is not None:
            event = event.model_copy(update={"obstacle": _member_obstacle(obstacle, member)})
        events.append(event)
    hazards = [
        hz
        if hz.members is None
        else hz.model_copy(update={"arrival": hz.members[member], "members": None})
        for hz in scenario.hazards
    ]
    return scenario.model_copy(
        update={
            "ensemble": 1,
            "obstacles": [_member_obstacle(o, member) for o in scenario.obstacles],
            "hazards": hazards,
            "events": events,
        }
    )


def member_models(model: ObstacleModel, obstacle: Obstacle, members: int) -> list[ObstacleModel]:
    """The obstacle in each member: ``[model]`` when nothing of it varies, else K models.

    ``model`` is the obstacle resolved once (seed, neighbourhood); only the rate and the
    appearance time change from member to member.
    """
    if not isinstance(obstacle.rate, list) and not isinstance(obstacle.appears_at, list):
        return [model]
    rates, times = obstacle.rate, obstacle.appears_at
    return [
        dataclasses.replace(
            model,
            rate=rate_fraction(rates[i]) if isinstance(rates, list) else model.rate,
            appears_at=times[i] if isinstance(times, list) else model.appears_at,
        )
        for i in range(members)
    ]


def check_members(scenario: Scenario, limits: InputLimits) -> None:
    """``ensemble`` within the configured limit (``CAPLAN_MAX_MEMBERS``)."""
    if scenario.ensemble > limits.max_members:
        raise LimitExceeded(
            f"ensemble of {scenario.ensemble} members, more than the limit {limits.max_members}",
            field="ensemble",
        )


# -- the member fields ------------------------------------------------------------------------


def member_fields(
    walls: BoolGrid,
    obstacles: Sequence[Sequence[ObstacleModel]],
    hazards: Sequence[Sequence[IntArray]],
    members: int,
) -> IntArray:
    """T_0 .. T_{K-1} as one int64 array of shape (K, height, width).

    Each entry of ``obstacles`` / ``hazards`` is one value shared by every member (a list of
    one) or one per member (a list of K). The shared ones are built into one field once; each
    member adds only what varies.
    """
    shared_obstacles = [o[0] for o in obstacles if len(o) == 1]
    shared_hazards = [h[0] for h in hazards if len(h) == 1]
    base = build_field(walls, shared_obstacles, shared_hazards)
    varying_obstacles = [o for o in obstacles if len(o) > 1]
    varying_hazards = [h for h in hazards if len(h) > 1]
    out = np.empty((members, *walls.shape), dtype=np.int64)
    for i in range(members):
        out[i] = base
        if varying_obstacles or varying_hazards:
            own = build_field(
                walls, [o[i] for o in varying_obstacles], [h[i] for h in varying_hazards]
            )
            np.minimum(out[i], own, out=out[i])
    return out


def confidence_rank(members: int, confidence: float) -> int:
    """r = K - ceil(q K) + 1 (1-based), with q read as the exact decimal written."""
    q = Fraction(repr(float(confidence)))
    if not 0 < q <= 1:
        raise ScenarioError(
            f"confidence must be in (0, 1], got {confidence!r}", field="planner.confidence"
        )
    return members - math.ceil(q * members) + 1


@njit
def _kth_smallest(fields: IntArray, rank: int, out: IntArray) -> None:
    """out[j] = the rank-th smallest (1-based) of fields[:, j].

    Keeps the ``rank`` smallest values seen, sorted, in a small buffer (or, past the middle,
    the K - rank + 1 largest): O(K * min(rank, K - rank + 1)) per cell, no copy of the stack.
    """
    members, cells = fields.shape
    low = rank <= members - rank + 1
    keep = rank if low else members - rank + 1
    buf = np.empty(keep, dtype=np.int64)
    for j in range(cells):
        n = 0
        for i in range(members):
            v = fields[i, j]
            if n < keep:
                k = n
                n += 1
            elif (low and v < buf[keep - 1]) or (not low and v > buf[keep - 1]):
                k = keep - 1
            else:
                continue
            # insertion: buf sorted ascending (low) or descending (high)
            while k > 0 and ((low and buf[k - 1] > v) or (not low and buf[k - 1] < v)):
                buf[k] = buf[k - 1]
                k -= 1
            buf[k] = v
        out[j] = buf[keep - 1]


def order_statistic(fields: IntArray, rank: int) -> IntArray:
    """Cell by cell, the ``rank``-th smallest (1-based) over the first axis of ``fields``."""
    members = fields.shape[0]
    if not 1 <= rank <= members:
        raise ValueError(f"rank {rank} is not one of 1..{members}")
    if rank == 1:
        return np.asarray(fields.min(axis=0), dtype=np.int64)
    if rank == members:
        return np.asarray(fields.max(axis=0), dtype=np.int64)
    flat = np.ascontiguousarray(fields, dtype=np.int64).reshape(members, -1)
    out = np.empty(flat.shape[1], dtype=np.int64)
    _kth_smallest(flat, rank, out)
    return out.reshape(fields.shape[1:])


def confidence_field(fields: IntArray, confidence: float) -> IntArray:
    """T_q: the planning field at confidence q over the member fields (K, height, width)."""
    return order_statistic(fields, confidence_rank(fields.shape[0], confidence))


def probability_at(fields: IntArray, at: int) -> FloatArray:
    """The fraction of members occupying each cell at time ``at``: float (height, width)."""
    occupied = np.count_nonzero(fields <= at, axis=0)
    return np.asarray(occupied / fields.shape[0], dtype=np.float64)


# -- the sampler ------------------------------------------------------------------------------


def _fraction(value: Any, field: str) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not ok or not (math.isfinite(value) and 0 <= value < 1):
        raise ScenarioError(
            f"a rate's uncertainty is a fraction from 0 up to (not including) 1, got {value!r}",
            field=field,
        )
    return float(value)


def _steps(value: Any, field: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_STEPS:
        raise ScenarioError(
            f"an appearance time's uncertainty is a whole number of steps >= 0, got {value!r}",
            field=field,
        )
    return value


def _uncertainty(raw: Any, where: str, in_event: bool) -> tuple[float, int]:
    if not isinstance(raw, dict):
        raise ScenarioError(
            f'uncertain is an object such as {{"rate": 0.2, "appears_at": 3}}, got {raw!r}',
            field=where,
        )
    unknown = sorted(set(raw) - set(UNCERTAIN_KEYS))
    if unknown:
        raise ScenarioError(
            f"uncertain takes {' and '.join(UNCERTAIN_KEYS)}, not {unknown[0]!r}",
            field=f"{where}.{unknown[0]}",
        )
    if in_event and raw.get("appears_at"):
        raise ScenarioError(
            "an added obstacle appears when its event happens; only its rate can be uncertain",
            field=f"{where}.appears_at",
        )
    return (
        _fraction(raw.get("rate", 0), f"{where}.rate"),
        _steps(raw.get("appears_at", 0), f"{where}.appears_at"),
    )


def _draw_rates(rate: float, spread: float, rng: np.random.Generator, k: int) -> list[float]:
    # Four significant digits: the member's rate is then a short exact decimal (SPEC section 2).
    drawn = rate * (1.0 + rng.uniform(-spread, spread, size=k))
    return [min(float(f"{r:.4g}"), MAX_RATE) for r in drawn]


def _draw_times(at: int, spread: int, rng: np.random.Generator, k: int) -> list[int]:
    return [max(0, at + int(d)) for d in rng.integers(-spread, spread, size=k, endpoint=True)]


def _sample_obstacle(
    raw: dict[str, Any], where: str, rng: np.random.Generator, k: int, in_event: bool
) -> dict[str, Any]:
    out = dict(raw)
    given = out.pop("uncertain", None)
    if given is None:
        return out
    rate_spread, time_spread = _uncertainty(given, f"{where}.uncertain", in_event)
    if rate_spread > 0:
        out["rate"] = _draw_rates(float(raw["rate"]), rate_spread, rng, k)
    if time_spread > 0:
        out["appears_at"] = _draw_times(int(raw.get("appears_at", 0)), time_spread, rng, k)
    return out


def _single_valued(raw: dict[str, Any]) -> Scenario:
    """The ranged scenario, its ``uncertain`` keys set aside, validated as single-valued."""
    bare = dict(raw)
    bare["obstacles"] = [
        {k: v for k, v in o.items() if k != "uncertain"} if isinstance(o, dict) else o
        for o in raw.get("obstacles", [])
    ]
    bare["events"] = [
        {**e, "obstacle": {k: v for k, v in e["obstacle"].items() if k != "uncertain"}}
        if isinstance(e, dict) and isinstance(e.get("obstacle"), dict)
        else e
        for e in raw.get("events", [])
    ]
    model = load_scenario(bare)
    if model.ensemble != 1 or model.member_lists():
        raise ScenarioError(
            "sample takes a single-valued scenario with ranges (uncertain), not an ensemble",
            field="ensemble",
        )
    return model


def sample(
    scenario: dict[str, Any], *, members: int, seed: int, limits: InputLimits | None = None
) -> dict[str, Any]:
    """An explicit ``members``-member scenario drawn from ``scenario``'s ranges, seeded.

    The range syntax is an obstacle's ``uncertain`` object: ``{"rate": f}`` draws each member's
    rate uniformly from rate x [1 - f, 1 + f] (0 <= f < 1; four significant digits), and
    ``{"appears_at": s}`` each member's appearance time uniformly from the whole steps
    appears_at - s .. appears_at + s (never below 0). The draws come from numpy's PCG64 seeded
    with ``seed``, obstacle by obstacle in list order, then the events': the same input, K and
    seed give the same scenario on every machine. What has no range stays single.
    """
    if not isinstance(scenario, dict):
        raise ScenarioError(f"a scenario is a JSON object, got {type(scenario).__name__}")
    if isinstance(members, bool) or not isinstance(members, int) or members < 1:
        raise ScenarioError(f"members must be an integer >= 1, got {members!r}", field="members")
    limit = (limits or InputLimits()).max_members
    if members > limit:
        raise LimitExceeded(f"{members} members, more than the limit {limit}", field="members")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ScenarioError(f"seed must be an integer >= 0, got {seed!r}", field="seed")
    _single_valued(scenario)  # every other field checked before drawing
    rng = np.random.Generator(np.random.PCG64(seed))
    out = dict(scenario)
    out["ensemble"] = members
    out["obstacles"] = [
        _sample_obstacle(o, f"obstacles[{i}]", rng, members, False)
        for i, o in enumerate(scenario.get("obstacles", []))
    ]
    events = []
    for i, event in enumerate(scenario.get("events", [])):
        if isinstance(event.get("obstacle"), dict):
            obstacle = _sample_obstacle(
                event["obstacle"], f"events[{i}].obstacle", rng, members, True
            )
            event = {**event, "obstacle": obstacle}
        events.append(event)
    if events:
        out["events"] = events
    load_scenario(out)  # what we write is a valid scenario
    return out

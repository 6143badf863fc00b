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
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from caplan._jit import njit
from caplan.errors import LimitExceeded, ScenarioError
from caplan.field import NEVER, ObstacleModel, build_field, obstacle_occupancy
from caplan.limits import InputLimits
from caplan.scenario import MAX_RATE, MAX_STEPS, Obstacle, Scenario, load_scenario, rate_fraction

__all__ = [
    "UNCERTAIN_KEYS",
    "MemberFields",
    "VaryingObstacle",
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
    "varying_obstacles",
]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolGrid = npt.NDArray[np.bool_]
T = TypeVar("T")
_NEVER_INT = int(NEVER)  # a plain int constant inside the compiled loops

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


@dataclass(frozen=True)
class VaryingObstacle:
    """An obstacle whose rate or appearance time varies by member.

    Its hop count d(c) does not depend on either, so it is computed once; member i occupies c
    from ``appears_at[i] + ceil(d(c) * den[i] / num[i])`` (rate = num / den, exactly).
    """

    distance: IntArray  # flat d(c), NEVER beyond its reach
    num: IntArray  # (K,) rate numerators
    den: IntArray  # (K,) rate denominators
    appears_at: IntArray  # (K,)


@dataclass(frozen=True)
class MemberFields:
    """T_0 .. T_{K-1} without a (K, height, width) copy: a shared field and what varies.

    ``base`` holds walls and everything given once; ``obstacles`` the varying obstacles;
    ``hazards`` one (K, cells) stack per hazard given per member. Whole member fields, the
    order statistic and the probability map are computed from these, cell by cell, in one
    compiled pass; values at a few cells (verification) straight from them.
    """

    shape: tuple[int, int]
    members: int
    base: IntArray  # flat
    obstacles: tuple[VaryingObstacle, ...] = ()
    hazards: tuple[IntArray, ...] = ()

    def _kernel_args(self) -> tuple[IntArray, IntArray, IntArray, IntArray, IntArray, IntArray]:
        k, n = self.members, self.base.size
        j = len(self.obstacles)
        dist = np.empty((j, n), dtype=np.int64)
        num = np.empty((k, j), dtype=np.int64)
        den = np.empty((k, j), dtype=np.int64)
        apr = np.empty((k, j), dtype=np.int64)
        for i, ob in enumerate(self.obstacles):
            dist[i], num[:, i], den[:, i], apr[:, i] = ob.distance, ob.num, ob.den, ob.appears_at
        hz = np.stack(self.hazards) if self.hazards else np.empty((0, k, n), dtype=np.int64)
        return self.base, dist, num, den, apr, hz

    def member(self, i: int) -> IntArray:
        """Member i's whole field, (height, width)."""
        out = self.base.copy()
        for ob in self.obstacles:
            np.minimum(
                out, _occupancy(ob.distance, ob.num[i], ob.den[i], ob.appears_at[i]), out=out
            )
        for hz in self.hazards:
            np.minimum(out, hz[i], out=out)
        return out.reshape(self.shape)

    def stack(self) -> IntArray:
        """Every member's field, (K, height, width): small grids and tests only."""
        return np.stack([self.member(i) for i in range(self.members)])

    def values_at(self, xs: IntArray, ys: IntArray) -> IntArray:
        """T_i at the cells (xs, ys) for every member: (K, len(xs))."""
        flat = ys * self.shape[1] + xs
        out = np.repeat(self.base[flat][np.newaxis], self.members, axis=0)
        for ob in self.obstacles:
            d = ob.distance[flat][np.newaxis]
            own = _occupancy(
                d, ob.num[:, np.newaxis], ob.den[:, np.newaxis], ob.appears_at[:, np.newaxis]
            )
            np.minimum(out, own, out=out)
        for hz in self.hazards:
            np.minimum(out, hz[:, flat], out=out)
        return out

    def order_statistic(self, rank: int) -> IntArray:
        """Cell by cell, the rank-th smallest (1-based) member value."""
        if not 1 <= rank <= self.members:
            raise ValueError(f"rank {rank} is not one of 1..{self.members}")
        out = np.empty(self.base.size, dtype=np.int64)
        _scan_members(*self._kernel_args(), rank, 0, out)
        return out.reshape(self.shape)

    def confidence_field(self, confidence: float) -> IntArray:
        """T_q at confidence q (SPEC section 10)."""
        return self.order_statistic(confidence_rank(self.members, confidence))

    def probability_at(self, at: int) -> FloatArray:
        """The fraction of members occupying each cell at time ``at``."""
        out = np.empty(self.base.size, dtype=np.int64)
        _scan_members(*self._kernel_args(), 0, int(at), out)
        return np.asarray(out / self.members, dtype=np.float64).reshape(self.shape)

    def plus(
        self,
        shared: IntArray | None,
        varying: Sequence[VaryingObstacle] = (),
        stacks: Sequence[IntArray] = (),
    ) -> MemberFields:
        """These members with more in them: a field every member shares, varying obstacles,
        (K, cells) stacks of member fields."""
        base = self.base if shared is None else np.minimum(self.base, shared.reshape(-1))
        obstacles = self.obstacles + tuple(varying)
        return MemberFields(self.shape, self.members, base, obstacles, self.hazards + tuple(stacks))


def _occupancy(d: IntArray, num: Any, den: Any, appears_at: Any) -> IntArray:
    """appears_at + ceil(d * den / num) where d is finite, NEVER elsewhere (exact integers)."""
    reached = d < NEVER
    steps = (np.where(reached, d, 0) * den + (num - 1)) // num + appears_at
    return np.asarray(np.where(reached, np.minimum(steps, NEVER), NEVER), dtype=np.int64)


@njit
def _ceil_div(x: int, num: int, inv: float) -> int:
    """ceil(x / num) for x >= 0, num >= 1: a float estimate made exact by two products."""
    c: int = math.ceil(x * inv)
    if c * num < x:
        c += 1
    elif c > 0 and (c - 1) * num >= x:
        c -= 1
    return c


@njit
def _bounds(num: IntArray, den: IntArray, apr: IntArray) -> tuple[IntArray, IntArray, IntArray]:
    """Per obstacle its fastest rate (lo_n / lo_d) and earliest time: a bound below every
    member's occupancy time from it."""
    k, j = num.shape
    lo_n, lo_d, lo_a = np.empty(j, np.int64), np.empty(j, np.int64), np.empty(j, np.int64)
    for o in range(j):
        lo_n[o], lo_d[o], lo_a[o] = num[0, o], den[0, o], apr[0, o]
        for i in range(1, k):
            if num[i, o] * lo_d[o] > lo_n[o] * den[i, o]:  # faster
                lo_n[o], lo_d[o] = num[i, o], den[i, o]
            lo_a[o] = min(lo_a[o], apr[i, o])
    return lo_n, lo_d, lo_a


@njit
def _sort_candidates(
    c: int,
    dist: IntArray,
    bounds: tuple[IntArray, IntArray, IntArray, FloatArray],
    offset: IntArray,
    least: IntArray,
    cand: IntArray,
    cand_lo: IntArray,
) -> int:
    """The varying obstacles reaching c, in ``cand`` by the least time any member has from
    them (``cand_lo``, ascending; from the table where there is one, else a bound below it);
    returns how many there are."""
    lo_n, lo_d, lo_a, lo_inv = bounds
    n = 0
    for j in range(dist.shape[0]):
        d = dist[j, c]
        if d >= _NEVER_INT:
            continue
        if offset[j] >= 0:
            lo = least[offset[j] + d]
        else:
            lo = lo_a[j] + _ceil_div(d * lo_d[j], lo_n[j], lo_inv[j])
        k = n
        n += 1
        while k > 0 and cand_lo[k - 1] > lo:
            cand_lo[k] = cand_lo[k - 1]
            cand[k] = cand[k - 1]
            k -= 1
        cand_lo[k] = lo
        cand[k] = j
    return n


@njit
def _reach(dist: IntArray) -> IntArray:
    """Per obstacle its largest finite hop count (-1: it reaches nothing)."""
    out = np.full(dist.shape[0], -1, dtype=np.int64)
    for j in range(dist.shape[0]):
        for c in range(dist.shape[1]):
            d = dist[j, c]
            if d < _NEVER_INT and d > out[j]:
                out[j] = d
    return out


@njit
def _tables(
    dist: IntArray,
    num: IntArray,
    den: IntArray,
    apr: IntArray,
    inv: FloatArray,
    rank: int,
    at: int,
    budget: int,
) -> tuple[IntArray, IntArray, IntArray, IntArray]:
    """Per varying obstacle j and hop count d, at row ``offset[j] + d``: every member's time
    from j (``times``, K a row), the least of them (``least``) and the answer if j were all
    there is (``alone``).

    A member's time from j depends on the cell only through d, so a table takes K values per
    distinct d rather than per cell. Obstacles whose hop counts would take the tables past
    ``budget`` rows get none (``offset`` -1; long mazes) and are computed cell by cell.
    """
    members, count = num.shape
    reach = _reach(dist)
    offset = np.full(count, -1, dtype=np.int64)
    total = 0
    for j in range(count):
        if reach[j] >= 0 and total + reach[j] + 1 <= budget:
            offset[j] = total
            total += reach[j] + 1
    times = np.empty(total * members, dtype=np.int64)
    least = np.empty(total, dtype=np.int64)
    alone = np.empty(total, dtype=np.int64)
    scratch = np.empty(members, dtype=np.int64)
    for j in range(count):
        if offset[j] < 0:
            continue
        for d in range(reach[j] + 1):
            row = offset[j] + d
            vals = times[row * members : (row + 1) * members]
            for i in range(members):
                vals[i] = apr[i, j] + _ceil_div(d * den[i, j], num[i, j], inv[i, j])
            least[row] = vals.min()
            if rank == 0:
                alone[row] = np.count_nonzero(vals <= at)
            else:
                alone[row] = _select(vals, scratch, rank)
    return offset, times, least, alone


@njit
def _select_prefix(scratch: IntArray, n: int, rank: int) -> int:
    """The rank-th smallest (1-based) of ``scratch[:n]``, by quickselect (reorders it)."""
    lo, hi, k = 0, n - 1, rank - 1
    while lo < hi:
        mid = (lo + hi) // 2
        # The median of three as the pivot: sorted or constant runs stay linear.
        a, b, c = scratch[lo], scratch[mid], scratch[hi]
        pivot = max(min(a, b), min(max(a, b), c))
        i, j = lo, hi
        while i <= j:
            while scratch[i] < pivot:
                i += 1
            while scratch[j] > pivot:
                j -= 1
            if i <= j:
                scratch[i], scratch[j] = scratch[j], scratch[i]
                i += 1
                j -= 1
        if k <= j:
            hi = j
        elif k >= i:
            lo = i
        else:
            return int(scratch[k])
    return int(scratch[k])


@njit
def _select(values: IntArray, scratch: IntArray, rank: int) -> int:
    """The rank-th smallest (1-based) of ``values`` (``scratch``: room for a copy)."""
    n = values.shape[0]
    for i in range(n):
        scratch[i] = values[i]
    return _select_prefix(scratch, n, rank)


@njit
def _bar(values: IntArray, rank: int, at: int, scratch: IntArray) -> int:
    """A time from which on no member's value changes the answer: the rank-th smallest of
    ``values`` (values lowered but kept at or above it leave it where it is), or with rank 0
    (how many are <= at) at + 1."""
    if rank == 0:
        return at + 1
    return _select(values, scratch, rank)


@njit
def _rebar(values: IntArray, rank: int, at: int, bar: int, scratch: IntArray) -> int:
    """``_bar`` again after some values went below the old ``bar``: the new rank-th smallest
    is among those below it, or it is still ``bar`` if fewer than rank are."""
    if rank == 0:
        return at + 1
    n = 0
    for i in range(values.shape[0]):
        scratch[n] = values[i]
        n += values[i] < bar  # branch-free: the comparison is data, not a jump
    if n < rank:
        return bar
    return _select_prefix(scratch, n, rank)


@njit
def _lower(
    v: IntArray,
    c: int,
    j: int,
    dist: IntArray,
    num: IntArray,
    den: IntArray,
    apr: IntArray,
    inv: FloatArray,
    offset: IntArray,
    times: IntArray,
    bar: int,
) -> bool:
    """v[i] = min(v[i], member i's time at c from obstacle j); whether any went below bar."""
    members = v.shape[0]
    d = dist[j, c]
    lowered = False
    if offset[j] >= 0:
        row = (offset[j] + d) * members
        for i in range(members):
            t = times[row + i]
            if t < v[i]:
                v[i] = t
                lowered = lowered or t < bar
        return lowered
    for i in range(members):
        t = apr[i, j] + _ceil_div(d * den[i, j], num[i, j], inv[i, j])
        if t < v[i]:
            v[i] = t
            lowered = lowered or t < bar
    return lowered


@njit
def _scan_members(
    base: IntArray,
    dist: IntArray,
    num: IntArray,
    den: IntArray,
    apr: IntArray,
    hz: IntArray,
    rank: int,
    at: int,
    out: IntArray,
) -> None:
    """out[c] = the rank-th smallest member value at c, or (rank 0) how many are <= at.

    Per cell: the shared field and per-member hazards give each member's value so far; then
    the varying obstacles in order of the least time any member has from them, until that
    least time reaches the bar (``_bar``) past which nothing changes the answer. With no
    per-member hazards the bar after the nearest obstacle is read from the tables
    (``_tables``), and where no other obstacle comes under it that is the answer: most cells
    never look at the members one by one.
    """
    members = num.shape[0]
    lo_n, lo_d, lo_a = _bounds(num, den, apr)
    inv = 1.0 / num.astype(np.float64)
    bounds = (lo_n, lo_d, lo_a, 1.0 / lo_n.astype(np.float64))
    budget = (base.shape[0] + 2**16) // members + 1  # the times table: about one field
    offset, times, least, alone = _tables(dist, num, den, apr, inv, rank, at, budget)
    scratch = np.empty(members, dtype=np.int64)
    cand = np.empty(dist.shape[0], dtype=np.int64)
    cand_lo = np.empty(dist.shape[0], dtype=np.int64)
    v = np.empty(members, dtype=np.int64)
    shared_only = hz.shape[0] == 0
    for c in range(base.shape[0]):
        n = _sort_candidates(c, dist, bounds, offset, least, cand, cand_lo)
        # Every member has the same value when only the shared field is in it.
        bar = at + 1 if rank == 0 else base[c]
        quick = shared_only and n > 0 and offset[cand[0]] >= 0
        if quick:
            first = alone[offset[cand[0]] + dist[cand[0], c]]
            if rank == 0 and base[c] <= at:  # every member is occupied by the shared field
                out[c] = members
                continue
            if rank > 0:
                # The rank-th smallest of min(b, x_i) is min(b, the rank-th smallest of x_i).
                bar = min(bar, first)
            if n == 1 or cand_lo[1] >= bar:
                out[c] = first if rank == 0 else bar
                continue
        for i in range(members):
            value = base[c]
            for h in range(hz.shape[0]):
                value = min(value, hz[h, i, c])
            v[i] = value
        k = 0
        if quick:
            _lower(v, c, cand[0], dist, num, den, apr, inv, offset, times, bar)
            k = 1
        elif not shared_only:
            bar = _bar(v, rank, at, scratch)
        stale = False  # v went below bar since it was last selected
        while k < n:
            if cand_lo[k] >= bar:
                if not stale:
                    break  # every later obstacle's least time is at least as late
                bar, stale = _rebar(v, rank, at, bar, scratch), False
                continue
            stale = _lower(v, c, cand[k], dist, num, den, apr, inv, offset, times, bar) or stale
            k += 1
        if rank == 0:
            count = 0
            for i in range(members):
                if v[i] <= at:
                    count += 1
            out[c] = count
        else:
            out[c] = _rebar(v, rank, at, bar, scratch) if stale else bar


# Above these, d * den could leave int64: such an obstacle's members are built one by one.
_EXACT_LIMIT = 2**31


def _varying(
    model: ObstacleModel, models: Sequence[ObstacleModel], walls: BoolGrid
) -> VaryingObstacle | IntArray:
    """The obstacle as a VaryingObstacle, or (huge numbers) as a (K, cells) stack of fields."""
    hops = obstacle_occupancy(dataclasses.replace(model, rate=Fraction(1), appears_at=0), walls)
    hops = hops.reshape(-1)
    reach = int(np.max(hops, initial=-1, where=hops < NEVER))  # no copy of the finite ones
    big = max((max(m.rate.numerator, m.rate.denominator) for m in models), default=1)
    if big < _EXACT_LIMIT and reach < _EXACT_LIMIT:
        return VaryingObstacle(
            distance=hops,
            num=np.array([m.rate.numerator for m in models], dtype=np.int64),
            den=np.array([m.rate.denominator for m in models], dtype=np.int64),
            appears_at=np.array([m.appears_at for m in models], dtype=np.int64),
        )
    return np.stack([obstacle_occupancy(m, walls).reshape(-1) for m in models])


def varying_obstacles(
    walls: BoolGrid, obstacles: Sequence[Sequence[ObstacleModel]]
) -> tuple[list[VaryingObstacle], list[IntArray]]:
    """The obstacles of ``obstacles`` that vary (K models each), each resolved once."""
    plain: list[VaryingObstacle] = []
    stacks: list[IntArray] = []
    for models in obstacles:
        if len(models) > 1:
            got = _varying(models[0], models, walls)
            (plain if isinstance(got, VaryingObstacle) else stacks).append(got)  # type: ignore[arg-type]
    return plain, stacks


def member_fields(
    walls: BoolGrid,
    obstacles: Sequence[Sequence[ObstacleModel]],
    hazards: Sequence[Sequence[IntArray]],
    members: int,
) -> MemberFields:
    """T_0 .. T_{K-1} of walls, obstacles and hazard occupancies (already in steps).

    Each entry of ``obstacles`` / ``hazards`` is one value shared by every member (a list of
    one) or one per member (a list of K). The shared ones are built into one field once; a
    varying obstacle costs one hop count, whatever K.
    """
    shared_obstacles = [o[0] for o in obstacles if len(o) == 1]
    shared_hazards = [h[0] for h in hazards if len(h) == 1]
    base = build_field(walls, shared_obstacles, shared_hazards).reshape(-1)
    plain, stacks = varying_obstacles(walls, obstacles)
    per_member = [np.stack([x.reshape(-1) for x in h]) for h in hazards if len(h) > 1]
    return MemberFields(walls.shape, members, base, tuple(plain), tuple(per_member + stacks))


def confidence_rank(members: int, confidence: float) -> int:
    """r = K - ceil(q K) + 1 (1-based), with q read as the exact decimal written."""
    q = Fraction(repr(float(confidence)))
    if not 0 < q <= 1:
        raise ScenarioError(
            f"confidence must be in (0, 1], got {confidence!r}", field="planner.confidence"
        )
    return members - math.ceil(q * members) + 1


def order_statistic(fields: IntArray, rank: int) -> IntArray:
    """Cell by cell, the ``rank``-th smallest (1-based) over the first axis of ``fields``."""
    members = fields.shape[0]
    if not 1 <= rank <= members:
        raise ValueError(f"rank {rank} is not one of 1..{members}")
    flat = np.ascontiguousarray(fields, dtype=np.int64).reshape(members, -1)
    stacked = MemberFields((1, flat.shape[1]), members, np.full(flat.shape[1], NEVER), (), (flat,))
    return stacked.order_statistic(rank).reshape(fields.shape[1:])


def confidence_field(fields: IntArray, confidence: float) -> IntArray:
    """T_q: the planning field at confidence q over member fields (K, height, width)."""
    return order_statistic(fields, confidence_rank(fields.shape[0], confidence))


def probability_at(fields: IntArray | MemberFields, at: int) -> FloatArray:
    """The fraction of members occupying each cell at time ``at``: float (height, width)."""
    if isinstance(fields, MemberFields):
        return fields.probability_at(at)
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

"""The safety verdict: a trajectory checked against the true world, surprises included.

It reads nothing the planner computed except the trajectory itself: the occupancy-time fields it
is given are built from every obstacle and every event (one per ensemble member), and the
robot's moves from its scenario.

Every check is about (t, c) pairs: the cell the robot stands on at each t and, for a unit
diagonal move into t without corner cutting, the two side cells (SPEC section 3). A pair is a
collision when ``T(c) <= t``; its margin is ``T(c) - t - 1`` (SPEC section 9).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from caplan.ensemble import MemberFields
from caplan.field import NEVER
from caplan.result import AgentConflict, Collision, Verified
from caplan.scenario import Cell

__all__ = [
    "CELLS_PER_CALL",
    "SHORT_TRAJECTORY",
    "CheckedPairs",
    "Fields",
    "agent_conflicts",
    "cells_array",
    "checked_pairs",
    "first_collision",
    "illegal_move",
    "interval_margins",
    "min_margin",
    "path_length",
    "short_min_margin",
    "short_verdict",
    "verify",
    "verify_fleet",
    "verify_members",
]

IntArray = npt.NDArray[np.int64]


# Cells converted per numpy call, either way (see also ``caplan.engine``): numpy holds the GIL
# through one conversion, and 10^6 cells at once kept every other thread (the service's event
# loop) waiting for half a second.
CELLS_PER_CALL = 8192


def cells_array(cells: Sequence[Cell] | IntArray) -> IntArray:
    """``cells`` as an (n, 2) int64 array, converted ``CELLS_PER_CALL`` at a time."""
    if isinstance(cells, np.ndarray):
        return cells.astype(np.int64, copy=False).reshape(-1, 2)
    out = np.empty((len(cells), 2), dtype=np.int64)
    for i in range(0, len(cells), CELLS_PER_CALL):
        out[i : i + CELLS_PER_CALL] = cells[i : i + CELLS_PER_CALL]
    return out


def path_length(cells: IntArray) -> float:
    """The Euclidean length of the moves along (n, 2) ``cells``."""
    if len(cells) < 2:
        return 0.0
    step = np.diff(cells, axis=0)
    return float(np.hypot(step[:, 0], step[:, 1]).sum())


@dataclass(frozen=True)
class CheckedPairs:
    """The (t, c) pairs SPEC section 3 asks to be free, in the order a collision is reported:
    by time, then the cell stood on, then the side cells (x-side first)."""

    time: IntArray
    x: IntArray
    y: IntArray


def checked_pairs(trajectory: Sequence[Cell] | IntArray, corner_cutting: bool) -> CheckedPairs:
    """Every (t, c) the rules check for ``trajectory`` (vectorised: paths can be long).

    Laid out as a (time, 3) table - the cell stood on, the x-side, the y-side - and read row by
    row where a pair exists: that is the report order, with no sort.
    """
    pts = cells_array(trajectory)
    n = len(pts)
    times = np.arange(n, dtype=np.int64)
    if corner_cutting or n < 2:
        return CheckedPairs(times, pts[:, 0].copy(), pts[:, 1].copy())
    step = pts[1:] - pts[:-1]
    diag = (np.abs(step[:, 0]) == 1) & (np.abs(step[:, 1]) == 1)
    if not diag.any():
        return CheckedPairs(times, pts[:, 0].copy(), pts[:, 1].copy())
    xs = np.empty((n, 3), dtype=np.int64)
    ys = np.empty((n, 3), dtype=np.int64)
    xs[:, 0], ys[:, 0] = pts[:, 0], pts[:, 1]
    # Into t by a unit diagonal from (px, py) to (x, y): the x-side (x, py), the y-side (px, y).
    xs[1:, 1], ys[1:, 1] = pts[1:, 0], pts[:-1, 1]
    xs[1:, 2], ys[1:, 2] = pts[:-1, 0], pts[1:, 1]
    keep = np.ones((n, 3), dtype=np.bool_)
    keep[0, 1:] = False
    keep[1:, 1] = keep[1:, 2] = diag
    return CheckedPairs(np.repeat(times, 3).reshape(n, 3)[keep], xs[keep], ys[keep])


Fields = IntArray | Sequence[IntArray] | MemberFields
"""One field (height, width), a stack (K, height, width), or an ensemble's MemberFields."""


def _times_at(pairs: CheckedPairs, fields: IntArray | MemberFields) -> IntArray:
    """T of every member at every pair, shape (members, pairs); off the grid counts as 0."""
    height, width = fields.shape[-2:]
    inside = (pairs.x >= 0) & (pairs.x < width) & (pairs.y >= 0) & (pairs.y < height)
    members = fields.members if isinstance(fields, MemberFields) else fields.shape[0]
    out = np.zeros((members, len(pairs.time)), dtype=np.int64)
    if isinstance(fields, MemberFields):
        out[:, inside] = fields.values_at(pairs.x[inside], pairs.y[inside])
    else:
        out[:, inside] = fields[:, pairs.y[inside], pairs.x[inside]]
    return out


def _stacked(fields: Fields) -> IntArray | MemberFields:
    if isinstance(fields, MemberFields):
        return fields
    arr = np.asarray(fields, dtype=np.int64)
    return arr[np.newaxis] if arr.ndim == 2 else arr


def _least_margin(times_at: IntArray, pairs: CheckedPairs) -> int | None:
    """min of T - t - 1 over pairs ever occupied, on the earliest member at each pair."""
    earliest = times_at.min(axis=0)
    occupied = earliest < NEVER
    if not occupied.any():
        return None
    return int((earliest[occupied] - pairs.time[occupied] - 1).min())


def _collisions(times_at: IntArray, pairs: CheckedPairs) -> list[Collision | None]:
    """Each member's first collision (None where it survives)."""
    hit = times_at <= pairs.time
    out: list[Collision | None] = []
    for member, row in enumerate(hit):
        where = np.flatnonzero(row)
        if where.size == 0:
            out.append(None)
            continue
        i = int(where[0])
        cell = (int(pairs.x[i]), int(pairs.y[i]))
        out.append(Collision(time=int(pairs.time[i]), cell=cell, member=member))
    return out


def first_collision(
    trajectory: Sequence[Cell], true_field: IntArray, corner_cutting: bool
) -> Collision | None:
    """The first (time, cell) where the robot stands on, or cuts the corner of, an occupied cell."""
    pairs = checked_pairs(trajectory, corner_cutting)
    return _collisions(_times_at(pairs, _stacked(true_field)), pairs)[0]


# Below this many cells a plain loop beats numpy's per-call cost (a replan executes a few moves).
SHORT_TRAJECTORY = 48


def min_margin(
    trajectory: Sequence[Cell] | IntArray, fields: Fields, corner_cutting: bool
) -> int | None:
    """``verified.min_margin`` of ``trajectory`` (cells, or an (n, 2) array) against one field
    or a stack of member fields."""
    if isinstance(fields, np.ndarray) and fields.ndim == 2 and len(trajectory) <= SHORT_TRAJECTORY:
        return short_min_margin(trajectory, fields, corner_cutting)
    pairs = checked_pairs(trajectory, corner_cutting)
    return _least_margin(_times_at(pairs, _stacked(fields)), pairs)


def short_min_margin(
    trajectory: Sequence[Cell] | IntArray, field: IntArray, corner_cutting: bool
) -> int | None:
    """``min_margin`` against one field, pair by pair in Python (for short trajectories)."""
    return short_verdict(trajectory, field, corner_cutting)[1]


def short_verdict(
    trajectory: Sequence[Cell] | IntArray, field: IntArray, corner_cutting: bool
) -> tuple[Collision | None, int | None]:
    """The first collision and the least margin against one field (height, width), pair by
    pair in Python: for short trajectories numpy's cost per call is more than the work."""
    height, width = field.shape
    least: int | None = None
    hit: Collision | None = None
    px = py = 0
    # Python ints: the arithmetic below on numpy scalars took 2.5 times as long.
    steps = trajectory.tolist() if isinstance(trajectory, np.ndarray) else trajectory
    for t, (x, y) in enumerate(steps):
        cells = [(int(x), int(y))]
        if t > 0 and not corner_cutting and abs(x - px) == 1 and abs(y - py) == 1:
            cells += [(int(x), int(py)), (int(px), int(y))]
        for cx, cy in cells:
            occupied = field.item(cy, cx) if 0 <= cx < width and 0 <= cy < height else 0
            if occupied < NEVER and (least is None or occupied - t - 1 < least):
                least = occupied - t - 1
            if hit is None and occupied <= t:
                hit = Collision(time=t, cell=(cx, cy), member=0)
        px, py = x, y
    return hit, least


def _single_field(fields: IntArray | MemberFields) -> IntArray | None:
    """The one member's field (height, width) when that is all there is, else None."""
    if isinstance(fields, MemberFields):
        alone = fields.members == 1 and not fields.obstacles and not fields.hazards
        return fields.base.reshape(fields.shape) if alone else None
    return fields[0] if fields.ndim == 3 and fields.shape[0] == 1 else None


def interval_margins(
    trajectory: Sequence[Cell],
    fields: Fields,
    corner_cutting: bool,
    spans: Sequence[tuple[int, int]],
) -> list[int | None]:
    """The least margin over the pairs at times ``begin < t <= end`` of each span ``(begin,
    end)`` (the moves an interval executed); None where none of them is ever occupied."""
    pairs = checked_pairs(trajectory, corner_cutting)
    earliest = _times_at(pairs, _stacked(fields)).min(axis=0)
    margin = np.where(earliest < NEVER, earliest - pairs.time - 1, NEVER)
    # pairs are sorted by time: each span is one slice
    out: list[int | None] = []
    for begin, end in spans:
        lo, hi = np.searchsorted(pairs.time, [begin + 1, end + 1])
        least = int(margin[lo:hi].min()) if hi > lo else int(NEVER)
        out.append(None if least >= NEVER else least)
    return out


def illegal_move(trajectory: Sequence[Cell], offsets: IntArray) -> int | None:
    """The first time t whose move from t-1 is neither a wait nor one of the robot's offsets."""
    allowed = {(int(dx), int(dy)) for dx, dy in offsets} | {(0, 0)}
    for t in range(1, len(trajectory)):
        step = (trajectory[t][0] - trajectory[t - 1][0], trajectory[t][1] - trajectory[t - 1][1])
        if step not in allowed:
            return t
    return None


def _member_verdict(
    trajectory: Sequence[Cell] | IntArray, fields: IntArray | MemberFields, corner_cutting: bool
) -> tuple[list[Collision | None], int | None]:
    """Each member's first collision and the least margin, of one trajectory."""
    single = _single_field(fields)
    if single is not None and len(trajectory) <= SHORT_TRAJECTORY:
        hit, least = short_verdict(trajectory, single, corner_cutting)
        return [hit], least
    pairs = checked_pairs(trajectory, corner_cutting)
    times_at = _times_at(pairs, fields)
    return _collisions(times_at, pairs), _least_margin(times_at, pairs)


def verify_members(
    trajectory: Sequence[Cell] | IntArray, member_fields: Fields, corner_cutting: bool
) -> Verified:
    """The verdict against every member's true world (SPEC section 10); one field is K = 1.

    ``first_collision`` is the earliest over members (the lowest member on a tie).
    """
    hits, least = _member_verdict(trajectory, _stacked(member_fields), corner_cutting)
    return _verdict(hits, least)


def _verdict(hits: list[Collision | None], least: int | None) -> Verified:
    found = [h for h in hits if h is not None]
    first = min(found, key=lambda h: (h.time, h.member)) if found else None
    safe = len(hits) - len(found)
    return Verified(
        collision_free=not found,
        first_collision=first,
        min_margin=least,
        members_safe=safe,
        survival=safe / len(hits),
    )


def verify_fleet(
    trajectories: Sequence[Sequence[Cell]],
    stays: Sequence[bool],
    ids: Sequence[str],
    member_fields: Fields,
    corner_cutting: bool,
) -> tuple[Verified, list[Verified]]:
    """The verdict on a fleet (SPEC section 11) and each agent's own hazard verdict.

    Each agent's trajectory ends at its arrival (hazards bind it until then) or where its run
    ended. ``stays[i]``: after its last cell agent i stays there for ever (``stay``, or it
    never arrived); else it is gone (``leave``). The fleet is collision free when no two agents
    conflict and no agent meets a hazard in any member; ``members_safe`` counts the members in
    which every agent survives, ``first_collision`` is the earliest over agents and members.
    """
    per_agent = _fleet_verdicts(trajectories, _stacked(member_fields), corner_cutting)
    own = [_verdict(hits, least) for hits, least in per_agent]
    conflicts = agent_conflicts(trajectories, stays, ids)
    members = len(per_agent[0][0]) if per_agent else 1
    safe = sum(all(hits[m] is None for hits, _ in per_agent) for m in range(members))
    found = [
        (h.time, h.member or 0, i, h)
        for i, v in enumerate(own)
        if (h := v.first_collision) is not None
    ]
    first = None
    if found:
        _, _, i, hit = min(found, key=lambda f: f[:3])
        first = hit.model_copy(update={"agent": ids[i]})
    margins = [v.min_margin for v in own if v.min_margin is not None]
    verdict = Verified(
        collision_free=not found and not conflicts,
        first_collision=first,
        min_margin=min(margins) if margins else None,
        members_safe=safe,
        survival=safe / members,
        agent_conflicts=conflicts,
    )
    return verdict, own


def _fleet_verdicts(
    trajectories: Sequence[Sequence[Cell]], fields: IntArray | MemberFields, corner_cutting: bool
) -> list[tuple[list[Collision | None], int | None]]:
    """``_member_verdict`` of every trajectory, the fields read once for all of them."""
    pairs = [checked_pairs(tr, corner_cutting) for tr in trajectories]
    if not pairs:
        return []
    every = CheckedPairs(
        np.concatenate([p.time for p in pairs]),
        np.concatenate([p.x for p in pairs]),
        np.concatenate([p.y for p in pairs]),
    )
    times_at = _times_at(every, fields)
    out = []
    begin = 0
    for one in pairs:
        end = begin + len(one.time)
        mine = times_at[:, begin:end]
        out.append((_collisions(mine, one), _least_margin(mine, one)))
        begin = end
    return out


def agent_conflicts(
    trajectories: Sequence[Sequence[Cell]], stays: Sequence[bool], ids: Sequence[str]
) -> list[AgentConflict]:
    """Every vertex and swap conflict between agents, from their trajectories alone.

    Two agents on one cell at t conflict (reported once, at the first t of a run of such
    steps); so do two agents that swap cells between t and t + 1. Ordered by time, then the
    agents' places in the list, a vertex conflict before a swap. Each time step is one numpy
    pass over every agent; only the cells found shared are looked at one by one.
    """
    pos, width = _positions(trajectories, stays)
    found: list[tuple[int, int, int, int, AgentConflict]] = []
    sharing_before: set[tuple[int, int]] = set()
    for t in range(pos.shape[0]):
        sharing = _pairs_on_one_cell(pos[t])
        for a, b in sorted(sharing - sharing_before):
            cell = _cell_of(int(pos[t, a]), width)
            found.append((t, a, b, 0, AgentConflict(time=t, agents=(ids[a], ids[b]), cell=cell)))
        sharing_before = sharing
        if t + 1 < pos.shape[0]:
            for a, b in _swapping(pos[t], pos[t + 1]):
                edge = (_cell_of(int(pos[t, a]), width), _cell_of(int(pos[t, b]), width))
                conflict = AgentConflict(time=t, agents=(ids[a], ids[b]), edge=edge)
                found.append((t, a, b, 1, conflict))
    found.sort(key=lambda f: f[:4])
    return [f[4] for f in found]


def _positions(
    trajectories: Sequence[Sequence[Cell]], stays: Sequence[bool]
) -> tuple[IntArray, int]:
    """Where each agent stands at each time, (time, agent), as the cell number y * width + x:
    its trajectory, then its last cell (``stays``) or -1 (gone)."""
    horizon = max((len(tr) for tr in trajectories), default=0)
    width = 1 + max((c[0] for tr in trajectories for c in tr), default=0)
    pos = np.full((horizon, len(trajectories)), -1, dtype=np.int64)
    for i, (tr, stay) in enumerate(zip(trajectories, stays, strict=True)):
        if not tr:
            continue
        cells = np.asarray(tr, dtype=np.int64).reshape(-1, 2)
        numbers = cells[:, 1] * width + cells[:, 0]
        pos[: len(numbers), i] = numbers
        if stay:
            pos[len(numbers) :, i] = numbers[-1]
    return pos, width


def _cell_of(number: int, width: int) -> Cell:
    return (number % width, number // width)


def _pairs_on_one_cell(row: IntArray) -> set[tuple[int, int]]:
    """Pairs a < b of agents on one cell (gone agents, -1, share nothing)."""
    present = np.flatnonzero(row >= 0)
    cells = row[present]
    unique, counts = np.unique(cells, return_counts=True)
    shared = unique[counts > 1]
    out: set[tuple[int, int]] = set()
    for cell in shared:
        group = present[cells == cell].tolist()
        out.update((a, b) for k, a in enumerate(group) for b in group[k + 1 :])
    return out


def _swapping(now: IntArray, later: IntArray) -> list[tuple[int, int]]:
    """Pairs a < b with a going p -> q and b going q -> p between two times (p != q)."""
    movers = np.flatnonzero((now >= 0) & (later >= 0) & (now != later))
    if len(movers) < 2:
        return []
    scale = int(max(now.max(), later.max())) + 1
    forward = now[movers] * scale + later[movers]
    backward = later[movers] * scale + now[movers]
    common = np.intersect1d(forward, backward)
    out: list[tuple[int, int]] = []
    for key in common.tolist():
        goers = movers[forward == key].tolist()
        comers = movers[backward == key].tolist()
        out.extend((a, b) for a in goers for b in comers if a < b)
        out.extend((b, a) for a in goers for b in comers if b < a)
    return sorted(set(out))


def verify(trajectory: Sequence[Cell], true_field: IntArray, corner_cutting: bool) -> Verified:
    """The verdict against one true world (an ensemble of one)."""
    return verify_members(trajectory, true_field, corner_cutting)

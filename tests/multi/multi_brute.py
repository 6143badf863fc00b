"""Slow, obviously correct twins of the multi-agent searches, for the tests only.

Worlds are drawn as plain sets: reserved vertices ``(cell, t)``, reserved moves
``(a, b, t)`` and stays ``cell -> t`` on the flat cells of a ``Space``.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

from caplan.multi.reservations import Reservations
from caplan.multi.space import Space

Joint = tuple[tuple[int | None, ...], tuple[bool, ...]]

__all__ = ["Booked", "bfs_arrival", "joint_optimum", "valid_single_path"]


@dataclass
class Booked:
    vertices: set[tuple[int, int]] = field(default_factory=set)
    edges: set[tuple[int, int, int]] = field(default_factory=set)
    stays: dict[int, int] = field(default_factory=dict)

    def reserved(self, c: int, t: int) -> bool:
        return (c, t) in self.vertices or self.stays.get(c, 10**18) <= t

    def can_stay(self, c: int, t: int) -> bool:
        return c not in self.stays and not any(v == c and s >= t for v, s in self.vertices)

    def table(self) -> Reservations:
        res = Reservations()
        for c, t in self.vertices:
            res.reserve_vertex(c, t)
        for a, b, t in self.edges:
            res.reserve_edge(a, b, t)
        for c, t in self.stays.items():
            res.reserve_stay(c, t)
        return res


def _steps_from(space: Space, booked: Booked, c: int, t: int) -> list[int]:
    """Cells the agent may stand on at t + 1 coming from c at t (a wait included)."""
    out = []
    if space.free_at(c, t + 1) and not booked.reserved(c, t + 1):
        out.append(c)
    for k, step in enumerate(space.steps):
        q = c + step
        if not space.move_ok(c, k, t + 1) or booked.reserved(q, t + 1):
            continue
        if (q, c, t) in booked.edges:
            continue
        out.append(q)
    return out


def bfs_arrival(
    space: Space,
    start: int,
    goals: Sequence[int],
    booked: Booked,
    *,
    stay: bool,
    t0: int,
    max_time: int,
) -> int | None:
    """Earliest arrival by breadth-first search over (cell, time), one layer per step."""
    if not space.free_at(start, t0) or booked.reserved(start, t0):
        return None
    layer = {start}
    for t in range(t0, max_time + 1):
        if any(c in goals and (not stay or booked.can_stay(c, t)) for c in layer):
            return t
        layer = {q for c in layer for q in _steps_from(space, booked, c, t)}
    return None


def valid_single_path(
    space: Space,
    path: Sequence[int],
    goals: Sequence[int],
    booked: Booked,
    *,
    stay: bool,
    t0: int,
) -> bool:
    """Each step is a wait or a move that is valid against the field and the reservations."""
    if not space.free_at(path[0], t0) or booked.reserved(path[0], t0):
        return False
    for i in range(len(path) - 1):
        if path[i + 1] not in _steps_from(space, booked, path[i], t0 + i):
            return False
    end = path[-1]
    if end not in goals or (stay and not booked.can_stay(end, t0 + len(path) - 1)):
        return False
    # with leave, the first goal the agent stands on is its exit
    return stay or not any(c in goals for c in path[:-1])


def joint_optimum(
    space: Space,
    starts: Sequence[int],
    goals: Sequence[Sequence[int]],
    booked: Booked,
    *,
    stay: bool,
    max_time: int,
) -> int | None:
    """Least sum of arrival times of all agents together (t0 = 0), by a layered joint search.

    A joint state is every agent's cell (None once gone through an exit) and which agents are
    done; an agent on one of its goals may declare itself done (with ``stay`` it then never
    moves again; with ``leave`` it must, and is gone). Every step costs one per agent not done.
    """
    n = len(starts)
    for c in starts:
        if not space.free_at(c, 0) or booked.reserved(c, 0):
            return None
    layer: dict[Joint, int] = {}
    for init in _declarations(tuple(starts), (False,) * n, goals, booked, stay, 0):
        layer[init] = 0
    best: int | None = None
    for t in range(max_time + 1):
        for (_, done), cost in layer.items():
            if all(done) and (best is None or cost < best):
                best = cost
        if best is not None and all(
            cost + sum(not d for d in st[1]) >= best for st, cost in layer.items() if not all(st[1])
        ):
            return best
        if t == max_time:
            break
        nxt: dict[Joint, int] = {}
        for (cells, done), cost in layer.items():
            if all(done):
                continue
            step_cost = cost + sum(not d for d in done)
            options = [
                [cells[i]] if done[i] else _steps_from(space, booked, cells[i], t)  # type: ignore[arg-type]
                for i in range(n)
            ]
            for combo in itertools.product(*options):
                if _clash(cells, combo, done, stay):
                    continue
                for state in _declarations(combo, done, goals, booked, stay, t + 1):
                    if nxt.get(state, 10**18) > step_cost:
                        nxt[state] = step_cost
        layer = nxt
    return best


def _declarations(
    cells: tuple[int | None, ...],
    done: tuple[bool, ...],
    goals: Sequence[Sequence[int]],
    booked: Booked,
    stay: bool,
    t: int,
) -> list[tuple[tuple[int | None, ...], tuple[bool, ...]]]:
    """Every way the agents on their goals at t may end (stay: choose; leave: must)."""
    choices = []
    for i, c in enumerate(cells):
        if done[i] or c not in goals[i]:
            choices.append([(c, done[i])])
        elif stay:
            options = [(c, False)]
            if booked.can_stay(c, t):  # type: ignore[arg-type]
                options.append((c, True))
            choices.append(options)
        else:
            choices.append([(None, True)])
    out = []
    for combo in itertools.product(*choices):
        out.append((tuple(c for c, _ in combo), tuple(d for _, d in combo)))
    return out


def _clash(
    before: tuple[int | None, ...],
    after: tuple[int | None, ...],
    done: tuple[bool, ...],
    stay: bool,
) -> bool:
    """Two agents on one cell, or two swapping, between these two joint positions."""
    n = len(after)
    for i in range(n):
        for j in range(i + 1, n):
            if after[i] is None or after[j] is None:
                continue
            if after[i] == after[j]:
                return True
            if before[i] == after[j] and before[j] == after[i] and before[i] != before[j]:
                return True
    return False

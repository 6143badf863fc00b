"""Multi-valued decision diagrams: every (cell, time) on some cheapest path of one agent.

CBS uses them to tell a conflict's kind (Boyarski et al., IJCAI 2015): a conflict is cardinal
for an agent when every cheapest path of that agent passes through it, which is when the
diagram has that one cell at that time (both cells of the move, for a swap).
"""

from __future__ import annotations

from collections.abc import Sequence

from caplan.multi.reservations import Reservations
from caplan.multi.space import Space

__all__ = ["build_mdd", "successors"]


def successors(space: Space, table: Reservations, c: int, t: int) -> list[int]:
    """Cells the agent may stand on at ``t + 1`` coming from ``c`` at ``t`` (waiting included)."""
    out = []
    t1 = t + 1
    if space.free_at(c, t1) and not table.vertex_reserved(c, t1):
        out.append(c)
    for k, step in enumerate(space.steps):
        q = c + step
        if (
            space.move_ok(c, k, t1)
            and not table.vertex_reserved(q, t1)
            and not table.swap_blocked(c, q, t)
        ):
            out.append(q)
    return out


def build_mdd(
    space: Space,
    table: Reservations,
    start: int,
    goals: Sequence[int],
    heuristic: Sequence[int],
    *,
    stay: bool,
    t0: int,
    arrival: int,
) -> list[frozenset[int]]:
    """Level ``t - t0`` holds the cells at ``t`` on some path arriving at ``arrival``.

    Forward from the start, keeping cells from which a goal is still reachable in time
    (``t + h <= arrival``), then backward from the goals that can be arrived at ``arrival``.
    """
    goal_set = set(goals)
    forward: list[set[int]] = [{start}]
    for t in range(t0, arrival):
        level = set()
        for c in forward[-1]:
            if not stay and c in goal_set:
                continue  # with leave the agent would already be gone
            for q in successors(space, table, c, t):
                if t + 1 + heuristic[q] <= arrival:
                    level.add(q)
        forward.append(level)
    last = {c for c in forward[-1] if c in goal_set and (not stay or table.can_stay(c, arrival))}
    backward: list[frozenset[int]] = [frozenset(last)]
    for i in range(len(forward) - 2, -1, -1):
        t = t0 + i
        after = backward[-1]
        keep = frozenset(
            c
            for c in forward[i]
            if (stay or c not in goal_set)
            and any(q in after for q in successors(space, table, c, t))
        )
        backward.append(keep)
    backward.reverse()
    return backward

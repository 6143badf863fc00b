"""The safety verdict: a trajectory checked against the true world, surprises included.

It reads nothing the planner computed except the trajectory itself: the occupancy-time field it
is given is built from every obstacle and every event, and the robot's moves from its scenario.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from caplan.result import Collision, Verified
from caplan.scenario import Cell

__all__ = ["first_collision", "illegal_move", "verify"]

IntArray = npt.NDArray[np.int64]


def first_collision(
    trajectory: Sequence[Cell], true_field: IntArray, corner_cutting: bool
) -> Collision | None:
    """The first (time, cell) where the robot stands on, or cuts the corner of, an occupied cell."""
    height, width = true_field.shape

    def occupied(x: int, y: int, t: int) -> bool:
        return not (0 <= x < width and 0 <= y < height) or bool(true_field[y, x] <= t)

    for t, (x, y) in enumerate(trajectory):
        if occupied(x, y, t):
            return Collision(time=t, cell=(x, y))
        if t == 0 or corner_cutting:
            continue
        px, py = trajectory[t - 1]
        dx, dy = x - px, y - py
        if abs(dx) == 1 and abs(dy) == 1:
            for cx, cy in ((px + dx, py), (px, py + dy)):
                if occupied(cx, cy, t):
                    return Collision(time=t, cell=(cx, cy))
    return None


def illegal_move(trajectory: Sequence[Cell], offsets: IntArray) -> int | None:
    """The first time t whose move from t-1 is neither a wait nor one of the robot's offsets."""
    allowed = {(int(dx), int(dy)) for dx, dy in offsets} | {(0, 0)}
    for t in range(1, len(trajectory)):
        step = (trajectory[t][0] - trajectory[t - 1][0], trajectory[t][1] - trajectory[t - 1][1])
        if step not in allowed:
            return t
    return None


def verify(trajectory: Sequence[Cell], true_field: IntArray, corner_cutting: bool) -> Verified:
    hit = first_collision(trajectory, true_field, corner_cutting)
    return Verified(collision_free=hit is None, first_collision=hit)

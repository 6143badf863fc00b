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
    """The first (time, cell) where the robot stands on, or cuts the corner of, an occupied cell.

    Vectorised over the whole trajectory: the check runs on every result, paths can be long.
    """
    height, width = true_field.shape
    pts = np.asarray(trajectory, dtype=np.int64).reshape(-1, 2)
    times = np.arange(len(pts), dtype=np.int64)

    def occupied(xs: IntArray, ys: IntArray) -> npt.NDArray[np.bool_]:
        inside = (xs >= 0) & (xs < width) & (ys >= 0) & (ys < height)
        hit: npt.NDArray[np.bool_] = ~inside
        hit[inside] = true_field[ys[inside], xs[inside]] <= times[inside]
        return hit

    # Standing on an occupied cell at t; for a unit diagonal move into t, a side cell occupied.
    stand = occupied(pts[:, 0], pts[:, 1])
    side_a = np.zeros(len(pts), dtype=np.bool_)
    side_b = np.zeros(len(pts), dtype=np.bool_)
    if not corner_cutting and len(pts) > 1:
        step = np.vstack([np.zeros((1, 2), dtype=np.int64), np.diff(pts, axis=0)])
        diag = (np.abs(step[:, 0]) == 1) & (np.abs(step[:, 1]) == 1)
        prev = np.vstack([pts[:1], pts[:-1]])
        side_a = diag & occupied(prev[:, 0] + step[:, 0], prev[:, 1])
        side_b = diag & occupied(prev[:, 0], prev[:, 1] + step[:, 1])
    bad = np.flatnonzero(stand | side_a | side_b)
    if bad.size == 0:
        return None
    t = int(bad[0])
    x, y = int(pts[t, 0]), int(pts[t, 1])
    if not stand[t]:
        px, py = int(pts[t - 1, 0]), int(pts[t - 1, 1])
        x, y = (x, py) if side_a[t] else (px, y)
    return Collision(time=t, cell=(x, y))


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

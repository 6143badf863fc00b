"""Built-in step policies: the paper's adaptive Ts, and a fixed Ts.

The paper (Charalampous et al., ACRI 2012, eqs. 6-8) writes Do(i, j) = dist(Oi, Oj)/2 * re(i)
and Vr(i) = dist(r, Oi)/2 * re(i), and calls both "the time in which obstacle i will reach half
the distance". With the rate in neighbourhood steps per time step a time is a distance divided by
the rate, so this module computes distance / 2 / rate. Distances are Euclidean, in cells, between
the obstacles' current extents (a disc around each seed's centroid that holds what the obstacle
occupies now), so that an obstacle that has already grown towards the robot counts as nearer.
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field

from caplan.plugin import ObstacleView, StepContext, StepDecision, StepPolicyPlugin

__all__ = ["Fixed", "FixedParams", "Paper", "compress_path", "segments_cross"]

FloatArray = npt.NDArray[np.float64]


class FixedParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    steps: int = Field(default=5, ge=1, le=1_000_000, description="Ts, the same at every replan")


class Fixed(StepPolicyPlugin):
    name = "fixed"
    description = "The same Ts at every replan."
    Params = FixedParams

    def choose(self, ctx: StepContext) -> StepDecision:
        known = tuple(o.id for o in ctx.obstacles if o.appears_at <= ctx.time + self.params.steps)
        return StepDecision(self.params.steps, known)


def compress_path(path: npt.NDArray[np.int64]) -> FloatArray:
    """The corners of a cell path: straight runs become one segment (fewer segments to test)."""
    pts = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(pts) <= 2:
        return pts
    step = np.diff(pts, axis=0)
    turn = np.any(step[1:] != step[:-1], axis=1)
    keep = np.concatenate([[True], turn, [True]])
    corners: FloatArray = pts[keep]
    return corners


def _orient(
    ax: FloatArray, ay: FloatArray, bx: FloatArray, by: FloatArray, cx: FloatArray, cy: FloatArray
) -> FloatArray:
    return np.sign((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))


def segments_cross(a: FloatArray, b: FloatArray, polyline: FloatArray) -> npt.NDArray[np.bool_]:
    """For segments ``a[k]-b[k]`` (arrays of shape (n, 2)): does each touch the polyline?"""
    hit = np.zeros(len(a), dtype=np.bool_)
    if len(polyline) < 2 or len(a) == 0:
        return hit
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    for (px, py), (qx, qy) in itertools.pairwise(polyline):
        o1 = _orient(ax, ay, bx, by, px, py)
        o2 = _orient(ax, ay, bx, by, qx, qy)
        o3 = _orient(px, py, qx, qy, ax, ay)
        o4 = _orient(px, py, qx, qy, bx, by)
        proper = (o1 * o2 <= 0) & (o3 * o4 <= 0)
        # Collinear pieces need their projections to overlap as well.
        collinear = (o1 == 0) & (o2 == 0)
        overlap = (
            (np.minimum(ax, bx) <= max(px, qx))
            & (min(px, qx) <= np.maximum(ax, bx))
            & (np.minimum(ay, by) <= max(py, qy))
            & (min(py, qy) <= np.maximum(ay, by))
        )
        hit |= proper & (~collinear | overlap)
    return hit


@functools.lru_cache(maxsize=64)
def _pairs(n: int) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
    """Every (i, j) with i < j < n, as two index arrays (the same n comes at every replan)."""
    ii, jj = np.triu_indices(n, k=1)
    return ii, jj


class Paper(StepPolicyPlugin):
    name = "paper"
    description = "Ts = min(Do, Vr) of Charalampous et al. (2012), with both of its reductions."

    def choose(self, ctx: StepContext) -> StepDecision:
        t = ctx.time
        rx, ry = ctx.position
        gx, gy = ctx.goal
        reach = float(
            np.max(np.maximum(np.abs(ctx.robot_offsets[:, 0]), np.abs(ctx.robot_offsets[:, 1])))
        )
        # Never predict past the earliest the robot could be at the goal: beyond it the prediction
        # only blocks cells the robot will have left (the paper's "best case").
        bound = max(1.0, math.ceil(max(abs(gx - rx), abs(gy - ry)) / reach))
        times: list[float] = [bound]

        live = [o for o in ctx.obstacles if o.still_growing(t)]
        live = self._drop_swallowed(live, t)
        considered: set[str] = set()

        # Reduction 1 excludes an obstacle from the whole step computation (the paper: "the
        # rest of the obstacles are excluded") when no segment joining it to another crosses the
        # path; Vr then counts only the obstacles left. A lone obstacle has no pairs: it counts.
        if len(live) >= 2:
            times.extend(self._pair_times(live, t, ctx, considered))
        else:
            considered.update(o.id for o in live)

        for o in live:
            if o.id not in considered:
                continue
            delay = max(0, o.appears_at - t)
            gap = max(0.0, math.dist((rx, ry), o.centroid) - o.radius(max(t, o.appears_at)))
            times.append(delay + gap / 2.0 / float(o.rate))

        if ctx.hazard_occupancy is not None:
            # A raster has no seed or rate; what matters is when it first reaches the robot's
            # path (its cell included), and we predict half that far, like Vr.
            path = ctx.path if len(ctx.path) else np.array([ctx.position])
            arrival = int(ctx.hazard_occupancy[path[:, 1], path[:, 0]].min())
            arrival = min(arrival, int(ctx.hazard_occupancy[ry, rx]))
            if arrival < ctx.max_time:
                times.append((arrival - t) / 2.0)

        steps = max(1, math.floor(min(times)))
        return StepDecision(steps, tuple(o.id for o in live if o.id in considered))

    @staticmethod
    def _drop_swallowed(obstacles: list[ObstacleView], t: int) -> list[ObstacleView]:
        """Reduction 2: an obstacle already inside a faster one is left to that one."""
        kept: list[ObstacleView] = []
        radius = {id(o): o.radius(t) for o in obstacles}  # once each, not once per pair
        speed = {id(o): float(o.rate) for o in obstacles}
        for j in obstacles:
            swallowed = any(
                i is not j
                and speed[id(i)] > speed[id(j)]
                and t >= i.appears_at
                and t >= j.appears_at
                and math.dist(i.centroid, j.centroid) + radius[id(j)] <= radius[id(i)]
                for i in obstacles
            )
            if not swallowed:
                kept.append(j)
        return kept

    @staticmethod
    def _pair_times(
        obstacles: list[ObstacleView], t: int, ctx: StepContext, considered: set[str]
    ) -> list[float]:
        """Reduction 1 then Do: only pairs whose joining segment crosses the robot's path."""
        n = len(obstacles)
        ii, jj = _pairs(n)
        centres = np.array([o.centroid for o in obstacles], dtype=np.float64)
        path = ctx.path if len(ctx.path) >= 2 else np.array([ctx.position, ctx.goal])
        crossing = segments_cross(centres[ii], centres[jj], compress_path(path))
        out: list[float] = []
        for i, j in zip(ii[crossing], jj[crossing], strict=True):
            a, b = obstacles[i], obstacles[j]
            ta, tb = max(t, a.appears_at), max(t, b.appears_at)
            gap = max(0.0, math.dist(a.centroid, b.centroid) - a.radius(ta) - b.radius(tb))
            # Do(i, j) and Do(j, i): each at its own rate, from when it exists.
            out.append(max(0, a.appears_at - t) + gap / 2.0 / float(a.rate))
            out.append(max(0, b.appears_at - t) + gap / 2.0 / float(b.rate))
            considered.update((a.id, b.id))
        return out

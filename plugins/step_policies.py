"""Built-in step policies: the paper's adaptive Ts, and a fixed Ts.

The paper (Charalampous et al., ACRI 2012, eqs. 6-8) writes Do(i, j) = dist(Oi, Oj)/2 * re(i)
and Vr(i) = dist(r, Oi)/2 * re(i), and calls both "the time in which obstacle i will reach half
the distance". A time is a distance divided by a speed, so this module computes distance / 2 /
speed, where the speed is the front's: ``rate`` (neighbourhood steps per time step) times how far
one step of the obstacle's neighbourhood reaches (its longest offset, in cells). That is the
measure the extents use too, so two obstacles that make the same maps (Moore range 2 at rate 1,
Moore range 1 at rate 2) get the same Ts. Distances are Euclidean, in cells, between the
obstacles' current extents (a disc around each seed's centroid that holds what the obstacle
occupies now), so that an obstacle that has already grown towards the robot counts as nearer.

Reduction 1 (parameter ``reduction1``) reads one of two sentences of the paper:

* ``"pairs"`` (default): "in case the time to impact between the robot and an obstacle is
  smaller than the collision time between obstacles, this time interval is selected as the new
  time step, ensuring that robot will avoid impact". A pair whose joining segment does not cross
  the robot's path leaves Do; Vr keeps every obstacle.
* ``"obstacles"``: "only No - k obstacles need to be taken into account". An obstacle in no
  crossing pair leaves Vr as well (a lone obstacle, having no pairs, always counts).

Reduction 2 drops an obstacle that a faster front (by the speed above) already covers: every cell
the covered one may hold at t lies in the cells the other one surely holds at t.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field

from caplan.field import bfs_steps
from caplan.plugin import ObstacleView, StepContext, StepDecision, StepPolicyPlugin

__all__ = [
    "Fixed",
    "FixedParams",
    "Front",
    "Paper",
    "PaperParams",
    "compress_path",
    "segments_cross",
]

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
    cells = np.asarray(path).reshape(-1, 2)
    if len(cells) <= 2 or not np.issubdtype(cells.dtype, np.integer):
        return _corners(np.asarray(path, dtype=np.float64).reshape(-1, 2))
    # Integer cells: the steps are exact in integers too, and far cheaper than in floats.
    step = cells[1:] - cells[:-1]
    keep = np.ones(len(cells), dtype=np.bool_)
    keep[1:-1] = (step[1:] != step[:-1]).any(axis=1)
    corners: FloatArray = cells[keep].astype(np.float64)
    return corners


def _corners(pts: FloatArray) -> FloatArray:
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


# Segment tests per block of polyline pieces: pairs x pieces stays small in memory.
_BLOCK = 1 << 16
# Up to this many segment-piece tests, plain Python is faster than numpy's per-call cost.
_FEW = 64


def segments_cross(a: FloatArray, b: FloatArray, polyline: FloatArray) -> npt.NDArray[np.bool_]:
    """For segments ``a[k]-b[k]`` (arrays of shape (n, 2)): does each touch the polyline?

    Every segment against every piece of the polyline at once (a piece per column), in blocks of
    pieces, rather than a Python loop over the pieces.
    """
    hit = np.zeros(len(a), dtype=np.bool_)
    if len(polyline) < 2 or len(a) == 0:
        return hit
    if len(a) * (len(polyline) - 1) <= _FEW:
        return np.array(_few_cross(a.tolist(), b.tolist(), polyline.tolist()), dtype=np.bool_)
    ax, ay, bx, by = (v[:, None] for v in (a[:, 0], a[:, 1], b[:, 0], b[:, 1]))
    per_block = max(1, _BLOCK // len(a))
    for lo in range(0, len(polyline) - 1, per_block):
        piece = polyline[lo : lo + per_block + 1]
        hit |= _touches(ax, ay, bx, by, piece[:-1], piece[1:]).any(axis=1)
    return hit


def _few_cross(
    a: Sequence[Sequence[float]], b: Sequence[Sequence[float]], polyline: Sequence[Sequence[float]]
) -> list[bool]:
    """``segments_cross`` in Python floats (the same IEEE arithmetic), for few tests: numpy's
    cost per call is more than the tests themselves then."""
    pieces = list(itertools.pairwise(polyline))
    return [
        any(_touch(ax, ay, bx, by, p, q) for p, q in pieces)
        for (ax, ay), (bx, by) in zip(a, b, strict=True)
    ]


def _sign(v: float) -> int:
    return (v > 0) - (v < 0)


def _touch(
    ax: float, ay: float, bx: float, by: float, p: Sequence[float], q: Sequence[float]
) -> bool:
    (px, py), (qx, qy) = p, q
    o1 = _sign((bx - ax) * (py - ay) - (by - ay) * (px - ax))
    o2 = _sign((bx - ax) * (qy - ay) - (by - ay) * (qx - ax))
    o3 = _sign((qx - px) * (ay - py) - (qy - py) * (ax - px))
    o4 = _sign((qx - px) * (by - py) - (qy - py) * (bx - px))
    if o1 * o2 > 0 or o3 * o4 > 0:
        return False
    if o1 != 0 or o2 != 0:
        return True
    # Collinear pieces need their projections to overlap as well.
    return (
        min(ax, bx) <= max(px, qx)
        and min(px, qx) <= max(ax, bx)
        and min(ay, by) <= max(py, qy)
        and min(py, qy) <= max(ay, by)
    )


def _touches(
    ax: FloatArray, ay: FloatArray, bx: FloatArray, by: FloatArray, p: FloatArray, q: FloatArray
) -> npt.NDArray[np.bool_]:
    """(segments, pieces): does segment a-b (columns of shape (n, 1)) touch piece p-q?"""
    px, py, qx, qy = p[None, :, 0], p[None, :, 1], q[None, :, 0], q[None, :, 1]
    o1 = _orient(ax, ay, bx, by, px, py)
    o2 = _orient(ax, ay, bx, by, qx, qy)
    o3 = _orient(px, py, qx, qy, ax, ay)
    o4 = _orient(px, py, qx, qy, bx, by)
    proper = (o1 * o2 <= 0) & (o3 * o4 <= 0)
    # Collinear pieces need their projections to overlap as well.
    collinear = (o1 == 0) & (o2 == 0)
    overlap = (
        (np.minimum(ax, bx) <= np.maximum(px, qx))
        & (np.minimum(px, qx) <= np.maximum(ax, bx))
        & (np.minimum(ay, by) <= np.maximum(py, qy))
        & (np.minimum(py, qy) <= np.maximum(ay, by))
    )
    touches: npt.NDArray[np.bool_] = proper & (~collinear | overlap)
    return touches


@functools.lru_cache(maxsize=64)
def _pairs(n: int) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
    """Every (i, j) with i < j < n, as two index arrays (the same n comes at every replan)."""
    ii, jj = np.triu_indices(n, k=1)
    return ii, jj


def _cells(steps: int, reach_sq: int) -> float:
    # sqrt(steps^2 * reach^2) from one exact integer: Moore range 2 for n steps and Moore range 1
    # for 2n steps then give the very same float, not two roundings of one value.
    return math.sqrt(steps * steps * reach_sq)


def _speed(rate: Fraction, reach_sq: int) -> float:
    """sqrt(rate^2 * reach^2), the square as one exact ratio of integers (what float() of the
    Fraction gives: int / int rounds correctly) without slow Fraction arithmetic."""
    if not isinstance(rate, Fraction):
        return math.sqrt(rate * rate * reach_sq)
    p, q = rate.numerator, rate.denominator
    return math.sqrt((p * p * reach_sq) / (q * q))


@dataclass(frozen=True, slots=True)
class Front:
    """One obstacle as the policy measures it at time ``t``, in cells and time steps."""

    view: ObstacleView
    speed: float  # cells per time step: rate x reach of one neighbourhood step
    extent: float  # radius of a disc about the centroid holding it when it next exists
    reserve: float  # how much farther it can still grow (inf when unbounded)
    delay: int  # time steps until it appears (0 once it exists)

    @classmethod
    def at(cls, view: ObstacleView, t: int) -> Front:
        # The longest offset, squared: an exact integer (the view's reach is its square root).
        reach_sq = round(view.ring_reach * view.ring_reach)
        when = max(t, view.appears_at)
        rings = max(view.rings(when), 0)
        reserve = math.inf
        if view.max_extent is not None:
            reserve = _cells(view.max_extent - rings, reach_sq)
        return cls(
            view=view,
            speed=_speed(view.rate, reach_sq),
            extent=view.seed_radius + _cells(rings, reach_sq),
            reserve=reserve,
            delay=when - t,
        )

    def time_to_cover(self, distance: float) -> float:
        """Time steps until this front has covered ``distance`` cells (inf if it never will)."""
        if distance > self.reserve or self.speed == 0.0:
            return math.inf
        return self.delay + distance / self.speed


class PaperParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    reduction1: Literal["pairs", "obstacles"] = Field(
        default="pairs",
        description=(
            "pairs: non-crossing pairs leave Do, Vr keeps every obstacle; obstacles: an obstacle "
            "in no crossing pair leaves Vr too"
        ),
    )


class Paper(StepPolicyPlugin):
    name = "paper"
    description = "Ts = min(Do, Vr) of Charalampous et al. (2012), with both of its reductions."
    Params = PaperParams

    def choose(self, ctx: StepContext) -> StepDecision:
        t = ctx.time
        times: list[float] = [_goal_bound(ctx)]
        fronts = [Front.at(o, t) for o in ctx.obstacles if o.still_growing(t)]
        fronts = _drop_covered(fronts, t, ctx)
        pairs = _crossing_pairs(fronts, ctx)
        for a, b in pairs:
            gap = max(0.0, math.dist(a.view.centroid, b.view.centroid) - a.extent - b.extent)
            # Do(i, j) and Do(j, i): each front covers half the gap at its own speed.
            times.extend((a.time_to_cover(gap / 2.0), b.time_to_cover(gap / 2.0)))
        paired = {f.view.id for pair in pairs for f in pair}
        if self.params.reduction1 == "pairs" or len(fronts) == 1:
            near = fronts
        else:
            near = [f for f in fronts if f.view.id in paired]
        times.extend(_robot_time(f, ctx.position) for f in near)
        hazard = _hazard_time(ctx)
        if hazard is not None:
            times.append(hazard)
        steps = max(1, math.floor(min(times)))
        named = paired | {f.view.id for f in near}
        return StepDecision(steps, tuple(f.view.id for f in fronts if f.view.id in named))


def _goal_bound(ctx: StepContext) -> float:
    """The fewest steps the robot needs to the goal: predicting further only closes cells it
    will have left (the paper's "best case")."""
    (rx, ry), (gx, gy) = ctx.position, ctx.goal
    reach = float(np.abs(ctx.robot_offsets).max())
    return max(1.0, math.ceil(max(abs(gx - rx), abs(gy - ry)) / reach))


def _robot_time(front: Front, position: tuple[int, int]) -> float:
    """Vr: the time for the front to cover half its gap to the robot."""
    gap = max(0.0, math.dist(position, front.view.centroid) - front.extent)
    return front.time_to_cover(gap / 2.0)


def _hazard_time(ctx: StepContext) -> float | None:
    """Half the time until a hazard raster reaches the robot's path (its cell included).

    A raster has no seed or rate; what matters is when it first reaches the path, and we predict
    half that far, like Vr."""
    if ctx.hazard_occupancy is None:
        return None
    rx, ry = ctx.position
    path = ctx.path if len(ctx.path) else np.array([ctx.position])
    arrival = int(ctx.hazard_occupancy[path[:, 1], path[:, 0]].min())
    arrival = min(arrival, int(ctx.hazard_occupancy[ry, rx]))
    return (arrival - ctx.time) / 2.0 if arrival < ctx.max_time else None


def _crossing_pairs(fronts: list[Front], ctx: StepContext) -> list[tuple[Front, Front]]:
    """Reduction 1: the pairs whose joining segment crosses the robot's current path."""
    if len(fronts) < 2:
        return []
    ii, jj = _pairs(len(fronts))
    path = ctx.path if len(ctx.path) >= 2 else np.array([ctx.position, ctx.goal])
    corners = compress_path(path)
    if len(ii) * (len(corners) - 1) <= _FEW:  # few tests: in Python, no arrays of centres
        pairs = list(itertools.combinations(range(len(fronts)), 2))  # triu_indices' order
        a = [fronts[i].view.centroid for i, _ in pairs]
        b = [fronts[j].view.centroid for _, j in pairs]
        hits = _few_cross(a, b, corners.tolist())
        return [(fronts[i], fronts[j]) for (i, j), hit in zip(pairs, hits, strict=True) if hit]
    centres = np.array([f.view.centroid for f in fronts], dtype=np.float64)
    crossing = segments_cross(centres[ii], centres[jj], corners)
    return [(fronts[i], fronts[j]) for i, j in zip(ii[crossing], jj[crossing], strict=True)]


def _drop_covered(fronts: list[Front], t: int, ctx: StepContext) -> list[Front]:
    """Reduction 2: an obstacle that a faster front already covers is left to that one."""
    if len(fronts) < 2:
        return fronts
    may = _may_cover_few(fronts, t) if len(fronts) <= _FEW_FRONTS else _may_cover(fronts, t)
    if not any(may):  # no pair worth a spread: nothing to set up
        return fronts
    cover = _Coverage(ctx, fronts, t)
    return [j for n, j in enumerate(fronts) if not any(cover(i, n) for i in may[n])]


# Up to this many fronts the pairs are tested in Python (numpy costs more per call than that).
_FEW_FRONTS = 6


def _may_cover(fronts: list[Front], t: int) -> list[list[int]]:
    """For each front j, the fronts i (ascending) that may cover it: i is faster, both exist,
    and j's centroid (inside the hull of its seeds, which a cover must hold) lies in i's disc.
    Only those pairs are worth a spread."""
    speed = np.array([f.speed for f in fronts])
    extent = np.array([f.extent for f in fronts])
    centres = np.array([f.view.centroid for f in fronts], dtype=np.float64)
    exists = np.array([t >= f.view.appears_at for f in fronts])
    gap = np.hypot(*(centres[:, None, :] - centres[None, :, :]).transpose(2, 0, 1))
    may = (speed[:, None] > speed[None, :]) & (gap <= extent[:, None]) & exists[:, None]
    may &= exists[None, :]
    return [np.flatnonzero(may[:, n]).tolist() for n in range(len(fronts))]


def _may_cover_few(fronts: list[Front], t: int) -> list[list[int]]:
    """``_may_cover`` pair by pair, with the same float64 arithmetic (numpy's hypot)."""
    exists = [t >= f.view.appears_at for f in fronts]
    out: list[list[int]] = []
    for j, b in enumerate(fronts):
        (bx, by), mine = b.view.centroid, []
        for i, a in enumerate(fronts):
            if exists[i] and exists[j] and a.speed > b.speed:
                (ax, ay) = a.view.centroid
                if float(np.hypot(ax - bx, ay - by)) <= a.extent:
                    mine.append(i)
        out.append(mine)
    return out


class _Coverage:
    """Does obstacle i surely hold, at t, every cell that obstacle j may hold then?

    j's cells are bounded from above by its spread through walls; i's from below by its spread
    around every cell that may be a wall (T = 0 and not a seed: the view does not say which
    cells are walls, nor whether an obstacle passes through them). So the answer is never "yes"
    too early; the one exception is a seed on a wall of an obstacle with through_walls false,
    which the view cannot tell from a seed on open ground. Each spread is done once per call of
    the policy, in the box under the obstacle's disc: every path of a spread stays in that disc.
    """

    def __init__(self, ctx: StepContext, fronts: list[Front], t: int) -> None:
        self.fronts, self.t = fronts, t
        self.shape = ctx.occupancy.shape
        self.open = ctx.occupancy > 0
        for o in ctx.obstacles:  # seeds have T = 0 too, but are no walls
            self.open[o.seed[:, 1], o.seed[:, 0]] = True
        self._surely: dict[int, npt.NDArray[np.bool_]] = {}
        self._maybe: dict[int, tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]] = {}

    def __call__(self, i: int, j: int) -> bool:
        x0, y0, x1, y1 = _box(self.fronts[i], self.shape)
        xs, ys = self.maybe(j)
        inside = (xs >= x0) & (xs < x1) & (ys >= y0) & (ys < y1)
        return bool(inside.all()) and bool(self.surely(i)[ys - y0, xs - x0].all())

    def surely(self, i: int) -> npt.NDArray[np.bool_]:
        """The cells of i's box that i surely holds at t (walls, maybe, blocking)."""
        if i not in self._surely:
            x0, y0, x1, y1 = _box(self.fronts[i], self.shape)
            window = self.open[y0:y1, x0:x1]
            self._surely[i] = _spread(self.fronts[i].view, self.t, window, (x0, y0))
        return self._surely[i]

    def maybe(self, j: int) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
        """The open cells j may hold at t (through walls), as grid x and y arrays."""
        if j not in self._maybe:
            x0, y0, x1, y1 = _box(self.fronts[j], self.shape)
            window = self.open[y0:y1, x0:x1]
            held = _spread(self.fronts[j].view, self.t, None, (x0, y0), window.shape) & window
            ys, xs = np.nonzero(held)
            self._maybe[j] = (xs + x0, ys + y0)
        return self._maybe[j]


def _box(front: Front, shape: tuple[int, ...]) -> tuple[int, int, int, int]:
    """The grid cells under the front's disc: x0, y0 (inclusive), x1, y1 (exclusive)."""
    (cx, cy), r = front.view.centroid, front.extent
    height, width = shape
    x0, y0 = max(0, math.floor(cx - r)), max(0, math.floor(cy - r))
    x1, y1 = min(width, math.ceil(cx + r) + 1), min(height, math.ceil(cy + r) + 1)
    return x0, y0, x1, y1


def _spread(
    view: ObstacleView,
    t: int,
    passable: npt.NDArray[np.bool_] | None,
    origin: tuple[int, int],
    shape: tuple[int, ...] | None = None,
) -> npt.NDArray[np.bool_]:
    """The cells of a window within the obstacle's rings at ``t``: through the ``passable``
    cells (seeds included), or through everything when it is None."""
    size = passable.shape if passable is not None else shape
    assert size is not None
    seeds = np.zeros(size, dtype=np.bool_)
    seeds[view.seed[:, 1] - origin[1], view.seed[:, 0] - origin[0]] = True
    rings = view.rings(t)
    steps = bfs_steps(seeds, view.offsets, None if passable is None else passable | seeds, rings)
    reached: npt.NDArray[np.bool_] = steps <= rings
    return reached

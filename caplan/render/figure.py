"""Still figures with matplotlib: one run, several planners compared, or the state at one time.

matplotlib is used here for what it does well and Pillow cannot: axes with cell coordinates, a
colour bar in time steps, a legend laid out clear of the grid (constrained layout). Only the
object API is used (``Figure`` + an Agg canvas, never ``pyplot``), so drawing is thread-safe
enough for the service and leaves no global state behind.
"""

from __future__ import annotations

import io
import textwrap
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator
from PIL import Image

from caplan.field import NEVER
from caplan.render.fleet import draw_fleet, fleet_handles, fleet_summary
from caplan.render.outline import mask_outline
from caplan.render.scene import ObstacleInfo, Route, Scene, active_interval
from caplan.render.style import (
    FREE,
    GOAL,
    INK,
    LATER,
    MARGIN_BINS,
    WALL,
    field_levels,
    field_palette,
    field_rgb,
    hex_rgb,
    margin_bin,
    margin_palette,
    probability_band,
    probability_levels,
    probability_palette,
    probability_rgb,
    route_colour,
)
from caplan.result import Result

__all__ = [
    "CellGeometry",
    "RenderedImage",
    "draw_figure",
    "margin_label",
    "probability_ticks",
    "summary",
    "survival_label",
    "time_ticks",
]

_DPI = 100


@dataclass(frozen=True)
class CellGeometry:
    """Where a cell's centre lands in the image: ``col = x0 + sx * x``, ``row = y0 + sy * y``."""

    x0: float
    sx: float
    y0: float
    sy: float

    def centre(self, cell: tuple[int, int]) -> tuple[int, int]:
        """The pixel (column, row) at the centre of ``cell`` (x, y)."""
        return (int(self.x0 + self.sx * cell[0]), int(self.y0 + self.sy * cell[1]))


@dataclass(frozen=True)
class RenderedImage:
    data: bytes  # the encoded image (PNG or GIF)
    size: tuple[int, int]  # (width, height) in pixels
    geometry: CellGeometry
    frames: int = 1


def summary(route: Route) -> str:
    """A route in a few words: how it ended, when, how long, how often it replanned."""
    res = route.result
    if res.status == "reached":
        head = f"reached at t={res.arrival_time}"
    elif res.status == "collision":
        hit = res.verified.first_collision
        head = f"collision at t={hit.time}" if hit else "collision"
    elif res.status == "no_path":
        head = f"no safe path (stopped at t={route.end_time})"
    else:
        head = f"time limit (t={route.end_time})"
    replans = f", {res.stats.replans} replan{'s' if res.stats.replans != 1 else ''}"
    return f"{head}, length {res.path_length:.1f}{replans}{_safety(res)}"


def _safety(res: Result) -> str:
    """Min margin where it says something, survival for an ensemble (SPEC sections 9, 10)."""
    v = res.verified
    out = "" if v.min_margin is None else f", min margin {v.min_margin}"
    # an ensemble, or a world that hit the robot
    if (
        v.survival is not None
        and v.members_safe is not None
        and (v.members_safe > 1 or v.survival < 1)
    ):
        out += f", survival {v.survival:.0%}"
    return out


def margin_label(res: Result) -> str:
    """The legend's words for a trajectory drawn in its margin's colours."""
    least = res.verified.min_margin
    said = "never met a hazard" if least is None else f"min margin {least}"
    return f"executed trajectory, coloured by its margin ({said})"


def survival_label(res: Result, members: int) -> str:
    """``survival``: in how many of the K member worlds the trajectory stays free."""
    v = res.verified
    safe = v.members_safe if v.members_safe is not None else 0
    share = v.survival if v.survival is not None else safe / members
    return f"survival {safe}/{members} members ({share:.0%})"


def probability_ticks(members: int) -> tuple[list[float], list[str]]:
    """Where the probability colour bar is labelled (band middles) and with what."""
    levels = probability_levels(members)
    every = max(1, -(-(levels + 1) // 11))
    picks = sorted({*range(0, levels + 1, every), levels})
    return [k + 0.5 for k in picks], [f"{k / levels:.2g}" for k in picks]


def _rgb01(colours: list[tuple[int, int, int]]) -> npt.NDArray[np.float64]:
    return np.array(colours, dtype=np.float64) / 255.0


def _probability_bar(fig: Figure, ax: Axes, scene: Scene, at: int) -> None:
    levels = probability_levels(scene.ensemble)
    colours = _rgb01([hex_rgb(FREE), *probability_palette(levels)])
    edges = np.arange(levels + 2, dtype=np.float64)
    mappable = ScalarMappable(norm=BoundaryNorm(edges, levels + 1), cmap=ListedColormap(colours))
    bar = fig.colorbar(mappable, ax=ax, shrink=0.7, pad=0.02, aspect=28, fraction=0.04)
    bar.set_label(f"P(occupied at t={at}) over {scene.ensemble} members", fontsize=9)
    ticks, labels = probability_ticks(scene.ensemble)
    bar.set_ticks(ticks, labels=labels)
    bar.ax.tick_params(labelsize=8)
    bar.outline.set_edgecolor(INK)


def _margin_bar(fig: Figure, ax: Axes) -> None:
    bins = len(MARGIN_BINS)
    edges = np.arange(bins + 1, dtype=np.float64)
    mappable = ScalarMappable(
        norm=BoundaryNorm(edges, bins), cmap=ListedColormap(_rgb01(margin_palette()))
    )
    bar = fig.colorbar(mappable, ax=ax, shrink=0.7, pad=0.01, aspect=28, fraction=0.04)
    bar.set_label("trajectory's margin T - t - 1 (steps)", fontsize=9)
    bar.set_ticks([k + 0.5 for k in range(bins)], labels=[label for _, label in MARGIN_BINS])
    bar.ax.tick_params(labelsize=8)


def _figure_size(scene: Scene, legend_rows: int, width_px: int) -> tuple[float, float]:
    width_in = width_px / _DPI
    grid_w = width_in - 1.75  # colour bar and axis labels
    grid_h = min(grid_w * scene.height / scene.width, 1.4 * width_in)
    return width_in, grid_h + 1.45 + 0.24 * legend_rows


def _outline(ax: Axes, mask: np.ndarray, *, style: str, width: float, z: int) -> None:
    segments = mask_outline(mask)
    if segments:
        ax.add_collection(
            LineCollection(segments, colors=INK, linewidths=width, linestyles=style, zorder=z)
        )


def _robot_handles(scene: Scene, at: int | None, compare: bool) -> list[object]:
    """The legend entries of one robot's run (or several planners' runs compared)."""
    handles: list[object] = []
    by_margin = scene.margin_colours
    for i, route in enumerate(scene.routes):
        label = f"{route.planner}: {summary(route)}" if compare else "executed trajectory"
        colour = route_colour(route.planner, i)
        if by_margin:
            label = margin_label(route.result)
            # the colour of its closest call
            least = margin_palette()[margin_bin(route.result.verified.min_margin)]
            colour = "#" + "".join(f"{v:02x}" for v in least)
        width = 2.4 + 2.6 * (len(scene.routes) - 1 - i)
        handles.append(Line2D([], [], color=colour, lw=width, label=label))
    if scene.ensemble > 1 and not compare:
        label = survival_label(scene.routes[0].result, scene.ensemble)
        handles.append(Line2D([], [], ls="", marker="", label=label))
    if not compare:
        colour = route_colour(scene.routes[0].planner)
        handles.append(
            Line2D(
                [],
                [],
                color=colour,
                lw=1.2,
                alpha=0.6,
                ls=(0, (2, 2)),
                label="current plan" if at is not None else "plan of each interval",
            )
        )
    route0 = scene.routes[0]
    shown_ticks = [t for t in time_ticks(route0.end_time) if at is None or t < at]
    if not compare and shown_ticks:
        handles.append(
            Line2D(
                [],
                [],
                ls="",
                marker="o",
                ms=3.2,
                mfc=INK,
                mec=INK,
                label="robot's position at time t",
            )
        )
    if any(r.result.intervals[1:] for r in scene.routes):
        handles.append(
            Line2D([], [], ls="", marker="o", mfc="white", mec=INK, ms=6, label="replanning point")
        )
    if at is not None:
        handles.append(
            Line2D(
                [],
                [],
                ls="",
                marker="o",
                mfc=route_colour(scene.routes[0].planner),
                mec=INK,
                ms=9,
                label=f"robot at t={at}",
            )
        )
    handles.append(Line2D([], [], ls="", marker="s", mfc="white", mec=INK, ms=8, label="start"))
    handles.append(Line2D([], [], ls="", marker="*", mfc=GOAL, mec=INK, ms=12, label="goal"))
    if len(scene.goals) > 1:
        handles.append(
            Line2D(
                [], [], ls="", marker="*", mfc="white", mec=INK, ms=12, label="goal before it moved"
            )
        )
    return handles


def draw_figure(
    scene: Scene,
    *,
    at: int | None = None,
    width_px: int = 800,
) -> RenderedImage:
    """Draw ``scene`` as a PNG: the whole run, or with ``at`` the state at that time."""
    end = scene.end_time
    scale = max(end, at or 0)  # the colour scale reaches the moment drawn, even past the run
    compare = len(scene.routes) > 1

    by_margin = scene.margin_colours
    if scene.fleet is None:
        handles = _robot_handles(scene, at, compare)
    else:
        handles = fleet_handles(scene.fleet, at)
    handles.append(Patch(facecolor="white", edgecolor=INK, lw=1.0, label="obstacle seed"))
    surprises = [o for o in scene.obstacles if o.surprise and (at is None or o.appears_at <= at)]
    if surprises:
        handles.append(
            Patch(
                facecolor="white",
                edgecolor=INK,
                lw=1.2,
                ls="--",
                label="surprise obstacle (added by an event)",
            )
        )
    if any(r.result.verified.first_collision for r in scene.routes):
        handles.append(
            Line2D(
                [],
                [],
                ls="",
                marker="X",
                mfc="white",
                mec=INK,
                ms=9,
                label="collision (a surprise hit the robot)",
            )
        )
    if scene.walls.any():
        handles.append(Patch(facecolor=WALL, edgecolor=WALL, label="wall"))
    later = (scene.field > end) & (scene.field < NEVER)
    if at is None and later.any():
        handles.append(Patch(facecolor=LATER, edgecolor=LATER, label=f"occupied after t={end}"))
    ncols = 2 if compare else 3
    legend_rows = -(-len(handles) // ncols)

    fig = Figure(figsize=_figure_size(scene, legend_rows, width_px), dpi=_DPI, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    # "auto": cells of 3 px or more are sharp blocks of their exact colour; smaller ones (big
    # grids) are filtered rather than decimated, so thin walls do not vanish.
    shades_probability = scene.ensemble > 1 and at is not None
    if shades_probability:
        assert at is not None
        image = _probability_image(scene, at)
    else:
        image = field_rgb(scene.field, scene.walls, scale, at)
    ax.imshow(image, interpolation="auto", origin="upper")
    ax.set_xlim(-0.5, scene.width - 0.5)
    ax.set_ylim(scene.height - 0.5, -0.5)
    ax.set_xlabel("x (column)", fontsize=9)
    ax.set_ylabel("y (row)", fontsize=9)
    ax.tick_params(labelsize=8)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))

    if by_margin:  # the outer bar: the shading's own bar goes beside the grid
        _margin_bar(fig, ax)
    if shades_probability:
        assert at is not None
        _probability_bar(fig, ax, scene, at)
    else:
        _time_bar(fig, ax, scene, scale, at)

    # Obstacles: seeds outlined, surprises' extents dashed, each obstacle labelled once.
    shown = [ob for ob in scene.obstacles if at is None or ob.appears_at <= at]
    seeds = np.zeros(scene.walls.shape, dtype=np.bool_)
    for ob in shown:
        seeds[ob.seed[:, 1], ob.seed[:, 0]] = True
    _outline(ax, seeds, style="solid", width=0.9, z=4)
    if scene.surprise_field is not None:
        extent = (scene.surprise_field <= (end if at is None else at)) & ~scene.walls
        _outline(ax, extent, style="dashed", width=1.2, z=4)
    if len(shown) <= _MAX_LABELS:
        _label_obstacles(ax, scene, shown, fig.get_size_inches())

    if scene.fleet is not None:
        draw_fleet(ax, scene.fleet, at, _cell_points(scene, fig.get_size_inches()))
    else:
        for i, route in enumerate(scene.routes):
            _draw_route(
                ax,
                route,
                route_colour(route.planner, i),
                at=at,
                plans=not compare,
                ticks=not compare,
                layer=i,
                layers=len(scene.routes),
                by_margin=by_margin,
            )
        _draw_start_and_goals(ax, scene, at)

    ax.set_title(_title(scene, at, width_px), fontsize=10.5)
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=ncols,
        fontsize=8.5,
        frameon=False,
        handlelength=2.2,
        columnspacing=1.4,
    )

    canvas.draw()  # type: ignore[no-untyped-call]
    width, height = (int(v) for v in canvas.get_width_height())
    p0 = ax.transData.transform((0.0, 0.0))
    p1 = ax.transData.transform((1.0, 1.0))
    geometry = CellGeometry(
        x0=float(p0[0]), sx=float(p1[0] - p0[0]), y0=float(height - p0[1]), sy=float(p0[1] - p1[1])
    )
    rgba = np.asarray(canvas.buffer_rgba())  # type: ignore[no-untyped-call]
    buf = io.BytesIO()
    # Pillow writes no time stamp or software tag: the same scene gives the same bytes.
    Image.fromarray(rgba[:, :, :3].copy()).save(buf, format="PNG", optimize=True)
    return RenderedImage(data=buf.getvalue(), size=(width, height), geometry=geometry)


def _draw_start_and_goals(ax: Axes, scene: Scene, at: int | None) -> None:
    assert scene.start is not None, "a single robot's scene"
    until = scene.end_time if at is None else at
    goals = [(since, goal) for since, goal in scene.goals if since <= until]
    for n, (_, goal) in enumerate(goals):
        current = n == len(goals) - 1
        # Unclipped: a start or goal in a corner of the grid stays whole.
        ax.plot(
            *goal,
            ls="",
            marker="*",
            ms=16,
            mfc=GOAL if current else "white",
            mec=INK,
            mew=1.0,
            zorder=8 if current else 7.9,
            clip_on=False,
        )
    ax.plot(
        *scene.start,
        ls="",
        marker="s",
        ms=9,
        mfc="white",
        mec=INK,
        mew=1.2,
        zorder=8,
        clip_on=False,
    )


def _cell_points(scene: Scene, size_in: npt.NDArray[np.float64]) -> float:
    """About how many points a cell spans (the same estimate as the obstacle labels')."""
    grid_w = (float(size_in[0]) - 1.75) * _DPI
    return grid_w / scene.width * 72.0 / _DPI


def _probability_image(scene: Scene, at: int) -> npt.NDArray[np.uint8]:
    probability = scene.probability_at(at)
    assert probability is not None, "an ensemble"
    levels = probability_levels(scene.ensemble)
    return probability_rgb(probability_band(probability, levels), scene.walls, levels)


def _time_bar(fig: Figure, ax: Axes, scene: Scene, scale: int, at: int | None) -> None:
    palette = np.array(field_palette(scale), dtype=np.float64) / 255.0
    mappable = ScalarMappable(norm=Normalize(0, scale + 1), cmap=ListedColormap(palette))
    bar = fig.colorbar(mappable, ax=ax, shrink=0.85, pad=0.02, aspect=30)
    label = "occupied from time step" + (f" (shown: up to t={at})" if at else "")
    if scene.ensemble > 1:
        label += f"; T_q, q={scene.confidence:g} of {scene.ensemble} members"
    bar.set_label(label, fontsize=9)
    bar.ax.tick_params(labelsize=8)
    if field_levels(scale) == scale + 1 and scale <= 24:
        # One band per step: label each band at its middle, not at its edges.
        every = 1 if scale <= 12 else 2
        steps = list(range(0, scale + 1, every))
        bar.set_ticks([k + 0.5 for k in steps], labels=[str(k) for k in steps])
    else:
        bar.locator = MaxNLocator(integer=True, nbins=8)
        bar.update_ticks()


_MAX_LABELS = 40  # more obstacles than this: labels would only cover the grid


def _label_obstacles(
    ax: Axes, scene: Scene, shown: list[ObstacleInfo], size_in: npt.NDArray[np.float64]
) -> None:
    """Name each obstacle beside its seed, moving a label round its seed to avoid the others.

    Sizes are estimated (about 6 px a character at 8 pt), which is enough to keep labels of
    nearby seeds apart without a second layout pass.
    """
    grid_w = (float(size_in[0]) - 1.75) * _DPI
    cell = grid_w / scene.width
    placed: list[tuple[float, float, float, float]] = []
    pt = _DPI / 72.0
    for ob in shown:
        if ob.surprise:
            text = f"{ob.id}: surprise at t={ob.appears_at}"
        elif ob.appears_at > 0:
            text = f"{ob.id} (from t={ob.appears_at})"
        else:
            text = ob.id
        cx, cy = (float(v) for v in ob.seed.mean(axis=0))
        w, h = 6.2 * len(text) + 6, 14.0
        ax_px, ay_px = cx * cell, cy * cell  # y grows downwards, like the grid's rows
        offsets = [(7.0, 7.0), (7.0, -16.0), (-7.0 - w / pt, 7.0), (-7.0 - w / pt, -16.0)]
        if ax_px + 7 * pt + w > grid_w:  # it would run off the right edge: try left first
            offsets = offsets[2:] + offsets[:2]
        choice = offsets[0]
        for dx, dy in offsets:
            box = (ax_px + dx * pt, ay_px - dy * pt - h, ax_px + dx * pt + w, ay_px - dy * pt)
            if not any(
                box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3] for b in placed
            ):
                choice = (dx, dy)
                break
        dx, dy = choice
        placed.append((ax_px + dx * pt, ay_px - dy * pt - h, ax_px + dx * pt + w, ay_px - dy * pt))
        ax.annotate(
            text,
            (cx, cy),
            xytext=choice,
            textcoords="offset points",
            fontsize=8,
            zorder=9,
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85},
        )


def _title(scene: Scene, at: int | None, width_px: int = 800) -> str:
    if scene.fleet is not None:
        line = f"{scene.routes[0].planner}: {fleet_summary(scene.fleet, at)}"
    elif len(scene.routes) > 1:
        line = " vs ".join(r.planner for r in scene.routes)
    else:
        route = scene.routes[0]
        line = f"{route.planner}: {summary(route)}"
    if at is not None:
        line += f"  |  state at t={at}"
    # About 7 px a character at 10.5 pt over the axes: longer lines wrap instead of clipping.
    width = max(40, (width_px - 260) * 2 // 15)
    return "\n".join([scene.name, *textwrap.wrap(line, width)])


def time_ticks(end: int) -> list[int]:
    """The times labelled along a route of ``end`` steps: a round step, four or five labels."""
    every = max(1, end // 5)
    for step in (2, 5, 10, 20, 25, 50, 100, 200, 250, 500, 1000, 2000, 2500, 5000):
        if end / step <= 5:
            every = step
            break
    return list(range(every, end, every))


def _draw_route(
    ax: Axes,
    route: Route,
    colour: str,
    *,
    at: int | None,
    plans: bool,
    ticks: bool,
    layer: int = 0,
    layers: int = 1,
    by_margin: bool = False,
) -> None:
    res = route.result
    traj = np.asarray(res.trajectory, dtype=np.float64)
    if at is not None:
        traj = traj[: min(at, route.end_time) + 1]
    if by_margin and len(traj) > 1:
        _draw_margin_line(ax, traj, route.margins)
    plot = ax.plot
    if plans:
        intervals = res.intervals
        if at is not None:
            current = active_interval(res, at)
            intervals = [] if current is None else [current]
        for interval in intervals:
            plan = np.asarray(interval.plan, dtype=np.float64)
            if at is not None:
                plan = plan[max(0, at - interval.start_time) :]
            if len(plan) > 1:
                plot(
                    plan[:, 0],
                    plan[:, 1],
                    color=colour,
                    lw=1.2,
                    alpha=0.6,
                    ls=(0, (2, 2)),
                    zorder=3,
                )
    if len(traj) > 1 and not by_margin:
        # Under comparison, routes nest: the first is the widest, so shared stretches show
        # every colour as stripes instead of the last route hiding the others.
        width = 2.4 + 2.6 * (layers - 1 - layer)
        # Only the widest gets a white edge; an edge on the others would hide the stripes.
        stroke = [patheffects.withStroke(linewidth=width + 1.8, foreground="white")] * (layer == 0)
        plot(
            traj[:, 0],
            traj[:, 1],
            color=colour,
            lw=width,
            solid_capstyle="round",
            solid_joinstyle="round",
            path_effects=stroke,
            zorder=5 + 0.1 * layer,
        )
    replans = [iv.start_time for iv in res.intervals[1:] if at is None or iv.start_time <= at]
    if replans:
        points = np.asarray([route.position_at(t) for t in replans], dtype=np.float64)
        plot(
            points[:, 0],
            points[:, 1],
            ls="",
            marker="o",
            ms=5.5,
            mfc="white",
            mec=colour,
            mew=1.4,
            zorder=6 + 0.1 * layer,
        )
    if ticks and len(traj) > 1:
        for t in time_ticks(route.end_time):
            if t >= len(traj) - 1:
                break
            x, y = traj[t]
            plot(x, y, ls="", marker="o", ms=3.2, mfc=INK, mec=INK, zorder=6)
            ax.annotate(
                f"t={t}",
                (x, y),
                xytext=(-5, 4),
                textcoords="offset points",
                ha="right",
                fontsize=7.5,
                color=INK,
                zorder=9,
                bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8},
            )
    if at is not None:
        x, y = route.position_at(at)
        # Above start and goal markers: a robot that has arrived still shows.
        plot(
            x, y, ls="", marker="o", ms=10, mfc=colour, mec=INK, mew=1.2, zorder=8.5, clip_on=False
        )
    hit = res.verified.first_collision
    if hit is not None and (at is None or hit.time <= at):
        plot(*hit.cell, ls="", marker="X", ms=12, mfc=colour, mec=INK, zorder=9)


def _draw_margin_line(
    ax: Axes, traj: npt.NDArray[np.float64], margins: tuple[int | None, ...]
) -> None:
    """The trajectory, each move in the colour of the margin kept on arriving (step t's)."""
    palette = _rgb01(margin_palette())
    segments = [(tuple(traj[t - 1]), tuple(traj[t])) for t in range(1, len(traj))]
    colours = [palette[margin_bin(margins[t])] for t in range(1, len(traj))]
    # A dark edge under it: the pale middle of the ramp still reads on pale shading.
    ax.plot(traj[:, 0], traj[:, 1], color=INK, lw=4.6, solid_capstyle="round", zorder=4.9)
    ax.add_collection(
        LineCollection(segments, colors=colours, linewidths=3.0, capstyle="round", zorder=5)
    )

"""Animated GIFs with Pillow: the run step by step, every cell a block of known pixels.

Frames are drawn straight into palette images (one fixed palette for the whole GIF), which is
far faster than a matplotlib figure per frame and keeps colours exact: a cell's pixel is the
palette entry of what is on it, with no anti-aliasing blend. The same code draws single frames
(``draw_frame``) so tests can check pixels at a cell of their choice.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from PIL import Image, ImageDraw, ImageFont

from caplan.render.figure import CellGeometry, RenderedImage, summary
from caplan.render.fleet import TRAIL, fleet_summary
from caplan.render.scene import Fleet, Progress, Route, Scene, active_interval, frame_times
from caplan.render.style import (
    AGENT_COLOURS,
    FREE,
    GOAL,
    INK,
    RGB,
    WALL,
    band_of,
    field_palette,
    hex_rgb,
    margin_bin,
    margin_palette,
    probability_levels,
    probability_palette,
    route_colour,
)

__all__ = ["Palette", "draw_frame", "draw_gif", "frame_layout"]

_DEFAULT_FRAMES = 200
_GIF_WIDTH = 640  # a 100-cell grid at 6 px a cell, a 200-cell one at 3
_STEP_MS = 80
_HOLD_MS = 1500  # the last frame stays up so the result can be read
_SURPRISE_MS = 700  # a frame where a surprise appears stays up a little

_HEADER = 42
_FOOTER = 46
_MARGIN = 8

# Fixed palette slots; the occupancy-time bands follow them.
_FREE, _WALL, _INK, _GOAL = 0, 1, 2, 3
_ROUTES = 4  # routes take two slots each: full and faint


@dataclass(frozen=True)
class Palette:
    colours: list[RGB]
    band0: int  # palette index of the earliest occupancy band (the last slots: the bands)
    prob0: int = -1  # probability bands 1 .. levels (an ensemble)
    margin0: int = -1  # the margin bins (a trajectory in its margin's colours)
    agent0: int = -1  # agents: each colour full, then two fading shades for its trail

    def route(self, i: int) -> int:
        return _ROUTES + 2 * i

    def faint(self, i: int) -> int:
        return _ROUTES + 2 * i + 1

    def flat(self) -> list[int]:
        out = [v for rgb in self.colours for v in rgb]
        return out + [0] * (768 - len(out))


def _blend(colour: RGB, amount: float) -> RGB:
    """``colour`` mixed with white: ``amount`` 1 is the colour itself."""
    r, g, b = colour
    return (
        round(255 - (255 - r) * amount),
        round(255 - (255 - g) * amount),
        round(255 - (255 - b) * amount),
    )


def _palette(scene: Scene) -> Palette:
    colours = [hex_rgb(FREE), hex_rgb(WALL), hex_rgb(INK), hex_rgb(GOAL)]
    for i, route in enumerate(scene.routes):
        full = hex_rgb(route_colour(route.planner, i))
        colours += [full, _blend(full, 0.45)]
    prob0 = margin0 = agent0 = -1
    if scene.ensemble > 1:
        prob0 = len(colours)
        colours += probability_palette(probability_levels(scene.ensemble))
    if scene.margin_colours:
        margin0 = len(colours)
        colours += margin_palette()
    if scene.fleet is not None:
        agent0 = len(colours)
        for colour in AGENT_COLOURS:
            full = hex_rgb(colour)
            colours += [full, _blend(full, 0.6), _blend(full, 0.3)]
    band0 = len(colours)
    colours += field_palette(scene.end_time)
    return Palette(colours, band0, prob0, margin0, agent0)


def frame_layout(
    scene: Scene, width_px: int = _GIF_WIDTH
) -> tuple[CellGeometry, int, tuple[int, int]]:
    """Where cells go in a frame: the geometry of cell centres, the cell size, the frame size."""
    cell = int(max(1, min(24, (width_px - 2 * _MARGIN) // scene.width)))
    grid_w, grid_h = cell * scene.width, cell * scene.height
    width = max(grid_w + 2 * _MARGIN, 360)
    left = (width - grid_w) // 2
    geometry = CellGeometry(x0=left + cell // 2, sx=cell, y0=_HEADER + cell // 2, sy=cell)
    return geometry, cell, (width, _HEADER + grid_h + _FOOTER)


def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    # matplotlib ships DejaVu Sans; using its copy keeps frames the same on every machine.
    import matplotlib

    path = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
    try:
        return ImageFont.truetype(str(path), size)
    except OSError:  # pragma: no cover - a matplotlib without its fonts
        return ImageFont.load_default()


class _Painter:
    """Everything that is the same in every frame, computed once."""

    def __init__(self, scene: Scene, width_px: int) -> None:
        self.scene = scene
        self.palette = _palette(scene)
        self.geometry, self.cell, self.size = frame_layout(scene, width_px)
        self.bands = band_of(scene.field, scene.end_time) + self.palette.band0
        self.thresholds = _probability_thresholds(scene)
        self.font = _font(13)
        self.small = _font(11)
        rows, cols = np.indices((scene.height * self.cell, scene.width * self.cell))
        self.stripes = (rows + cols) % 4 == 0
        self.left = int(self.geometry.x0 - self.cell // 2)

    def centre(self, cell: tuple[int, int] | npt.NDArray[np.int64]) -> tuple[float, float]:
        g = self.geometry
        return (g.x0 + g.sx * float(cell[0]), g.y0 + g.sy * float(cell[1]))

    def grid(self, t: int) -> npt.NDArray[np.uint8]:
        scene = self.scene
        idx = np.full(scene.walls.shape, _FREE, dtype=np.uint8)
        if self.thresholds is not None:
            # P(occupied at t) in bands: how many of the band thresholds t has reached.
            band = np.count_nonzero(self.thresholds <= t, axis=0)
            idx[band > 0] = self.palette.prob0 + band[band > 0] - 1
        else:
            occupied = scene.field <= t
            idx[occupied] = self.bands[occupied]
        idx[scene.walls] = _WALL
        big = np.repeat(np.repeat(idx, self.cell, axis=0), self.cell, axis=1)
        if scene.surprise_field is not None:
            mask = (scene.surprise_field <= t) & ~scene.walls
            big_mask = np.repeat(np.repeat(mask, self.cell, axis=0), self.cell, axis=1)
            big[big_mask & self.stripes] = _FREE
        return big

    def frame(self, t: int) -> Image.Image:
        scene = self.scene
        width, height = self.size
        canvas = np.full((height, width), _FREE, dtype=np.uint8)
        grid = self.grid(t)
        canvas[_HEADER : _HEADER + grid.shape[0], self.left : self.left + grid.shape[1]] = grid
        image = Image.fromarray(canvas, mode="P")
        image.putpalette(self.palette.flat())
        draw = ImageDraw.Draw(image)
        draw.fontmode = "1"  # no anti-aliasing: palette images keep exact colours
        if scene.fleet is not None:
            self._markers(draw, t)
            self._fleet(draw, scene.fleet, t)
            self._text(draw, t)
            return image
        for i, route in enumerate(scene.routes):
            self._route(draw, i, route, t)
        self._markers(draw, t)
        # Robots after every line and marker, the first one largest, so that robots on one
        # cell, or on the goal, all show.
        for i, route in enumerate(scene.routes):
            x, y = self.centre(route.position_at(t))
            r = max(3, self.cell) * (1 + 0.45 * (len(scene.routes) - 1 - i))
            draw.ellipse([x - r, y - r, x + r, y + r], fill=self.palette.route(i), outline=_INK)
        self._text(draw, t)
        return image

    def _fleet(self, draw: ImageDraw.ImageDraw, fleet: Fleet, t: int) -> None:
        """Every agent still there: its trail fading with age, then its dot."""
        p = self.palette
        line = max(1, self.cell // 3)
        colours = len(AGENT_COLOURS)
        for i in range(fleet.size):
            trail = fleet.trail(i, t, TRAIL)
            slot = p.agent0 + 3 * (i % colours)
            for k in range(1, len(trail)):
                age = len(trail) - 1 - k  # 0: the latest move
                shade = 0 if age < TRAIL // 3 else 1 if age < 2 * TRAIL // 3 else 2
                draw.line(
                    [self.centre(trail[k - 1]), self.centre(trail[k])],
                    fill=slot + shade,
                    width=line,
                )
        r = max(1.5, self.cell * (0.45 if fleet.size > 10 else 0.7))
        for i in range(fleet.size):
            here = fleet.position_at(i, t)
            if here is None:
                continue
            x, y = self.centre(here)
            fill = p.agent0 + 3 * (i % colours)
            draw.ellipse([x - r, y - r, x + r, y + r], fill=fill, outline=_INK if r >= 3 else None)

    def _route(self, draw: ImageDraw.ImageDraw, i: int, route: Route, t: int) -> None:
        res = route.result
        line = max(2, self.cell // 2)
        current = active_interval(res, t)
        if current is not None and t < route.end_time:
            ahead = current.plan[max(0, t - current.start_time) :]
            if len(ahead) > 1:
                draw.line(
                    [self.centre(c) for c in ahead],
                    fill=self.palette.faint(i),
                    width=max(1, line * 2 // 3),
                )
        done = res.trajectory[: min(t, route.end_time) + 1]
        if len(done) > 1 and self.palette.margin0 >= 0:
            # Each move in the colour of the margin kept on arriving, over a dark edge.
            points = [self.centre(c) for c in done]
            draw.line(points, fill=_INK, width=line + 2, joint="curve")
            for k in range(1, len(done)):
                slot = self.palette.margin0 + margin_bin(route.margins[k])
                draw.line([points[k - 1], points[k]], fill=slot, width=line)
        elif len(done) > 1:
            draw.line(
                [self.centre(c) for c in done],
                fill=self.palette.route(i),
                width=line,
                joint="curve",
            )

    def _markers(self, draw: ImageDraw.ImageDraw, t: int) -> None:
        scene = self.scene
        r = max(4, int(self.cell * 1.4))
        if scene.start is not None:
            sx, sy = self.centre(scene.start)
            draw.rectangle([sx - r, sy - r, sx + r, sy + r], outline=_INK, width=2)
        stars = scene.fleet.exits if scene.fleet is not None else (scene.goal_at(t),)
        # A fleet's exits are many and its agents pass by them: smaller stars.
        big = r if scene.fleet is None else max(3, int(self.cell * 0.6))
        angles = np.linspace(-np.pi / 2, 1.5 * np.pi, 11)[:-1]
        radii = np.where(np.arange(10) % 2 == 0, big * 1.5, big * 0.6)
        for goal in stars:
            gx, gy = self.centre(goal)
            star = [
                (gx + float(a) * np.cos(b), gy + float(a) * np.sin(b))
                for a, b in zip(radii, angles, strict=True)
            ]
            draw.polygon(star, fill=_GOAL, outline=_INK)
        for ob in scene.obstacles:
            if ob.appears_at <= t:
                cx, cy = self.centre(ob.seed.mean(axis=0))
                text = f"{ob.id}: surprise" if ob.surprise else ob.id
                at = (cx + r, cy - r)
                left, top, right, bottom = draw.textbbox(at, text, font=self.small, anchor="ls")
                draw.rectangle([left - 2, top - 1, right + 2, bottom + 1], fill=_FREE)
                draw.text(at, text, fill=_INK, font=self.small, anchor="ls")
        # A frame round the grid, so its edge shows where nothing is drawn.
        w, h = self.cell * scene.width, self.cell * scene.height
        draw.rectangle([self.left - 1, _HEADER - 1, self.left + w, _HEADER + h], outline=_INK)

    def _text(self, draw: ImageDraw.ImageDraw, t: int) -> None:
        scene = self.scene
        width, height = self.size
        planners = " vs ".join(r.planner for r in scene.routes)
        draw.text((_MARGIN, 6), f"{scene.name} | {planners}", fill=_INK, font=self.font)
        news = [
            f"{o.id} appears (surprise)"
            for o in scene.obstacles
            if o.surprise and o.appears_at <= t < o.appears_at + 8
        ]
        if scene.fleet is not None:
            news = [fleet_summary(scene.fleet, t)]
        elif t >= scene.end_time and len(scene.routes) == 1:
            news = [summary(scene.routes[0])]
        status = f"t = {t}" + (f"   {'; '.join(news)}" if news else "")
        draw.text((_MARGIN, 23), status, fill=_INK, font=self.font)
        # Footer: the occupancy-time scale, and which colour is which robot.
        top = height - _FOOTER + 8
        bar_w = min(200, width // 3)
        if self.thresholds is not None:
            first, bands = self.palette.prob0, probability_levels(scene.ensemble)
            labels = ("> 0", "1", f"P(occupied) over {scene.ensemble} members")
        else:
            first, bands = self.palette.band0, len(self.palette.colours) - self.palette.band0
            labels = ("0", f"t={scene.end_time}", "occupied since")
        for k in range(bar_w):
            band = first + (k * bands) // bar_w
            draw.line([(_MARGIN + k, top), (_MARGIN + k, top + 10)], fill=band)
        draw.text((_MARGIN, top + 13), labels[0], fill=_INK, font=self.small)
        draw.text((_MARGIN + bar_w, top + 13), labels[1], fill=_INK, font=self.small, anchor="ra")
        draw.text((_MARGIN + bar_w + 8, top - 1), labels[2], fill=_INK, font=self.small)
        x = _MARGIN + bar_w + 8
        if scene.fleet is not None:
            draw.text((x, top + 13), f"{scene.fleet.size} agents", fill=_INK, font=self.small)
            return
        if self.palette.margin0 >= 0:
            draw.text(
                (x, top + 13), "path: red hit, warm close, blue far", fill=_INK, font=self.small
            )
            return
        for i, route in enumerate(scene.routes):
            y = top + 20
            draw.line([(x, y), (x + 18, y)], fill=self.palette.route(i), width=4)
            draw.text((x + 22, y - 7), route.planner, fill=_INK, font=self.small)
            x += 30 + int(draw.textlength(route.planner, font=self.small))
        if any(o.surprise for o in scene.obstacles):
            draw.text((x, top + 13), "striped: surprise", fill=_INK, font=self.small)


def _probability_thresholds(scene: Scene) -> npt.NDArray[np.int64] | None:
    """For an ensemble, (levels, H, W): the ceil(l K / levels)-th smallest member time for
    l = 1 .. levels, so that P(occupied at t) is in band l exactly when t has reached the
    l-th of them (band = floor(P * levels), the figure's band). None for one world."""
    if scene.members is None:
        return None
    k = scene.members.members
    levels = probability_levels(k)
    ranks = [-(-(level * k) // levels) for level in range(1, levels + 1)]
    return np.stack([scene.members.order_statistic(rank) for rank in ranks])


def draw_frame(
    scene: Scene, t: int, *, width_px: int = _GIF_WIDTH
) -> tuple[Image.Image, CellGeometry]:
    """One frame of the animation (a palette image) and where its cells are."""
    painter = _Painter(scene, width_px)
    return painter.frame(t), painter.geometry


def draw_gif(
    scene: Scene,
    *,
    max_frames: int = _DEFAULT_FRAMES,
    width_px: int = _GIF_WIDTH,
    progress: Progress | None = None,
) -> RenderedImage:
    """Animate ``scene`` from t = 0 to its end; long runs are subsampled to ``max_frames``."""
    painter = _Painter(scene, width_px)
    keep = [o.appears_at for o in scene.obstacles if o.surprise]
    times = frame_times(scene.end_time, max_frames, keep)
    frames: list[Image.Image] = []
    durations: list[int] = []
    for n, t in enumerate(times):
        frames.append(painter.frame(t))
        held = any(o.surprise and o.appears_at == t for o in scene.obstacles)
        durations.append(_HOLD_MS if n == len(times) - 1 else _SURPRISE_MS if held else _STEP_MS)
        if progress is not None:
            progress(n + 1, len(times))
    buf = io.BytesIO()
    frames[0].save(
        buf,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=durations,
        loop=0,
        optimize=False,
        disposal=1,
    )
    return RenderedImage(
        data=buf.getvalue(), size=painter.size, geometry=painter.geometry, frames=len(frames)
    )

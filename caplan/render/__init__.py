"""Pictures of a run: PNG figures (matplotlib) and GIF animations (Pillow).

Both libraries are the optional extra ``caplan[viz]``; this package imports them only when a
picture is asked for, and says how to install them when they are missing. The core never
imports this package.

    from caplan.render import render_png
    image = render_png(scenario, compare=("adaptive", "exact_time"))
    Path("routes.png").write_bytes(image.data)
    image.geometry.centre((x, y))  # the pixel (column, row) at the centre of cell (x, y)
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from caplan.errors import CaplanError
from caplan.limits import InputLimits
from caplan.registry import Registry
from caplan.render.scene import Progress, Scene, build_scene, parse_planners
from caplan.scenario import Scenario

if TYPE_CHECKING:
    from caplan.render.figure import RenderedImage

__all__ = [
    "INSTALL_HINT",
    "Scene",
    "VizUnavailable",
    "build_scene",
    "parse_planners",
    "render_gif",
    "render_png",
    "require_viz",
]

INSTALL_HINT = 'pip install "caplan[viz]"'

# matplotlib promises no thread safety; planning runs in parallel, drawing one figure at a time.
_DRAWING = threading.Lock()


class VizUnavailable(CaplanError):
    """matplotlib or Pillow is not installed."""

    code = "VIZ_MISSING"


def require_viz() -> None:
    """Raise ``VizUnavailable`` unless both drawing libraries import."""
    missing = []
    for module in ("matplotlib", "PIL"):
        try:
            __import__(module)
        except ImportError:
            missing.append("Pillow" if module == "PIL" else module)
    if missing:
        verb = "are" if len(missing) > 1 else "is"
        raise VizUnavailable(
            f"rendering needs {' and '.join(missing)}, which {verb} not installed: {INSTALL_HINT}"
        )


def _scene(
    scenario: Scenario | dict[str, Any],
    planner: str | None,
    compare: Sequence[str] | None,
    **options: Any,
) -> Scene:
    planners: Sequence[str | None] = tuple(compare) if compare else (planner,)
    return build_scene(scenario, planners, **options)


def render_png(
    scenario: Scenario | dict[str, Any],
    *,
    planner: str | None = None,
    compare: Sequence[str] | None = None,
    at: int | None = None,
    name: str | None = None,
    registry: Registry | None = None,
    limits: InputLimits | None = None,
    timeout: float | None = None,
    width_px: int = 800,
    progress: Progress | None = None,
) -> RenderedImage:
    """Plan ``scenario`` and draw it as a PNG (with ``at``: the state at that time step)."""
    require_viz()
    from caplan.render.figure import draw_figure

    _check_at(at)
    scene = _scene(
        scenario,
        planner,
        compare,
        name=name,
        registry=registry,
        limits=limits,
        timeout=timeout,
        progress=progress,
    )
    with _DRAWING:
        return draw_figure(scene, at=at, width_px=width_px)


def render_gif(
    scenario: Scenario | dict[str, Any],
    *,
    planner: str | None = None,
    compare: Sequence[str] | None = None,
    max_frames: int = 200,
    name: str | None = None,
    registry: Registry | None = None,
    limits: InputLimits | None = None,
    timeout: float | None = None,
    width_px: int = 640,
    progress: Progress | None = None,
) -> RenderedImage:
    """Plan ``scenario`` and animate it step by step as a GIF of at most ``max_frames``."""
    require_viz()
    from caplan.render.animate import draw_gif

    scene = _scene(
        scenario,
        planner,
        compare,
        name=name,
        registry=registry,
        limits=limits,
        timeout=timeout,
        progress=progress,
    )
    return draw_gif(scene, max_frames=max_frames, width_px=width_px, progress=progress)


def _check_at(at: int | None) -> None:
    from caplan.scenario import check_time

    if at is not None:
        check_time(at)

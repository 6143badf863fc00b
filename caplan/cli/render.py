"""``caplan render SCENARIO.json -o out.png | out.gif [--at T] [--compare A,B] [--planner P]``.

The map and hazard options are those of ``caplan plan`` (``--map``, ``--hazard`` with its unit,
step and offset, ``--ensemble``), so whatever ``caplan plan`` runs can be drawn.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TextIO

from caplan.cli._common import (
    add_hazard_arguments,
    add_limit_arguments,
    add_map_arguments,
    input_limits,
    read_scenario_args,
)
from caplan.errors import ScenarioError

__all__ = ["FORMATS", "HELP", "NAME", "ProgressBar", "register", "run"]

NAME = "render"
HELP = "draw a run as a PNG figure or a GIF animation (needs caplan[viz])"

FORMATS = (".png", ".gif")


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="scenario JSON file")
    parser.add_argument(
        "-o",
        "--output",
        required=True,
        help="image to write; its suffix chooses the format: .png or .gif",
    )
    parser.add_argument(
        "--planner", metavar="NAME", help="override scenario.planner.name (see caplan plugins)"
    )
    parser.add_argument(
        "--compare",
        metavar="A,B,...",
        help="draw several planners' routes on one figure, e.g. adaptive,exact_time,exact_length",
    )
    parser.add_argument(
        "--at",
        type=int,
        metavar="T",
        help="PNG only: the state at time step T (occupied cells, robot, trajectory so far; "
        "an ensemble shades P(occupied at T) over its members)",
    )
    parser.add_argument(
        "--frames",
        type=int,
        default=200,
        help="GIF only: at most this many frames; longer runs are subsampled (default 200)",
    )
    parser.add_argument(
        "--width",
        type=int,
        default=None,
        help="image width in pixels (default 800 for PNG, 640 for GIF)",
    )
    add_map_arguments(parser)
    add_hazard_arguments(parser)
    add_limit_arguments(parser)
    parser.add_argument("--timeout", type=float, default=None, help="planning deadline, seconds")


class ProgressBar:
    """A one-line bar on a terminal, shown only once a render has taken more than ``delay`` s."""

    def __init__(self, stream: TextIO, delay: float = 1.0, width: int = 30) -> None:
        self.stream = stream
        self.enabled = stream.isatty()
        self.began = time.monotonic()
        self.delay = delay
        self.width = width
        self.shown = False

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or time.monotonic() - self.began < self.delay:
            return
        filled = self.width * done // max(total, 1)
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(f"\rcaplan render [{bar}] {done}/{total}")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


def run(args: argparse.Namespace) -> int:
    from caplan.render import parse_planners, require_viz

    out = Path(args.output)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise ScenarioError(
            f"cannot tell the image format of {str(out)!r}: use a name ending in .png or .gif",
            field="output",
        )
    if args.at is not None and suffix == ".gif":
        raise ScenarioError(
            "--at draws one moment; write it to a .png (a GIF shows every moment)", field="at"
        )
    if args.compare and args.planner:
        raise ScenarioError("give either --planner or --compare, not both", field="compare")
    if args.width is not None and not 200 <= args.width <= 4000:
        raise ScenarioError(f"--width must be 200..4000 pixels, got {args.width}", field="width")
    if not 2 <= args.frames <= 1000:
        raise ScenarioError(f"--frames must be 2..1000, got {args.frames}", field="frames")
    require_viz()  # before planning, so a missing extra costs the user no wait
    compare = parse_planners(args.compare) if args.compare else None
    scenario, _ = read_scenario_args(args)
    name = scenario.get("name") if isinstance(scenario.get("name"), str) else None
    bar = ProgressBar(sys.stderr)
    try:
        if suffix == ".png":
            from caplan.render import render_png

            image = render_png(
                scenario,
                planner=args.planner,
                compare=compare,
                at=args.at,
                name=name or Path(args.scenario).stem,
                timeout=args.timeout,
                limits=input_limits(args),
                width_px=args.width or 800,
                progress=bar,
            )
        else:
            from caplan.render import render_gif

            image = render_gif(
                scenario,
                planner=args.planner,
                compare=compare,
                max_frames=args.frames,
                name=name or Path(args.scenario).stem,
                timeout=args.timeout,
                limits=input_limits(args),
                width_px=args.width or 640,
                progress=bar,
            )
    finally:
        bar.close()
    try:
        out.write_bytes(image.data)
    except OSError as exc:
        raise ScenarioError(f"cannot write {out}: {exc.strerror or exc}", field="output") from None
    frames = f", {image.frames} frames" if suffix == ".gif" else ""
    print(f"wrote {out} ({image.size[0]}x{image.size[1]} px{frames}, {len(image.data)} bytes)")
    return 0

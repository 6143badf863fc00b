"""Pictures: sizes, the colour at known cells, frame counts, byte-for-byte determinism."""

from __future__ import annotations

import io
import json
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("PIL")

from PIL import Image

from caplan.cli import main
from caplan.cli.render import ProgressBar
from caplan.render import VizUnavailable, build_scene, render_gif, render_png
from caplan.render.animate import draw_frame
from caplan.render.figure import draw_figure, time_ticks
from caplan.render.scene import Scene, frame_times, parse_planners
from caplan.render.style import (
    FREE,
    WALL,
    band_of,
    field_palette,
    hex_rgb,
    route_colour,
)

# 14 x 8: a wall in row 4, an obstacle growing one Moore ring a step from (10, 1) up to 2 rings,
# and a surprise at t = 3 in the bottom-right corner.
WALLS = [
    "..............",
    "..............",
    "..............",
    "..............",
    "...@@@@@@.....",
    "..............",
    "..............",
    "..............",
]
SEED = (10, 1)


def scenario(**extra: Any) -> dict[str, Any]:
    base: dict[str, Any] = {
        "name": "test room",
        "grid": {"walls": WALLS},
        "start": [0, 6],
        "goal": [13, 3],
        "obstacles": [{"id": "fire", "cells": [list(SEED)], "rate": 1, "max_extent": 2}],
        "events": [
            {
                "at": 3,
                "type": "add_obstacle",
                "obstacle": {"id": "gas", "cells": [[13, 7]], "rate": 1, "max_extent": 1},
            }
        ],
    }
    base.update(extra)
    return base


def chebyshev_to_seed(cell: tuple[int, int]) -> int:
    return max(abs(cell[0] - SEED[0]), abs(cell[1] - SEED[1]))


@pytest.fixture(scope="module")
def scene() -> Scene:
    return build_scene(scenario())


def pixel(image: Image.Image, at: tuple[int, int]) -> tuple[int, int, int]:
    value = image.convert("RGB").getpixel(at)
    assert isinstance(value, tuple)
    return (int(value[0]), int(value[1]), int(value[2]))


def n_frames(image: Image.Image) -> int:
    return int(getattr(image, "n_frames", 1))


def quiet_trajectory_cells(scene: Scene, until: int | None = None) -> list[tuple[int, int]]:
    """Trajectory cells with no marker on or next to them (start, goal, ticks, replans)."""
    route = scene.routes[0]
    traj = route.result.trajectory
    last = len(traj) - 1 if until is None else until
    busy = {0, last, len(traj) - 1}
    busy |= {iv.start_time for iv in route.result.intervals}
    busy |= set(time_ticks(route.end_time))
    goal = scene.goals[-1][1]
    cells = []
    for t in range(1, last):
        if t in busy:
            continue
        cell = traj[t]
        if max(abs(cell[0] - goal[0]), abs(cell[1] - goal[1])) <= 3:
            continue
        if cell in traj[:t]:  # a wait: skip, the robot marker logic stays simple
            continue
        cells.append(cell)
    return cells


# -- the still figure -------------------------------------------------------------------------
def test_png_size_and_pixels_at_known_cells(scene: Scene) -> None:
    image = draw_figure(scene)
    png = Image.open(io.BytesIO(image.data))
    assert png.format == "PNG"
    assert png.size == image.size
    assert png.size[0] == 800
    g = image.geometry
    assert g.sx > 20  # 14 columns at README width: cells are big enough to read

    # A wall cell is the wall colour.
    assert pixel(png, g.centre((5, 4))) == hex_rgb(WALL)
    # An obstacle cell two rings out is occupied from t = 2: its band colour, not free white.
    cell = (8, 3)
    assert scene.field[cell[1], cell[0]] == chebyshev_to_seed(cell) == 2
    palette = field_palette(scene.end_time)
    want = palette[int(band_of(np.array([2]), scene.end_time)[0])]
    assert pixel(png, g.centre(cell)) == want
    assert want != hex_rgb(FREE)
    # A free cell nothing ever reaches stays white.
    assert pixel(png, g.centre((1, 1))) == hex_rgb(FREE)
    # The executed trajectory is drawn in the planner's colour through its cells' centres.
    colour = hex_rgb(route_colour(scene.routes[0].planner))
    cells = quiet_trajectory_cells(scene)
    assert cells, "the test scenario should leave some trajectory cells unmarked"
    for c in cells:
        assert pixel(png, g.centre(c)) == colour, c


def test_png_at_time_shows_only_what_is_occupied_then(scene: Scene) -> None:
    image = draw_figure(scene, at=1)
    png = Image.open(io.BytesIO(image.data))
    g = image.geometry
    palette = field_palette(scene.end_time)
    ring1, ring2 = (9, 2), (8, 3)
    assert pixel(png, g.centre(ring1)) == palette[int(band_of(np.array([1]), scene.end_time)[0])]
    assert pixel(png, g.centre(ring2)) == hex_rgb(FREE)  # occupied only from t = 2
    # The surprise obstacle appears at t = 3: at t = 1 its seed is still free.
    assert pixel(png, g.centre((12, 7))) == hex_rgb(FREE)


def test_png_is_deterministic(scene: Scene) -> None:
    first = draw_figure(scene).data
    assert draw_figure(scene).data == first
    again = render_png(scenario())
    assert again.data == first  # planning again gives the same picture too


def test_compare_draws_every_planner(scene: Scene) -> None:
    image = render_png(scenario(), compare=("adaptive", "exact_time", "exact_length"))
    rgb = np.asarray(Image.open(io.BytesIO(image.data)).convert("RGB")).reshape(-1, 3)
    colours = {(int(r), int(g), int(b)) for r, g, b in np.unique(rgb, axis=0)}
    for name in ("adaptive", "exact_time", "exact_length"):
        assert hex_rgb(route_colour(name)) in colours, name


def test_parse_planners() -> None:
    assert parse_planners("adaptive, exact_time,adaptive") == ("adaptive", "exact_time")
    with pytest.raises(Exception, match="unknown planner 'astar'"):
        parse_planners("adaptive,astar")


# -- the animation ----------------------------------------------------------------------------
def test_gif_has_one_frame_per_step_when_short(scene: Scene) -> None:
    image = render_gif(scenario())
    gif = Image.open(io.BytesIO(image.data))
    assert gif.format == "GIF"
    assert gif.size == image.size
    assert n_frames(gif) == image.frames == scene.end_time + 1


def test_gif_is_capped_and_keeps_the_surprise(scene: Scene) -> None:
    cap = 5
    assert scene.end_time + 1 > cap
    image = render_gif(scenario(), max_frames=cap)
    gif = Image.open(io.BytesIO(image.data))
    assert n_frames(gif) == cap
    times = frame_times(scene.end_time, cap, keep=[3])
    assert times[0] == 0 and times[-1] == scene.end_time and 3 in times


def test_gif_frame_pixels(scene: Scene) -> None:
    t = 2
    frame, g = draw_frame(scene, t)
    palette = field_palette(scene.end_time)
    assert pixel(frame, g.centre((4, 4))) == hex_rgb(WALL)
    ring2 = (8, 3)
    assert pixel(frame, g.centre(ring2)) == palette[int(band_of(np.array([2]), scene.end_time)[0])]
    before, _ = draw_frame(scene, 1)
    assert pixel(before, g.centre(ring2)) == hex_rgb(FREE)
    # Frames are the frames of the GIF: frame t of a full-length GIF is the same picture.
    gif = Image.open(io.BytesIO(render_gif(scenario()).data))
    gif.seek(t)
    assert pixel(gif, g.centre(ring2)) == pixel(frame, g.centre(ring2))
    # The trajectory so far is drawn in the route colour; the rest of it not yet.
    route = scene.routes[0]
    late = route.end_time - 1
    last_frame, _ = draw_frame(scene, late)
    colour = hex_rgb(route_colour(route.planner))
    cells = quiet_trajectory_cells(scene, until=late)
    assert cells
    for c in cells:
        assert pixel(last_frame, g.centre(c)) == colour, c


def test_gif_is_deterministic() -> None:
    assert render_gif(scenario()).data == render_gif(scenario()).data


def test_frame_times() -> None:
    assert frame_times(4, 10) == [0, 1, 2, 3, 4]
    for end, cap in [(500, 200), (201, 200), (1000, 7), (50, 2)]:
        times = frame_times(end, cap, keep=[13])
        assert len(times) == cap
        assert times == sorted(set(times))
        assert times[0] == 0 and times[-1] == end
        if cap > 2:
            assert 13 in times


# -- the command line -------------------------------------------------------------------------
def write_scenario(tmp_path: Path) -> Path:
    path = tmp_path / "room.json"
    path.write_text(json.dumps(scenario()), encoding="utf-8")
    return path


def opened(path: Path) -> Image.Image:
    """The image in ``path``, read whole so that no file stays open."""
    return Image.open(io.BytesIO(path.read_bytes()))


def test_cli_png_gif_and_at(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = write_scenario(tmp_path)
    assert main(["render", str(src), "-o", str(tmp_path / "a.png")]) == 0
    assert opened(tmp_path / "a.png").size[0] == 800
    assert main(["render", str(src), "-o", str(tmp_path / "a.gif"), "--frames", "4"]) == 0
    assert n_frames(opened(tmp_path / "a.gif")) == 4
    assert (
        main(["render", str(src), "-o", str(tmp_path / "b.png"), "--at", "2", "--width", "500"])
        == 0
    )
    assert opened(tmp_path / "b.png").size[0] == 500
    assert (
        main(
            ["render", str(src), "-o", str(tmp_path / "c.png"), "--compare", "adaptive,exact_time"]
        )
        == 0
    )
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["-o", "x.jpg"], "use a name ending in .png or .gif"),
        (["-o", "x.gif", "--at", "3"], "--at draws one moment"),
        (["-o", "x.png", "--compare", "adaptive,nope"], "unknown planner 'nope'"),
        (["-o", "x.gif", "--frames", "1"], "--frames must be 2..1000"),
        (["-o", "x.png", "--at", "-1"], "at must be an integer time step from 0"),
        (["-o", "x.png", "--at", str(10**20)], "at must be an integer time step from 0"),
    ],
)
def test_cli_bad_arguments(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    src = write_scenario(tmp_path)
    out = [a if not a.startswith("x.") else str(tmp_path / a) for a in args]
    assert main(["render", str(src), *out]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


def test_cli_without_viz_says_how_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    src = write_scenario(tmp_path)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib now fails
    assert main(["render", str(src), "-o", str(tmp_path / "a.png")]) == 2
    err = capsys.readouterr().err
    assert 'pip install "caplan[viz]"' in err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "a.png").exists()
    with pytest.raises(VizUnavailable):
        render_png(scenario())


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_only_on_a_terminal() -> None:
    term = _Terminal()
    bar = ProgressBar(term, delay=0.0)
    bar(3, 10)
    bar.close()
    assert "3/10" in term.getvalue() and term.getvalue().endswith("\n")
    pipe = io.StringIO()
    quiet = ProgressBar(pipe, delay=0.0)
    quiet(3, 10)
    quiet.close()
    assert pipe.getvalue() == ""
    slow_to_show = ProgressBar(_Terminal(), delay=3600.0)
    slow_to_show(1, 2)
    assert not slow_to_show.shown


# -- the service ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def server() -> Iterator[str]:
    from benchmarks.load import Server

    with Server(env={"CAPLAN_WARM_UP": "0"}) as running:
        yield running.url


def test_service_render_png(server: str, scene: Scene) -> None:
    answer = httpx.post(f"{server}/v1/render", json=scenario(), timeout=60)
    assert answer.status_code == 200, answer.text
    assert answer.headers["content-type"] == "image/png"
    assert answer.content == draw_figure(scene).data  # the same figure as the CLI's
    at = httpx.post(
        f"{server}/v1/render",
        params={"at": 2, "planner": "exact_time", "width": 400},
        json=scenario(),
        timeout=60,
    )
    assert at.status_code == 200
    assert Image.open(io.BytesIO(at.content)).size[0] == 400


@pytest.mark.parametrize(
    ("params", "body", "field"),
    [
        ({"planner": "astar"}, scenario(), "planner.name"),
        ({"at": -1}, scenario(), "at"),
        ({"compare": "adaptive,nope"}, scenario(), "compare"),
        ({}, scenario(start=[99, 0]), "start"),
        ({}, [1, 2], None),
    ],
)
def test_service_render_bad_input_is_422(
    server: str, params: dict[str, Any], body: Any, field: str | None
) -> None:
    answer = httpx.post(f"{server}/v1/render", params=params, json=body, timeout=60)
    assert answer.status_code == 422, answer.text
    error = answer.json()["error"]
    assert error["field"] == field
    assert error["message"]


def test_service_without_viz_is_501(tmp_path: Path) -> None:
    from benchmarks.load import Server

    # A Pillow that fails to import shadows the real one in the server's process only.
    (tmp_path / "PIL").mkdir()
    (tmp_path / "PIL" / "__init__.py").write_text("raise ImportError('no Pillow here')\n")
    path = os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])
    with Server(env={"CAPLAN_WARM_UP": "0", "PYTHONPATH": path}) as running:
        answer = httpx.post(f"{running.url}/v1/render", json=scenario(), timeout=60)
        assert httpx.get(f"{running.url}/healthz", timeout=10).status_code == 200
    assert answer.status_code == 501
    error = answer.json()["error"]
    assert error["code"] == "VIZ_MISSING"
    assert 'pip install "caplan[viz]"' in error["message"]


# -- every way a run can end draws ------------------------------------------------------------
ROOM = ["..........", "..........", "..@@@@@@..", "..........", ".........."]
ENDINGS: dict[str, dict[str, Any]] = {
    "no_path": {"grid": {"walls": ["..@..", "..@..", "..@.."]}, "start": [0, 0], "goal": [4, 0]},
    "collision": {
        "grid": {"walls": ROOM},
        "start": [0, 4],
        "goal": [9, 4],
        # Lands on the robot's row at t = 2, where it is by then: a surprise collision.
        "events": [
            {
                "at": 2,
                "type": "add_obstacle",
                "obstacle": {
                    "id": "boom",
                    "rate": 2,
                    "cells": [[1, 3], [2, 3], [3, 3], [1, 4], [2, 4], [3, 4]],
                },
            }
        ],
    },
    "moved_goal": {
        "grid": {"walls": ROOM},
        "start": [0, 4],
        "goal": [9, 4],
        "obstacles": [{"id": "f", "cells": [[5, 0]], "rate": 0.2}],
        "events": [{"at": 4, "type": "move_goal", "goal": [9, 0]}],
    },
    "hazard": {
        "grid": {"walls": ROOM},
        "start": [0, 4],
        "goal": [9, 0],
        "hazards": [
            {
                "arrival": [
                    [None] * 10,
                    [None] * 10,
                    [None] * 10,
                    [30, 25, 20, 15, 10, 5, 0, None, None, None],
                    [None] * 10,
                ],
                "per_step": 5,
            }
        ],
    },
}


@pytest.mark.parametrize("name", sorted(ENDINGS))
def test_every_ending_draws(name: str) -> None:
    data = ENDINGS[name]
    scene = build_scene(data)
    status = scene.routes[0].result.status
    assert status == {"no_path": "no_path", "collision": "collision"}.get(name, "reached")
    png = draw_figure(scene)
    assert Image.open(io.BytesIO(png.data)).size == png.size
    assert png.size[0] == 800
    late = draw_figure(scene, at=scene.end_time + 5)  # past the end: the robot stays put
    assert Image.open(io.BytesIO(late.data)).size[0] == 800
    gif = render_gif(data)
    assert n_frames(Image.open(io.BytesIO(gif.data))) == scene.end_time + 1


def test_core_never_imports_the_drawing_code() -> None:
    import subprocess

    code = (
        "import sys, caplan\n"
        "caplan.plan({'grid': {'walls': ['....']}, 'start': [0, 0], 'goal': [3, 0]})\n"
        "bad = [m for m in ('caplan.render', 'matplotlib', 'PIL') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)

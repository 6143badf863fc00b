"""ROS maps: the real TurtleBot3 map, the sample map, crafted pixels at the thresholds."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from caplan import plan
from caplan.errors import ScenarioError
from caplan.io.rosmap import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    classify_pixels,
    load_ros_map,
    read_map_yaml,
    write_ros_map,
)

REPO = Path(__file__).resolve().parent.parent
TURTLEBOT = REPO.parent / "shared" / "data" / "ros" / "turtlebot3_world" / "map.yaml"
SAMPLE = REPO / "examples" / "maps" / "sample_room.yaml"


@pytest.fixture(scope="module")
def turtlebot_yaml() -> Path:
    if not TURTLEBOT.is_file():
        pytest.fail(f"the TurtleBot3 map is missing at {TURTLEBOT}; shared/ sits beside the repo")
    return TURTLEBOT


@pytest.mark.parametrize("reading", ["humble", "jazzy"])
def test_turtlebot_map_reads_as_map_server_saved_it(turtlebot_yaml: Path, reading: str) -> None:
    # The PGM really has a comment line in its header (what map_saver writes).
    assert turtlebot_yaml.with_suffix(".pgm").read_bytes().split(b"\n")[1].startswith(b"#")
    ros = load_ros_map(turtlebot_yaml, reading=reading)  # type: ignore[arg-type]
    assert ros.shape == (384, 384)
    assert ros.meta.resolution == 0.05
    assert ros.meta.origin == (-10.0, -10.0, 0.0)
    assert ros.meta.mode == "trinary" and not ros.meta.negate
    # SOURCES.md: 254 free (7 939), 0 occupied (795), 205 unknown (138 722)
    assert int((ros.cells == FREE).sum()) == 7939
    assert int((ros.cells == OCCUPIED).sum()) == 795
    assert int((ros.cells == UNKNOWN).sum()) == 138722


def test_turtlebot_rows_are_not_flipped(turtlebot_yaml: Path) -> None:
    pixels = np.asarray(Image.open(turtlebot_yaml.with_suffix(".pgm")))
    ros = load_ros_map(turtlebot_yaml)
    assert not np.array_equal(pixels, pixels[::-1])  # the map is not symmetric top to bottom
    np.testing.assert_array_equal(ros.cells == OCCUPIED, pixels == 0)
    np.testing.assert_array_equal(ros.cells == FREE, pixels == 254)


def test_plan_across_the_turtlebot_world(turtlebot_yaml: Path) -> None:
    grid = load_ros_map(turtlebot_yaml).grid()
    assert grid["resolution"] == 0.05 and grid["origin"] == [-10.0, -10.0, 0.0]
    result = plan({"grid": grid, "start": [150, 190], "goal": [240, 190]}, planner="exact_length")
    assert result.status == "reached"
    assert result.verified.collision_free
    walls = load_ros_map(turtlebot_yaml).walls()
    assert all(not walls[y, x] for x, y in result.trajectory)


def test_sample_map_orientation_and_unknown_cells() -> None:
    ros = load_ros_map(SAMPLE)
    assert ros.shape == (24, 40)
    # The divider hangs from the north wall: walls near the top, the door near the bottom.
    assert ros.cells[1, 22] == OCCUPIED and ros.cells[15, 22] == FREE
    assert ros.cells[20, 35] == UNKNOWN
    assert ros.walls()[20, 35] and not ros.walls("free")[20, 35]
    rows = ros.grid("wall")["walls"]
    assert rows[1][22] == "@" and rows[15][22] == "."


def test_sample_maps_script_reproduces_the_committed_files(tmp_path: Path) -> None:
    subprocess.run(
        [sys.executable, str(REPO / "scripts" / "make_sample_maps.py"), "--out", str(tmp_path)],
        check=True,
        capture_output=True,
    )
    committed = REPO / "examples" / "maps"
    for name in (
        "sample_room.yaml",
        "sample_room.pgm",
        "sample_smoke.asc",
        "room.json",
        "turtlebot3.json",
        "flatland-crossing.json",
    ):
        assert (tmp_path / name).read_bytes() == (committed / name).read_bytes(), name


def test_write_then_read_gives_the_same_grid(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    walls = rng.random((13, 21)) < 0.3
    unknown = (rng.random((13, 21)) < 0.2) & ~walls
    write_ros_map(
        tmp_path / "m.yaml", walls, resolution=0.1, origin=(1.5, -2.0, 0.25), unknown=unknown
    )
    for reading in ("humble", "jazzy"):
        ros = load_ros_map(tmp_path / "m.yaml", reading=reading)
        np.testing.assert_array_equal(ros.cells == OCCUPIED, walls)
        np.testing.assert_array_equal(ros.cells == UNKNOWN, unknown)
        assert ros.meta.resolution == 0.1 and ros.meta.origin == (1.5, -2.0, 0.25)
        np.testing.assert_array_equal(ros.walls(), walls | unknown)


def _one(
    pixel: tuple[int, ...],
    reading: str,
    *,
    mode: str = "trinary",
    negate: bool = False,
    occupied: float = 0.65,
    free: float = 0.196,
) -> int:
    chans = np.array([[pixel]], dtype=np.uint8)
    has_alpha = len(pixel) in (2, 4)
    out = classify_pixels(
        chans,
        has_alpha=has_alpha,
        mode=mode,  # type: ignore[arg-type]
        negate=negate,
        occupied_thresh=occupied,
        free_thresh=free,
        reading=reading,
    )  # type: ignore[arg-type]
    return int(out[0, 0])


@pytest.mark.parametrize(
    ("pixel", "kw", "humble", "jazzy"),
    [
        # p exactly at occupied_thresh: strict > in humble, inclusive >= in jazzy (float32 p)
        ((51,), {"occupied": 0.8}, UNKNOWN, OCCUPIED),
        ((0,), {"occupied": 1.0}, UNKNOWN, OCCUPIED),
        # p exactly at free_thresh: strict < in humble, inclusive <= in jazzy
        ((204,), {"free": 0.2}, UNKNOWN, FREE),
        ((255,), {"free": 0.0}, UNKNOWN, FREE),
        # clear cases agree
        ((0,), {}, OCCUPIED, OCCUPIED),
        ((254,), {}, FREE, FREE),
        ((205,), {}, UNKNOWN, UNKNOWN),
        ((255,), {"negate": True}, OCCUPIED, OCCUPIED),
        # colour: humble takes the channel mean (170, p = 1/3), jazzy the luma (179, p = 0.298)
        ((0, 255, 255), {"occupied": 0.32, "free": 0.1}, OCCUPIED, UNKNOWN),
        # alpha: averaged in by humble's trinary mode, unknown below 255 in jazzy
        ((255, 254), {}, FREE, UNKNOWN),
        ((255, 255, 255, 254), {}, FREE, UNKNOWN),
        ((0, 0, 0, 255), {}, OCCUPIED, OCCUPIED),
        # scale mode: a pixel that is not opaque is unknown in both
        ((255, 255, 255, 128), {"mode": "scale"}, UNKNOWN, UNKNOWN),
        ((255, 255, 255, 255), {"mode": "scale"}, FREE, FREE),
        ((128,), {"mode": "scale"}, UNKNOWN, UNKNOWN),  # partly occupied: no such caplan cell
        # raw mode: the byte is an occupancy percentage
        ((100,), {"mode": "raw"}, OCCUPIED, OCCUPIED),
        ((0,), {"mode": "raw"}, FREE, FREE),
        ((50,), {"mode": "raw"}, UNKNOWN, UNKNOWN),
        ((65,), {"mode": "raw"}, UNKNOWN, OCCUPIED),
        ((205,), {"mode": "raw"}, UNKNOWN, UNKNOWN),
    ],
)
def test_threshold_readings_on_crafted_pixels(
    pixel: tuple[int, ...], kw: dict[str, object], humble: int, jazzy: int
) -> None:
    assert _one(pixel, "humble", **kw) == humble  # type: ignore[arg-type]
    assert _one(pixel, "jazzy", **kw) == jazzy  # type: ignore[arg-type]


def test_crafted_png_through_the_file_reader(tmp_path: Path) -> None:
    # An RGBA PNG: the Pillow path, alpha included, and which row is north.
    rgba = np.zeros((2, 3, 4), dtype=np.uint8)
    rgba[...] = (255, 255, 255, 255)
    rgba[0, 0] = (0, 0, 0, 255)  # top-left: a wall in both readings
    rgba[1, 2] = (255, 255, 255, 200)  # semi-transparent white
    Image.fromarray(rgba, "RGBA").save(tmp_path / "m.png")
    (tmp_path / "m.yaml").write_text(
        "image: m.png\nresolution: 1.0\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n",
        encoding="utf-8",
    )
    humble = load_ros_map(tmp_path / "m.yaml", reading="humble").cells
    jazzy = load_ros_map(tmp_path / "m.yaml", reading="jazzy").cells
    assert humble[0, 0] == OCCUPIED and jazzy[0, 0] == OCCUPIED
    assert humble[1, 0] == FREE
    assert humble[1, 2] == FREE and jazzy[1, 2] == UNKNOWN


def _yaml(tmp_path: Path, body: str) -> Path:
    Image.fromarray(np.full((2, 2), 254, dtype=np.uint8), "L").save(tmp_path / "m.pgm")
    path = tmp_path / "m.yaml"
    path.write_text(body, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("body", "field"),
    [
        (
            "image: m.pgm\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n",
            "map.resolution",
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0]\nnegate: 0\noccupied_thresh: 1.5\n"
            "free_thresh: 0.2\n",
            "map.occupied_thresh",
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: zero\nnegate: 0\noccupied_thresh: 0.65\n"
            "free_thresh: 0.2\n",
            "map.origin",
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: fancy\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.2\n",
            "map.mode",
        ),
        (
            "resolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\n"
            "free_thresh: 0.2\n",
            "map.image",
        ),
        ("image: [unclosed\n", "map"),
    ],
)
def test_bad_yaml_names_the_field(tmp_path: Path, body: str, field: str) -> None:
    with pytest.raises(ScenarioError) as info:
        read_map_yaml(_yaml(tmp_path, body))
    assert info.value.field == field


def test_image_path_instead_of_yaml_is_refused(tmp_path: Path) -> None:
    path = _yaml(tmp_path, "")
    with pytest.raises(ScenarioError, match="give the map's YAML"):
        load_ros_map(path.with_suffix(".pgm"))


def test_missing_image_is_a_clear_error(tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(
        "image: nothere.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.2\n",
        encoding="utf-8",
    )
    with pytest.raises(ScenarioError, match="cannot read map image") as info:
        load_ros_map(path)
    assert info.value.field == "map.image"


def _map_with_image(tmp_path: Path, image: Image.Image, name: str) -> Path:
    image.save(tmp_path / name)
    path = tmp_path / "m.yaml"
    path.write_text(
        f"image: {name}\nresolution: 1\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n",
        encoding="utf-8",
    )
    return path


def test_palette_png_reads_through_its_colours(tmp_path: Path) -> None:
    image = Image.fromarray(np.array([[0, 254], [205, 254]], dtype=np.uint8), "L").convert("P")
    ros = load_ros_map(_map_with_image(tmp_path, image, "m.png"))
    np.testing.assert_array_equal(ros.cells, [[OCCUPIED, FREE], [UNKNOWN, FREE]])


def test_sixteen_bit_images_are_refused_clearly(tmp_path: Path) -> None:
    image = Image.fromarray(np.full((2, 2), 60000, dtype=np.uint16))
    with pytest.raises(ScenarioError, match="8 bits per channel"):
        load_ros_map(_map_with_image(tmp_path, image, "m.png"))


def test_without_pyyaml_the_error_says_how_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "yaml", None)
    with pytest.raises(ScenarioError, match=r"pip install 'caplan\[maps\]'"):
        read_map_yaml(SAMPLE)


@pytest.mark.parametrize(
    ("grid", "message"),
    [
        ({"width": 2, "height": 2, "origin": [0, 0]}, "origin needs resolution"),
        ({"width": 2, "height": 2, "resolution": 0}, "greater than 0"),
        ({"width": 2, "height": 2, "resolution": 1, "origin": [0, float("nan")]}, "finite"),
    ],
)
def test_grid_frame_fields_are_checked(grid: dict[str, object], message: str) -> None:
    from caplan.scenario import load_scenario

    with pytest.raises(ScenarioError, match=message) as info:
        load_scenario({"grid": grid, "start": [0, 0], "goal": [1, 1]})
    assert (info.value.field or "").startswith("grid")

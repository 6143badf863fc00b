"""Write the small sample maps of ``examples/maps/``: a ROS map, a smoke raster and two scenarios.

    python scripts/make_sample_maps.py [--out examples/maps]

Everything is computed from the constants below (no randomness), so running it again gives the
same bytes. The files:

- ``sample_room.yaml`` + ``sample_room.pgm`` - a 40 x 24 ROS map at 0.25 m (10 m x 6 m), saved
  the way ``map_saver`` saves (0 wall, 254 free, 205 unknown, a ``#`` comment in the PGM
  header): two rooms joined by a door in a wall that hangs from the north wall, and an unknown
  patch in the south-east corner.
- ``sample_smoke.asc`` - smoke arrival time in seconds from the west room's south-west corner,
  spreading 0.2 m/s around the walls, as an ESRI ASCII grid with a lower-case
  ``NODATA_value`` (walls and cells beyond 9 m: never) and rows wrapped every 10 values.
- ``room.json`` - a robot in the west room that must leave through the door; the map comes in
  through ``grid.ros``.
- ``turtlebot3.json`` - a robot crossing the TurtleBot3 world, to run with
  ``--map ../shared/data/ros/turtlebot3_world/map.yaml`` (the grid in the file is a stand-in).
- ``flatland-crossing.json`` - a robot crossing the 100 x 100 FARSITE flatland grid (30 m
  cells) west to east, south of the ignition, to run with the fire raster in
  ``../shared/data/farsite/`` (see the README).
"""

from __future__ import annotations

import argparse
import heapq
import json
import math
from pathlib import Path

import numpy as np
import numpy.typing as npt

from caplan.io.esri import Raster, write_esri_ascii
from caplan.io.rosmap import write_ros_map

WIDTH, HEIGHT = 40, 24
RESOLUTION = 0.25
ORIGIN = (-5.0, -3.0, 0.0)
DOOR_ROWS = range(14, 18)  # the gap in the dividing wall, south of its middle
DIVIDER_COL = 22
SMOKE_SOURCE = (2, 20)  # [x, y]: the south-west corner of the west room
SMOKE_SPEED = 0.2  # metres per second
SMOKE_REACH = 9.0  # metres; farther cells are never reached


def room_walls() -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    walls = np.zeros((HEIGHT, WIDTH), dtype=np.bool_)
    walls[0, :] = walls[-1, :] = True
    walls[:, 0] = walls[:, -1] = True
    walls[: DOOR_ROWS.start, DIVIDER_COL] = True  # hangs from the north wall
    walls[DOOR_ROWS.stop :, DIVIDER_COL] = True
    walls[4:7, 30:34] = True  # a cabinet in the east room
    unknown = np.zeros_like(walls)
    unknown[18:23, 33:39] = True  # never seen by the robot that mapped the rooms
    return walls, unknown


def smoke_arrival(walls: npt.NDArray[np.bool_]) -> npt.NDArray[np.float64]:
    """Seconds until smoke arrives: shortest 8-connected distance around walls / speed."""
    dist = np.full(walls.shape, np.inf)
    sx, sy = SMOKE_SOURCE
    dist[sy, sx] = 0.0
    heap = [(0.0, sx, sy)]
    while heap:
        d, x, y = heapq.heappop(heap)
        if d > dist[y, x]:
            continue
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = x + dx, y + dy
                if (dx or dy) and 0 <= nx < WIDTH and 0 <= ny < HEIGHT and not walls[ny, nx]:
                    nd = d + math.hypot(dx, dy) * RESOLUTION
                    if nd < dist[ny, nx]:
                        dist[ny, nx] = nd
                        heapq.heappush(heap, (nd, nx, ny))
    seconds = np.round(dist / SMOKE_SPEED, 1)
    seconds[(dist > SMOKE_REACH) | walls] = np.nan
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", default=str(Path(__file__).resolve().parents[1] / "examples" / "maps")
    )
    out = Path(parser.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)

    walls, unknown = room_walls()
    write_ros_map(
        out / "sample_room.yaml",
        walls,
        resolution=RESOLUTION,
        origin=ORIGIN,
        unknown=unknown,
        comment="CREATOR: caplan make_sample_maps.py 0.250 m/pix",
    )
    smoke = Raster(values=smoke_arrival(walls), xll=ORIGIN[0], yll=ORIGIN[1], cellsize=RESOLUTION)
    write_esri_ascii(out / "sample_smoke.asc", smoke, per_line=10)

    room = {
        "name": "sample room: leave before the smoke closes the door",
        "description": "ROS map examples/maps/sample_room.yaml; run with --hazard "
        "examples/maps/sample_smoke.asc --hazard-unit s --per-step 1",
        "grid": {"ros": "sample_room.yaml"},
        "start": [3, 3],
        "goal": [36, 12],
    }
    flatland = {
        "name": "crossing the FARSITE flatland grid ahead of the fire",
        "description": "100 x 100 cells of 30 m (the FARSITE flatland example); run with "
        "--hazard ../shared/data/farsite/flatland_centerIgnit_3mph0deg7hr_atmRAWS_ArrivalTime.asc"
        " --hazard-unit min --per-step 1",
        "grid": {"width": 100, "height": 100, "resolution": 30.0, "origin": [20000.0, 20000.0]},
        "start": [2, 60],
        "goal": [97, 60],
    }
    turtlebot = {
        "name": "across the TurtleBot3 world",
        "description": "run with --map ../shared/data/ros/turtlebot3_world/map.yaml (384 x 384 "
        "at 0.05 m); the grid below only stands in until --map replaces it",
        "grid": {"width": 384, "height": 384},
        "start": [150, 190],
        "goal": [240, 190],
    }
    for name, scenario in (
        ("room.json", room),
        ("turtlebot3.json", turtlebot),
        ("flatland-crossing.json", flatland),
    ):
        (out / name).write_text(json.dumps(scenario, indent=2) + "\n", encoding="utf-8")
    print(f"wrote sample maps to {out}")


if __name__ == "__main__":
    main()

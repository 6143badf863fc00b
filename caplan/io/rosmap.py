"""ROS occupancy maps: a ``map_server`` / ``nav2_map_server`` YAML file and its PGM or PNG image.

The YAML keys are those both map servers read: ``image`` (a path, relative to the YAML file
unless absolute), ``resolution`` (metres per pixel), ``origin`` ``[x, y, yaw]`` (the pose of the
lower-left pixel), ``negate``, ``occupied_thresh``, ``free_thresh`` and ``mode`` (``trinary``
when absent; ``scale`` and ``raw`` too).

A pixel becomes an occupancy ``p`` in [0, 1]: ``p = (255 - v) / 255``, or ``v / 255`` with
``negate``. How ``v`` is taken from the pixel and how ``p`` meets the thresholds changed between
ROS releases, so both readings are offered (``reading=``, ``--ros-thresholds``):

``humble`` (ROS 1 ``map_server`` and ROS 2 up to Humble)
    ``v`` is the mean of the pixel's channels; in trinary mode an alpha channel is averaged in
    with the colours, in scale mode it is left out and a pixel that is not opaque is unknown.
    Strict tests: ``p > occupied_thresh`` is occupied, ``p < free_thresh`` free, else unknown.
    Read in ros-planning/navigation ``map_server/src/image_loader.cpp`` (commit 0b10dd72,
    ``color_avg``, ``avg_channels``, ``if(occ > occ_th) ... else if(occ < free_th)``) and in
    ros-navigation/navigation2 ``nav2_map_server/src/map_io.cpp`` (commit 000b462d, the
    GraphicsMagick per-pixel loop: ``occupied_thresh < occ``, ``occ < free_thresh``, alpha
    pushed into the channel mean in trinary mode, ``alphaQuantum() != OpaqueOpacity`` in scale).
    ROS 1 makes only fully transparent pixels unknown in scale mode (``alpha < 1.0`` on a byte);
    caplan follows nav2 here: any alpha below 255.
``jazzy`` (the vectorised loader nav2 has had since its PR #5071, merged April 2025)
    ``v`` is the image converted to grey (luma; caplan uses Pillow's ITU-R 601-2 weights, which
    may differ from GraphicsMagick's by a grey level on colour images, not on grey ones),
    ``p`` is computed in 32-bit floats as the C++ does, tests are inclusive
    (``p >= occupied_thresh`` occupied, then ``p <= free_thresh`` free), and any pixel with
    alpha < 255 is unknown in trinary and scale modes. Read in ``nav2_map_server/src/map_io.cpp``
    on the main line (commit badd3777 of a fork of ros-navigation/navigation2: the Eigen
    ``normalized.array() >= load_parameters.occupied_thresh`` masks and
    ``(alpha_array < 255).select(OCC_GRID_UNKNOWN, ...)``). The name follows the distribution
    this reading is usually credited to; which release branches carry the change was not
    checked against their sources here, so choose by the behaviour, not the name.

caplan's cells are walls or free, so a ROS map becomes three classes: occupied (a wall), free,
and unknown (the ROS -1, and in scale mode the partly occupied values between the thresholds),
which ``unknown="wall"`` (the safe default) or ``"free"`` settles. Raw mode stores the grey value
itself as an occupancy percentage (0-100; other values unknown, ``negate`` ignored as in nav2);
caplan compares ``value / 100`` with the thresholds using the reading's tests.

Orientation: image row 0 is the top (north) edge and stays grid row 0; ROS itself flips rows so
that its cell (0, 0) is the lower-left pixel, which is why ``origin`` names the lower-left corner.
World coordinates of a cell's centre are therefore ``x = origin_x + (col + 0.5) * resolution``
and ``y = origin_y + (height - 1 - row + 0.5) * resolution`` (``caplan.io.exports``).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from caplan.errors import ScenarioError

__all__ = [
    "FREE",
    "MODES",
    "OCCUPIED",
    "READINGS",
    "UNKNOWN",
    "MapMeta",
    "Reading",
    "RosMap",
    "UnknownAs",
    "classify_pixels",
    "load_ros_map",
    "read_map_yaml",
    "write_ros_map",
]

Reading = Literal["humble", "jazzy"]
UnknownAs = Literal["wall", "free"]
Mode = Literal["trinary", "scale", "raw"]
READINGS: tuple[Reading, ...] = ("humble", "jazzy")
MODES: tuple[Mode, ...] = ("trinary", "scale", "raw")

OCCUPIED, FREE, UNKNOWN = np.int8(1), np.int8(0), np.int8(-1)

BoolGrid = npt.NDArray[np.bool_]
CellGrid = npt.NDArray[np.int8]
FloatArray = npt.NDArray[np.float64]

_INSTALL = "install the maps extra: pip install 'caplan[maps]'"


def _yaml() -> Any:
    try:
        return importlib.import_module("yaml")
    except ImportError:
        raise ScenarioError(f"reading ROS map YAML needs PyYAML; {_INSTALL}") from None


def _pil_image() -> Any:
    try:
        return importlib.import_module("PIL.Image")
    except ImportError:
        raise ScenarioError(f"reading map images needs Pillow; {_INSTALL}") from None


@dataclass(frozen=True)
class MapMeta:
    """The YAML half of a ROS map, checked."""

    image: Path
    resolution: float
    origin: tuple[float, float, float]
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: Mode = "trinary"


@dataclass(frozen=True)
class RosMap:
    """A loaded ROS map: each cell OCCUPIED (1), FREE (0) or UNKNOWN (-1); row 0 on top."""

    meta: MapMeta
    cells: CellGrid
    reading: Reading

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.cells.shape[0]), int(self.cells.shape[1])

    def walls(self, unknown: UnknownAs = "wall") -> BoolGrid:
        """True where caplan should see a wall; unknown cells follow ``unknown``."""
        if unknown not in ("wall", "free"):
            raise ScenarioError(
                f"unknown cells are 'wall' or 'free', got {unknown!r}", field="unknown"
            )
        blocked = self.cells == OCCUPIED
        if unknown == "wall":
            blocked |= self.cells == UNKNOWN
        return np.asarray(blocked)

    def grid(self, unknown: UnknownAs = "wall") -> dict[str, Any]:
        """A scenario ``grid`` object: rows of ``@``/``.`` plus ``resolution`` and ``origin``."""
        chars = np.where(self.walls(unknown), np.uint8(ord("@")), np.uint8(ord(".")))
        rows = [row.tobytes().decode("ascii") for row in chars.astype(np.uint8)]
        return {
            "walls": rows,
            "resolution": self.meta.resolution,
            "origin": list(self.meta.origin),
        }


def _number(doc: dict[str, Any], key: str, where: str) -> float:
    if key not in doc:
        raise ScenarioError(f"{where}: the map YAML has no {key!r}", field=f"map.{key}")
    value = doc[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ScenarioError(
            f"{where}: {key} must be a finite number, got {value!r}", field=f"map.{key}"
        )
    return float(value)


def read_map_yaml(path: str | Path) -> MapMeta:
    """Parse and check a map YAML file; the image path is resolved against its folder."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read map YAML {path}: {exc}", field="map") from None
    yaml = _yaml()
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path} is not valid YAML: {exc}", field="map") from None
    if not isinstance(doc, dict):
        raise ScenarioError(
            f"{path}: a map YAML is a mapping of keys, got {type(doc).__name__}", field="map"
        )
    image = doc.get("image")
    if not isinstance(image, str) or not image.strip():
        raise ScenarioError(
            f"{path}: 'image' must name the PGM/PNG file, got {image!r}", field="map.image"
        )
    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    resolution = _number(doc, "resolution", str(path))
    if resolution <= 0:
        raise ScenarioError(
            f"{path}: resolution must be > 0, got {resolution}", field="map.resolution"
        )
    origin = doc.get("origin")
    if (
        not isinstance(origin, list)
        or len(origin) not in (2, 3)
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in origin
        )
    ):
        raise ScenarioError(
            f"{path}: origin must be [x, y, yaw] numbers, got {origin!r}", field="map.origin"
        )
    ox, oy, *rest = (float(v) for v in origin)
    occupied = _number(doc, "occupied_thresh", str(path))
    free = _number(doc, "free_thresh", str(path))
    for key, value in (("occupied_thresh", occupied), ("free_thresh", free)):
        if not 0.0 <= value <= 1.0:
            raise ScenarioError(
                f"{path}: {key} must be within [0, 1], got {value}", field=f"map.{key}"
            )
    negate = doc.get("negate", 0)
    if negate not in (0, 1):  # True/False compare equal to 1/0
        raise ScenarioError(f"{path}: negate must be 0 or 1, got {negate!r}", field="map.negate")
    mode = doc.get("mode", "trinary")
    if mode not in MODES:
        raise ScenarioError(
            f"{path}: mode must be one of {', '.join(MODES)}, got {mode!r}", field="map.mode"
        )
    return MapMeta(
        image=image_path,
        resolution=resolution,
        origin=(ox, oy, rest[0] if rest else 0.0),
        negate=bool(negate),
        occupied_thresh=occupied,
        free_thresh=free,
        mode=mode,
    )


def _channels(image: Any, source: str) -> tuple[npt.NDArray[np.uint8], bool]:
    """The image as ``(H, W, C)`` 8-bit channels and whether the last channel is alpha."""
    mode = image.mode
    if mode == "1":
        image = image.convert("L")
    elif mode == "P":
        image = image.convert("RGBA" if "transparency" in image.info else "RGB")
    elif mode in ("I", "I;16", "I;16B", "I;16L", "F"):
        raise ScenarioError(
            f"{source}: {mode} images (16-bit or float) are not supported; save the map with "
            "8 bits per channel",
            field="map.image",
        )
    elif mode not in ("L", "LA", "RGB", "RGBA"):
        image = image.convert("RGB")
    data = np.asarray(image, dtype=np.uint8)
    if data.ndim == 2:
        data = data[:, :, None]
    return data, image.mode in ("LA", "RGBA")


def _grey(channels: npt.NDArray[np.uint8], has_alpha: bool) -> npt.NDArray[np.uint8]:
    """Luma of the colour channels (ITU-R 601-2, rounded as Pillow does)."""
    colour = channels[:, :, : channels.shape[2] - (1 if has_alpha else 0)]
    if colour.shape[2] == 1:
        return np.asarray(colour[:, :, 0])
    rgb = colour.astype(np.int64)
    luma = (rgb[:, :, 0] * 19595 + rgb[:, :, 1] * 38470 + rgb[:, :, 2] * 7471 + 0x8000) >> 16
    return np.asarray(luma.astype(np.uint8))


def classify_pixels(
    channels: npt.NDArray[np.uint8],
    *,
    has_alpha: bool,
    mode: Mode,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
    reading: Reading = "humble",
) -> CellGrid:
    """Per pixel ``OCCUPIED``/``FREE``/``UNKNOWN`` from ``(H, W, C)`` 8-bit channels."""
    if reading not in READINGS:
        raise ScenarioError(
            f"--ros-thresholds is one of {', '.join(READINGS)}, got {reading!r}",
            field="ros_thresholds",
        )
    chans = np.asarray(channels, dtype=np.uint8)
    if chans.ndim == 2:
        chans = chans[:, :, None]
    alpha = chans[:, :, -1] if has_alpha else None
    out = np.full(chans.shape[:2], UNKNOWN, dtype=np.int8)

    if mode == "raw":
        if reading == "humble":  # the mean of the colour channels, kept as a byte
            value = np.floor(chans[:, :, : chans.shape[2] - int(has_alpha)].mean(axis=2))
        else:
            value = _grey(chans, has_alpha).astype(np.float64)
        occ, free = _tests(value / 100.0, occupied_thresh, free_thresh, reading)
        valid = value <= 100  # other bytes are no occupancy percentage: unknown
        _assign(out, occ & valid, free & valid, reading)
        return out

    if reading == "humble":
        take = chans if (mode == "trinary" or not has_alpha) else chans[:, :, :-1]
        v = take.astype(np.float64).mean(axis=2)
        p = v / 255.0 if negate else (255.0 - v) / 255.0
        occ, free = _tests(p, occupied_thresh, free_thresh, reading)
        _assign(out, occ, free, reading)
        if mode == "scale" and alpha is not None:
            out[alpha < 255] = UNKNOWN
        return out

    # jazzy: 32-bit floats, as the C++ computes them, so pixels at a threshold fall alike
    grey = _grey(chans, has_alpha).astype(np.float32) / np.float32(255.0)
    p32 = grey if negate else np.float32(1.0) - grey
    occ, free = _tests(p32.astype(np.float64), occupied_thresh, free_thresh, reading)
    _assign(out, occ, free, reading)
    if alpha is not None:
        out[alpha < 255] = UNKNOWN
    return out


def _assign(out: CellGrid, occ: BoolGrid, free: BoolGrid, reading: Reading) -> None:
    """Humble tests occupied first (it wins); the jazzy masks apply free last (it wins)."""
    if reading == "humble":
        out[free] = FREE
        out[occ] = OCCUPIED
    else:
        out[occ] = OCCUPIED
        out[free] = FREE


def _tests(
    p: FloatArray, occupied: float, free: float, reading: Reading
) -> tuple[BoolGrid, BoolGrid]:
    if reading == "humble":
        return np.asarray(p > occupied), np.asarray(p < free)
    return np.asarray(p >= occupied), np.asarray(p <= free)


def load_ros_map(path: str | Path, *, reading: Reading = "humble") -> RosMap:
    """Load a ROS map from its YAML file (the image is found through the YAML's ``image``)."""
    path = Path(path)
    if path.suffix.lower() in (".pgm", ".png", ".bmp", ".jpg", ".jpeg"):
        raise ScenarioError(
            f"{path} is an image; give the map's YAML file, which holds its resolution, origin "
            "and thresholds",
            field="map",
        )
    meta = read_map_yaml(path)
    pil = _pil_image()
    try:
        with pil.open(meta.image) as image:
            image.load()
            channels, has_alpha = _channels(image, str(meta.image))
    except ScenarioError:
        raise
    except (OSError, ValueError, SyntaxError) as exc:
        raise ScenarioError(
            f"cannot read map image {meta.image}: {exc}", field="map.image"
        ) from None
    cells = classify_pixels(
        channels,
        has_alpha=has_alpha,
        mode=meta.mode,
        negate=meta.negate,
        occupied_thresh=meta.occupied_thresh,
        free_thresh=meta.free_thresh,
        reading=reading,
    )
    return RosMap(meta=meta, cells=cells, reading=reading)


def _fmt(value: float) -> str:
    return repr(float(value))


def write_ros_map(
    yaml_path: str | Path,
    walls: BoolGrid,
    *,
    resolution: float,
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
    unknown: BoolGrid | None = None,
    comment: str | None = "CREATOR: caplan",
) -> Path:
    """Write ``walls`` (row 0 on top) as a trinary map: a P5 PGM beside a YAML file.

    Pixels are written as ``map_saver`` does: 0 occupied, 254 free, 205 unknown, with
    thresholds 0.65 and 0.196, so either reading loads them back unchanged.
    Returns the image path.
    """
    yaml_path = Path(yaml_path)
    walls = np.asarray(walls, dtype=np.bool_)
    height, width = walls.shape
    pixels = np.full((height, width), 254, dtype=np.uint8)
    if unknown is not None:
        pixels[np.asarray(unknown, dtype=np.bool_)] = 205
    pixels[walls] = 0
    image_path = yaml_path.with_suffix(".pgm")
    header = b"P5\n"
    if comment:
        header += b"# " + comment.encode("ascii") + b"\n"
    header += f"{width} {height}\n255\n".encode("ascii")
    image_path.write_bytes(header + pixels.tobytes())
    ox, oy, yaw = origin
    yaml_path.write_text(
        f"image: {image_path.name}\n"
        f"resolution: {_fmt(resolution)}\n"
        f"origin: [{_fmt(ox)}, {_fmt(oy)}, {_fmt(yaw)}]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n",
        encoding="utf-8",
    )
    return image_path

"""ESRI ASCII grids (``.asc``): the raster text format fire and flood models write.

FARSITE and FlamMap write fire arrival time in minutes this way, LISFLOOD-FP its time of
inundation in hours. The format is a header of keyword-value pairs and then ``nrows * ncols``
numbers, the north row first:

    NCOLS 100            keywords in any case and any order
    NROWS 100
    XLLCORNER 20000.0    or XLLCENTER (likewise YLL...): the centre of the lower-left cell
    YLLCORNER 20000.0
    CELLSIZE 30.0
    NODATA_VALUE -9999   optional (default -9999): a cell the hazard never reaches
    -9999 -9999 0.5 ...

The reader does not trust line breaks: it reads every number after the header and reshapes them
to ``nrows x ncols`` (writers wrap long rows). NaN and the NODATA value both read as NaN.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from caplan.errors import ScenarioError

__all__ = [
    "DEFAULT_NODATA",
    "Raster",
    "format_esri_ascii",
    "parse_esri_ascii",
    "read_esri_ascii",
    "write_esri_ascii",
]

DEFAULT_NODATA = -9999.0

FloatArray = npt.NDArray[np.float64]

_KEYS = (
    "ncols",
    "nrows",
    "xllcorner",
    "xllcenter",
    "yllcorner",
    "yllcenter",
    "cellsize",
    "nodata_value",
)
_NUMBER = re.compile(
    r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf|infinity)$", re.IGNORECASE
)


@dataclass(frozen=True)
class Raster:
    """A north-up raster: ``values`` (rows north first, NaN = no data) and where it lies.

    ``xll``/``yll`` are the lower-left *corner* of the lower-left cell (a ``...CENTER`` header is
    converted); ``cellsize`` is the side of a square cell, in the raster's world units.
    """

    values: FloatArray
    xll: float = 0.0
    yll: float = 0.0
    cellsize: float = 1.0
    nodata: float = DEFAULT_NODATA
    source: str = "<raster>"

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.values.shape[0]), int(self.values.shape[1])

    def arrival_rows(self) -> list[list[float | None]]:
        """The values as a scenario hazard's ``arrival`` rows: ``None`` where never reached."""
        return [[None if math.isnan(v) else v for v in row] for row in self.values.tolist()]


def _err(source: str, message: str) -> ScenarioError:
    return ScenarioError(f"{source}: {message}", field="hazard")


def parse_esri_ascii(text: str, source: str = "<text>") -> Raster:
    """Parse the text of an ESRI ASCII grid (see the module docstring for the rules)."""
    tokens = text.split()
    header: dict[str, str] = {}
    i = 0
    while i < len(tokens) and not _NUMBER.match(tokens[i]):
        key = tokens[i].lower()
        if key not in _KEYS:
            raise _err(
                source,
                f"unknown header keyword {tokens[i]!r}; expected one of "
                "NCOLS NROWS XLLCORNER|XLLCENTER YLLCORNER|YLLCENTER CELLSIZE NODATA_VALUE",
            )
        if key in header:
            raise _err(source, f"header keyword {tokens[i]!r} appears twice")
        if i + 1 >= len(tokens):
            raise _err(source, f"header keyword {tokens[i]!r} has no value")
        header[key] = tokens[i + 1]
        i += 2

    def number(key: str) -> float:
        try:
            value = float(header[key])
        except ValueError:
            raise _err(source, f"{key.upper()} must be a number, got {header[key]!r}") from None
        if not math.isfinite(value):
            raise _err(source, f"{key.upper()} must be finite, got {header[key]!r}")
        return value

    for key in ("ncols", "nrows", "cellsize"):
        if key not in header:
            raise _err(source, f"the header has no {key.upper()}")
    ncols, nrows = number("ncols"), number("nrows")
    if not (ncols.is_integer() and nrows.is_integer() and ncols >= 1 and nrows >= 1):
        raise _err(
            source, f"NCOLS and NROWS must be whole numbers >= 1, got {ncols:g} and {nrows:g}"
        )
    cols, rows = int(ncols), int(nrows)
    cellsize = number("cellsize")
    if cellsize <= 0:
        raise _err(source, f"CELLSIZE must be > 0, got {cellsize:g}")
    origin = []
    for axis in ("x", "y"):
        corner, centre = f"{axis}llcorner", f"{axis}llcenter"
        if corner in header and centre in header:
            raise _err(source, f"give {corner.upper()} or {centre.upper()}, not both")
        if corner in header:
            origin.append(number(corner))
        elif centre in header:
            origin.append(number(centre) - cellsize / 2)
        else:
            raise _err(source, f"the header has no {corner.upper()} or {centre.upper()}")
    nodata = number("nodata_value") if "nodata_value" in header else DEFAULT_NODATA

    body = tokens[i:]
    if len(body) != rows * cols:
        raise _err(
            source,
            f"the header says {cols} x {rows} = {rows * cols} values but the file has {len(body)}",
        )
    try:
        values = np.array(body, dtype=np.float64)
    except ValueError:
        bad = next(k for k, tok in enumerate(body) if not _NUMBER.match(tok))
        raise _err(
            source, f"value {body[bad]!r} (row {bad // cols}, column {bad % cols}) is not a number"
        ) from None
    values = values.reshape(rows, cols)
    values[values == nodata] = np.nan
    if np.isinf(values).any():
        r, c = (int(v[0]) for v in np.nonzero(np.isinf(values)))
        raise _err(source, f"value at row {r}, column {c} is infinite; use NODATA_VALUE for never")
    return Raster(
        values=values, xll=origin[0], yll=origin[1], cellsize=cellsize, nodata=nodata, source=source
    )


def read_esri_ascii(path: str | Path) -> Raster:
    """Read an ESRI ASCII grid file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="ascii", errors="strict")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{path} is not an ESRI ASCII grid: byte {exc.start} is not ASCII "
            "text (a GeoTIFF needs the .tif suffix)",
            field="hazard",
        ) from None
    except OSError as exc:
        raise ScenarioError(
            f"cannot read raster {path}: {exc.strerror or exc}", field="hazard"
        ) from None
    return parse_esri_ascii(text, str(path))


def _num(value: float) -> str:
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def format_esri_ascii(raster: Raster, *, per_line: int | None = None) -> str:
    """The text of ``raster`` as an ESRI ASCII grid (NaN written as its NODATA value).

    ``per_line`` wraps each row after that many values, as some writers do.
    """
    values = np.asarray(raster.values, dtype=np.float64)
    if values.ndim != 2 or values.size == 0:
        raise ValueError(f"a raster is a non-empty 2-D array, got shape {values.shape}")
    rows, cols = values.shape
    lines = [
        f"ncols {cols}",
        f"nrows {rows}",
        f"xllcorner {_num(raster.xll)}",
        f"yllcorner {_num(raster.yll)}",
        f"cellsize {_num(raster.cellsize)}",
        f"NODATA_value {_num(raster.nodata)}",
    ]
    nodata = _num(raster.nodata)
    for row in values.tolist():
        cells = [nodata if math.isnan(v) else _num(v) for v in row]
        step = per_line or len(cells)
        lines.extend(" ".join(cells[k : k + step]) for k in range(0, len(cells), step))
    return "\n".join(lines) + "\n"


def write_esri_ascii(path: str | Path, raster: Raster, *, per_line: int | None = None) -> Path:
    """Write ``raster`` to ``path`` as an ESRI ASCII grid."""
    path = Path(path)
    path.write_text(format_esri_ascii(raster, per_line=per_line), encoding="ascii")
    return path

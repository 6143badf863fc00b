"""GeoTIFF arrival-time rasters (ELMFIRE writes seconds), read with rasterio (extra ``geo``).

rasterio is imported only when a GeoTIFF is read, so caplan works without it; without it the
reader says how to install it. Only north-up rasters with square cells are taken as they are; a
south-up one (positive pixel height) is flipped so that row 0 is north, and a rotated or sheared
one is an error (caplan does not resample).
"""

from __future__ import annotations

import importlib
import math
from pathlib import Path
from typing import Any

import numpy as np

from caplan.errors import ScenarioError
from caplan.io.esri import DEFAULT_NODATA, Raster

__all__ = ["read_geotiff", "write_geotiff"]

_INSTALL = "GeoTIFF rasters need rasterio: pip install 'caplan[geo]'"


def _rasterio() -> Any:
    try:
        return importlib.import_module("rasterio")
    except ImportError:
        raise ScenarioError(_INSTALL, field="hazard") from None


def read_geotiff(path: str | Path, band: int = 1) -> Raster:
    """Read one band of a GeoTIFF as a ``Raster`` (NaN where the band has no data)."""
    rasterio = _rasterio()
    path = Path(path)
    try:
        with rasterio.open(path) as ds:
            if not 1 <= band <= ds.count:
                raise ScenarioError(
                    f"{path}: band {band} asked for, the file has {ds.count}", field="hazard"
                )
            values = np.asarray(ds.read(band, masked=True).filled(np.nan), dtype=np.float64)
            a, b, c, d, e, f = (float(v) for v in tuple(ds.transform)[:6])
            nodata = ds.nodata
    except ScenarioError:
        raise
    except Exception as exc:  # rasterio's own error types live in a module we do not import
        raise ScenarioError(f"cannot read GeoTIFF {path}: {exc}", field="hazard") from None
    if b != 0.0 or d != 0.0:
        raise ScenarioError(
            f"{path}: the raster is rotated or sheared (transform b={b}, d={d}); "
            "caplan does not resample",
            field="hazard",
        )
    if not math.isclose(abs(a), abs(e), rel_tol=1e-9) or a <= 0:
        raise ScenarioError(
            f"{path}: cells must be square and west-to-east (pixel width {a}, height {e})",
            field="hazard",
        )
    rows = values.shape[0]
    if e > 0:  # south-up: flip so that row 0 is the north row, as everywhere in caplan
        values = values[::-1].copy()
        yll = f
    else:
        yll = f + e * rows
    if np.isinf(values).any():
        raise ScenarioError(
            f"{path}: the raster holds infinite values; mark never-reached cells as nodata",
            field="hazard",
        )
    return Raster(
        values=values,
        xll=c,
        yll=yll,
        cellsize=abs(a),
        nodata=DEFAULT_NODATA if nodata is None else float(nodata),
        source=str(path),
    )


def write_geotiff(path: str | Path, raster: Raster) -> Path:
    """Write ``raster`` as a one-band float64 north-up GeoTIFF (NaN stored as its nodata)."""
    rasterio = _rasterio()
    affine = importlib.import_module("affine")  # installed with rasterio
    path = Path(path)
    rows, cols = raster.shape
    north = raster.yll + rows * raster.cellsize
    values = np.where(np.isnan(raster.values), raster.nodata, raster.values)
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        height=rows,
        width=cols,
        count=1,
        dtype="float64",
        nodata=raster.nodata,
        transform=affine.Affine(raster.cellsize, 0.0, raster.xll, 0.0, -raster.cellsize, north),
    ) as ds:
        ds.write(values, 1)
    return path

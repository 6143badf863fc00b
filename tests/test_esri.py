"""ESRI ASCII grids and GeoTIFF: real FARSITE output, crafted headers, round trips, T."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from caplan import prepare
from caplan.errors import ScenarioError
from caplan.io.esri import Raster, format_esri_ascii, parse_esri_ascii, read_esri_ascii
from caplan.field import NEVER

REPO = Path(__file__).resolve().parent.parent
FARSITE = REPO.parent / "shared" / "data" / "farsite"
WIND_FROM_NORTH = "flatland_centerIgnit_3mph0deg7hr_atmRAWS_ArrivalTime.asc"
WIND_FROM_SOUTH = "flatland_centerIgnit_3mph180deg7hr_atmRAWS_ArrivalTime.asc"
PANTHER = "Panther_1177973_ArrivalTime.asc"


@pytest.fixture(scope="module")
def farsite() -> Path:
    if not FARSITE.is_dir():
        pytest.fail(f"FARSITE grids are missing at {FARSITE}; shared/ must sit beside the repo")
    return FARSITE


def test_flatland_grid_reads_as_farsite_wrote_it(farsite: Path) -> None:
    raster = read_esri_ascii(farsite / WIND_FROM_NORTH)
    assert raster.shape == (100, 100)
    assert (raster.xll, raster.yll, raster.cellsize, raster.nodata) == (
        20000.0,
        20000.0,
        30.0,
        -9999.0,
    )
    burned = ~np.isnan(raster.values)
    assert int(burned.sum()) == 3137
    assert np.nanmin(raster.values) == 0.0
    assert np.nanmax(raster.values) == pytest.approx(419.97)
    ignition = np.argwhere(raster.values == 0.0)
    assert ignition[:, 0].min() == 44  # the ignition begins on row 44 (SOURCES.md)


def test_mirror_image_wind_fails_if_rows_were_flipped(farsite: Path) -> None:
    # Wind from the north pushes the fire south (larger rows), wind from the south north.
    south = read_esri_ascii(farsite / WIND_FROM_NORTH).values
    north = read_esri_ascii(farsite / WIND_FROM_SOUTH).values
    south_rows = np.argwhere(~np.isnan(south))[:, 0].mean()
    north_rows = np.argwhere(~np.isnan(north))[:, 0].mean()
    assert south_rows == pytest.approx(60.27, abs=0.01)
    assert north_rows == pytest.approx(36.99, abs=0.01)
    # Row 80 burns only with wind from the north, row 20 only with wind from the south.
    assert (~np.isnan(south[80])).any() and np.isnan(north[80]).all()
    assert (~np.isnan(north[20])).any() and np.isnan(south[20]).all()


def test_panther_grid_on_real_terrain(farsite: Path) -> None:
    raster = read_esri_ascii(farsite / PANTHER)
    assert raster.shape == (648, 748)
    assert int((~np.isnan(raster.values)).sum()) == 20447
    assert np.nanmax(raster.values) == pytest.approx(4799.495)


FARSITE_STYLE = """ncols 5
nrows 3
xllcenter 100.5
yllcenter 200.5
cellsize 1.0
NODATA_value -1
0 1.5 2
 3 -1
-1 -1 7.25
8 9
  10 11 12.5 -1 -1
"""


def test_farsite_style_header_lower_case_nodata_and_wrapped_rows() -> None:
    raster = parse_esri_ascii(FARSITE_STYLE)
    nan = np.nan
    expected = np.array([[0, 1.5, 2, 3, nan], [nan, nan, 7.25, 8, 9], [10, 11, 12.5, nan, nan]])
    assert raster.shape == (3, 5)
    np.testing.assert_array_equal(raster.values, expected)
    assert raster.nodata == -1.0
    assert (raster.xll, raster.yll) == (100.0, 200.0)  # centres moved to corners


def test_too_few_values_is_an_error_naming_both_counts() -> None:
    with pytest.raises(ScenarioError, match="15 values but the file has 13"):
        parse_esri_ascii(FARSITE_STYLE.replace("12.5 -1 -1", "12.5"))


def test_header_in_any_case_and_order_default_nodata() -> None:
    text = "CellSize 2\nNROWS 2\nNCOLS 2\nXLLCORNER 0\nYLLCORNER 0\n1 -9999\n-9999 4\n"
    raster = parse_esri_ascii(text)
    assert raster.nodata == -9999.0
    assert raster.arrival_rows() == [[1.0, None], [None, 4.0]]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\nbands 3\n1 2\n",
            "unknown header keyword 'bands'",
        ),
        ("ncols 2\nnrows 1\nxllcorner 0\nxllcenter 0\nyllcorner 0\ncellsize 1\n1 2\n", "not both"),
        ("ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\n1 2\n", "no CELLSIZE"),
        ("ncols 2.5\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n", "whole numbers"),
        (
            "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 x2\n",
            r"'x2' \(row 0, column 1\)",
        ),
        ("ncols 2\nnrows 1\nyllcorner 0\ncellsize 1\n1 2\n", "no XLLCORNER or XLLCENTER"),
        ("ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 inf\n", "infinite"),
    ],
)
def test_bad_grids_are_clear_errors(text: str, match: str) -> None:
    with pytest.raises(ScenarioError, match=match):
        parse_esri_ascii(text, "crafted.asc")


def test_write_then_read_gives_the_same_values() -> None:
    rng = np.random.default_rng(3)
    values = np.round(rng.random((7, 11)) * 500, 3)
    values[rng.random((7, 11)) < 0.25] = np.nan
    raster = Raster(values=values, xll=-8363.0, yll=-11743.5, cellsize=30.0, nodata=-9999.0)
    for per_line in (None, 4):
        back = parse_esri_ascii(format_esri_ascii(raster, per_line=per_line))
        np.testing.assert_array_equal(back.values, values)
        assert (back.xll, back.yll, back.cellsize, back.nodata) == (
            -8363.0,
            -11743.5,
            30.0,
            -9999.0,
        )


def test_farsite_grid_round_trip_gives_the_same_occupancy_field(
    farsite: Path, tmp_path: Path
) -> None:
    raster = read_esri_ascii(farsite / WIND_FROM_NORTH)
    copy = tmp_path / "copy.asc"
    copy.write_text(format_esri_ascii(raster, per_line=7), encoding="ascii")
    again = read_esri_ascii(copy)
    np.testing.assert_array_equal(again.values, raster.values)

    def field_of(r: Raster) -> np.ndarray:
        world = prepare(
            {
                "grid": {"width": 100, "height": 100},
                "start": [2, 90],
                "goal": [97, 90],
                "hazards": [{"arrival": r.arrival_rows(), "per_step": 0.5}],
            }
        )
        assert world.hazard_field is not None
        return world.hazard_field

    field = field_of(raster)
    np.testing.assert_array_equal(field, field_of(again))
    burned = ~np.isnan(raster.values)
    np.testing.assert_array_equal(field[burned], np.floor(raster.values[burned] / 0.5))
    assert (field[~burned] == NEVER).all()


def test_geotiff_round_trip(farsite: Path, tmp_path: Path) -> None:
    pytest.importorskip("rasterio")
    from caplan.io.geotiff import read_geotiff, write_geotiff

    raster = read_esri_ascii(farsite / WIND_FROM_NORTH)
    write_geotiff(tmp_path / "fire.tif", raster)
    back = read_geotiff(tmp_path / "fire.tif")
    np.testing.assert_array_equal(back.values, raster.values)
    assert (back.xll, back.yll, back.cellsize) == (raster.xll, raster.yll, raster.cellsize)


def test_geotiff_without_rasterio_says_how_to_install(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from caplan.io.geotiff import read_geotiff

    monkeypatch.setitem(sys.modules, "rasterio", None)  # import rasterio now fails
    with pytest.raises(ScenarioError, match=r"pip install 'caplan\[geo\]'"):
        read_geotiff(tmp_path / "any.tif")


_finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)


@settings(deadline=None, max_examples=60)
@given(
    rows=st.integers(1, 6),
    cols=st.integers(1, 6),
    data=st.data(),
    per_line=st.one_of(st.none(), st.integers(1, 7)),
    nodata=st.sampled_from([-9999.0, -1.0, 0.0, 1e30]),
)
def test_any_raster_survives_format_then_parse(
    rows: int, cols: int, data: st.DataObject, per_line: int | None, nodata: float
) -> None:
    cells = data.draw(
        st.lists(
            st.one_of(st.none(), _finite.filter(lambda v: v != nodata)),
            min_size=rows * cols,
            max_size=rows * cols,
        )
    )
    values = np.array([np.nan if v is None else v for v in cells]).reshape(rows, cols)
    raster = Raster(
        values=values,
        xll=data.draw(_finite),
        yll=data.draw(_finite),
        cellsize=data.draw(st.floats(1e-3, 1e3)),
        nodata=nodata,
    )
    back = parse_esri_ascii(format_esri_ascii(raster, per_line=per_line))
    np.testing.assert_array_equal(back.values, values)
    assert (back.xll, back.yll, back.cellsize, back.nodata) == (
        raster.xll,
        raster.yll,
        raster.cellsize,
        nodata,
    )

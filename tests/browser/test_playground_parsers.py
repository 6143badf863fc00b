"""The page's own readers and colours, run in the browser, held equal to the library's: the
MovingAI and ESRI parsers against caplan's on the real data and on random rasters, the field
colours against the PNG's (caplan.render.style) for many end times."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from browser_support import REPO, open_page
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from playwright.sync_api import Browser, Page

from caplan.io.esri import Raster, format_esri_ascii, parse_esri_ascii
from caplan.io.movingai import read_movingai_map
from caplan.render.style import band_of, field_palette

MAPS = sorted((REPO / "data" / "movingai").glob("*.map"))
ASCS = sorted((REPO / "data" / "farsite").glob("flatland*.asc"))


@pytest.fixture(scope="module")
def js(browser: Browser, server: str) -> Iterator[Page]:
    """One page for the whole module: these tests call its modules, they change nothing."""
    yield from open_page(browser, f"{server}/", "parsers")


def js_map_rows(page: Page, text: str) -> list[str]:
    rows: list[str] = page.evaluate(
        """async (text) => {
            const { parseMovingAI } = await import('/static/js/files.js');
            const g = parseMovingAI(text);
            const rows = [];
            for (let y = 0; y < g.height; y++) {
                let r = '';
                for (let x = 0; x < g.width; x++) r += g.walls[y * g.width + x] ? '@' : '.';
                rows.push(r);
            }
            return rows;
        }""",
        text,
    )
    return rows


def js_arrival(page: Page, text: str) -> list[list[float | None]]:
    arrival: list[list[float | None]] = page.evaluate(
        """async (text) => {
            const { parseEsriAscii } = await import('/static/js/files.js');
            return parseEsriAscii(text).arrival;
        }""",
        text,
    )
    return arrival


@pytest.mark.parametrize("path", MAPS, ids=[p.name for p in MAPS])
def test_movingai_maps_read_as_the_library_reads_them(js: Page, path: Any) -> None:
    want = ["".join("." if c in ".GS" else "@" for c in row) for row in read_movingai_map(path)]
    assert js_map_rows(js, path.read_text()) == want


@pytest.mark.parametrize("path", ASCS, ids=[p.name for p in ASCS])
def test_fire_rasters_read_as_the_library_reads_them(js: Page, path: Any) -> None:
    want = parse_esri_ascii(path.read_text()).arrival_rows()
    assert js_arrival(js, path.read_text()) == want


values = st.one_of(st.just(math.nan), st.floats(0, 1e6, allow_nan=False), st.integers(0, 10**6))


@st.composite
def rasters(draw: st.DrawFn) -> str:
    rows = draw(st.integers(1, 6))
    cols = draw(st.integers(1, 6))
    grid = draw(
        st.lists(st.lists(values, min_size=cols, max_size=cols), min_size=rows, max_size=rows)
    )
    raster = Raster(
        values=np.array(grid, dtype=np.float64),
        cellsize=draw(st.sampled_from([1.0, 30.0, 0.5])),
        nodata=draw(st.sampled_from([-9999.0, -1.0, -32768.0])),
    )
    text = format_esri_ascii(raster, per_line=draw(st.sampled_from([None, 1, 4])))
    return text.upper() if draw(st.booleans()) else text  # header keywords in either case


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(rasters())
def test_random_rasters_read_as_the_library_reads_them(js: Page, text: str) -> None:
    assert js_arrival(js, text) == parse_esri_ascii(text).arrival_rows()


def test_field_colours_are_the_pngs(js: Page) -> None:
    ends = [0, 1, 2, 3, 7, 50, 94, 95, 96, 97, 150, 1000, 9999]
    got = js.evaluate(
        """async (ends) => {
            const { fieldPalette, bandOf } = await import('/static/js/colors.js');
            return ends.map((end) => {
                const f = Math.floor;
                const times = [0, 1, f(end / 3), f(end / 2), end - 1, end, end + 5];
                return { palette: fieldPalette(end), bands: times.map((t) => bandOf(t, end)) };
            });
        }""",
        ends,
    )
    for end, answer in zip(ends, got, strict=True):
        times = np.array([0, 1, end // 3, end // 2, end - 1, end, end + 5])
        assert [tuple(c) for c in answer["palette"]] == field_palette(end), end
        assert answer["bands"] == band_of(times, end).tolist(), end


def test_planners_come_from_the_planners_group_when_listed(js: Page) -> None:
    names = js.evaluate(
        """async () => {
            const { plannerRows } = await import('/static/js/panels.js');
            const row = (name) => ({ group: 'caplan.planners', name, status: 'ok' });
            return [
                plannerRows({}).map((r) => r.name),
                plannerRows({ 'caplan.planners': [row('adaptive'), row('lookahead')] })
                    .map((r) => r.name),
                plannerRows({
                    'caplan.planners': [row('adaptive'), { ...row('cbs'), agents: true }],
                }).map((r) => r.name),
            ];
        }"""
    )
    assert names == [
        ["adaptive", "exact_time", "exact_length"],
        ["adaptive", "lookahead"],
        ["adaptive"],  # the playground edits one robot: fleet planners are not offered
    ]


def test_the_run_state_machine_refuses_what_a_state_does_not_take(js: Page) -> None:
    trace = js.evaluate(
        """async () => {
            const { RunState } = await import('/static/js/state.js');
            const seen = [];
            const m = new RunState((next, before, event) =>
                seen.push(`${before}-${event}->${next}`));
            const tried = ['pause', 'run', 'run', 'pause', 'finish', 'resume', 'finish', 'cancel',
                           'run', 'cancel', 'resume', 'run', 'fail', 'pause'];
            const accepted = tried.map((e) => m.send(e));
            return { accepted, seen, state: m.state };
        }"""
    )
    assert trace["accepted"] == [
        False,
        True,
        False,
        True,
        False,
        True,
        True,
        False,
        True,
        True,
        False,
        True,
        True,
        False,
    ]
    assert trace["seen"][0] == "idle-run->running"
    assert trace["state"] == "failed"

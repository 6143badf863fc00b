"""The playground in a real browser, each test a flow a person would follow, checked by what
the page shows (text, pixels, downloaded files) against what the service answers directly."""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from browser_support import REPO, example, share_fragment
from playwright.sync_api import Page, expect

from caplan.render.style import band_of, field_palette, hex_rgb, route_colour

Cell = tuple[int, int]
RGB = tuple[int, int, int]


def plan(server: str, scenario: dict[str, Any]) -> dict[str, Any]:
    r = httpx.post(f"{server}/v1/plan?format=json", json=scenario, timeout=60)
    assert r.status_code == 200, r.text
    answer: dict[str, Any] = r.json()
    return answer


def true_field(server: str, scenario: dict[str, Any]) -> tuple[np.ndarray, int]:
    r = httpx.post(f"{server}/v1/field", json=scenario, timeout=60)
    assert r.status_code == 200, r.text
    body = r.json()
    times = np.frombuffer(base64.b64decode(body["data"]), dtype="<i4")
    return times.reshape(body["height"], body["width"]).astype(np.int64), int(body["never"])


def load_example(page: Page, name: str) -> None:
    page.get_by_test_id("example-select").select_option(name)
    expect(page.get_by_test_id("status")).to_have_text("edited")


def run_to_end(page: Page, pace: str = "0") -> None:
    page.get_by_test_id("pace").select_option(pace)
    page.get_by_test_id("run").click()
    expect(page.get_by_test_id("status")).not_to_have_text(
        re.compile("^(edited|running|paused)$"), timeout=60_000
    )


def downloaded(page: Page, testid: str) -> Path:
    with page.expect_download() as info:
        page.get_by_test_id(testid).click()
    return Path(info.value.path())


def downloaded_json(page: Page, testid: str) -> Any:
    return json.loads(downloaded(page, testid).read_text())


def grid_width(page: Page) -> int:
    return int(page.get_by_test_id("grid-width").input_value())


def cell_point(page: Page, cell: Cell) -> tuple[float, float]:
    """Where on the page the centre of ``cell`` is."""
    canvas = page.get_by_test_id("grid-canvas")
    box = canvas.bounding_box()
    assert box is not None
    size = box["width"] / grid_width(page)
    return box["x"] + (cell[0] + 0.5) * size, box["y"] + (cell[1] + 0.5) * size


def pixel(page: Page, cell: Cell) -> RGB:
    """The canvas colour at the centre of ``cell``."""
    rgb = page.get_by_test_id("grid-canvas").evaluate(
        """(c, [x, y, n]) => {
            const size = c.width / n;
            const at = [(x + 0.5) * size, (y + 0.5) * size];
            const d = c.getContext('2d').getImageData(at[0], at[1], 1, 1).data;
            return [d[0], d[1], d[2]];
        }""",
        [cell[0], cell[1], grid_width(page)],
    )
    return (int(rgb[0]), int(rgb[1]), int(rgb[2]))


def colour_counts(page: Page, colours: list[str]) -> list[int]:
    """How many canvas pixels are exactly each colour."""
    counts = page.get_by_test_id("grid-canvas").evaluate(
        """(c, wanted) => {
            const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
            const keys = wanted.map(([r, g, b]) => (r << 16) | (g << 8) | b);
            const out = keys.map(() => 0);
            for (let i = 0; i < d.length; i += 4) {
                const k = keys.indexOf((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
                if (k >= 0) out[k] += 1;
            }
            return out;
        }""",
        [list(hex_rgb(c)) for c in colours],
    )
    return [int(n) for n in counts]


def set_time(page: Page, t: int) -> None:
    page.get_by_test_id("time-slider").fill(str(t))
    expect(page.get_by_test_id("time")).to_contain_text(f"t = {t} /")


# ---- the flows -----------------------------------------------------------------------------


def test_page_is_served_with_its_policy(server: str) -> None:
    page = httpx.get(f"{server}/")
    assert page.status_code == 200 and "text/html" in page.headers["content-type"]
    policy = page.headers["content-security-policy"]
    assert policy.startswith("default-src 'self'") and "unsafe-inline" not in policy
    assert "<script>" not in page.text and "style=" not in page.text  # nothing inline
    script = httpx.get(f"{server}/static/js/main.js")
    assert script.status_code == 200 and "javascript" in script.headers["content-type"]
    assert script.headers["content-security-policy"] == policy
    assert "access-control-allow-origin" not in script.headers  # CORS stays off
    assert "content-security-policy" not in httpx.get(f"{server}/healthz").headers
    assert httpx.get(f"{server}/static/nope.js").status_code == 404
    static = REPO / "api" / "static"
    size = sum(p.stat().st_size for p in static.rglob("*") if p.suffix in {".js", ".css"})
    assert size < 200_000, f"{size} bytes of JavaScript and CSS"


def test_example_runs_live_and_matches_the_service(page: Page, server: str) -> None:
    load_example(page, "paper-fig4-four-plus-two")
    page.get_by_test_id("pace").select_option("150")
    page.get_by_test_id("run").click()
    # Intervals arrive one by one: the page shows the first before the run is over.
    expect(page.get_by_test_id("ts")).to_contain_text("1 of 1:", timeout=30_000)
    expect(page.get_by_test_id("status")).to_have_text("reached", timeout=60_000)
    want = plan(server, example("paper-fig4-four-plus-two"))
    assert want["status"] == "reached"
    expect(page.get_by_test_id("arrival")).to_have_text(str(want["arrival_time"]))
    expect(page.get_by_test_id("replans")).to_have_text(str(want["stats"]["replans"]))
    n = len(want["intervals"])
    expect(page.get_by_test_id("ts")).to_contain_text(f"{n} of {n}:")
    got = downloaded_json(page, "download-json")
    assert got["trajectory"] == want["trajectory"]
    # Scrubbing back shows the interval that was executing then, with its Ts.
    first = want["intervals"][0]
    set_time(page, 0)
    expect(page.get_by_test_id("ts")).to_contain_text(f"1 of {n}: from t = 0, Ts = {first['step']}")


def test_a_painted_wall_is_avoided(page: Page, server: str) -> None:
    load_example(page, "quickstart")
    run_to_end(page)
    expect(page.get_by_test_id("status")).to_have_text("reached")
    before = downloaded_json(page, "download-json")["trajectory"]
    # A wall down column 5 from the top to row 7 cuts the first route (it climbs through it).
    wall = [(5, y) for y in range(8)]
    assert any(tuple(c) in wall for c in before)
    x0, y0 = cell_point(page, wall[0])
    x1, y1 = cell_point(page, wall[-1])
    page.mouse.move(x0, y0)
    page.mouse.down()
    page.mouse.move(x1, y1, steps=30)
    page.mouse.up()
    scenario = downloaded_json(page, "download-scenario")
    assert all(scenario["grid"]["walls"][y][x] == "@" for x, y in wall)
    run_to_end(page)
    expect(page.get_by_test_id("status")).to_have_text("reached")
    after = downloaded_json(page, "download-json")["trajectory"]
    assert not any(tuple(c) in wall for c in after)
    assert after == plan(server, scenario)["trajectory"]


def test_a_bad_rate_is_shown_at_that_obstacles_rate(page: Page) -> None:
    load_example(page, "paper-fig4-four-plus-two")
    rate = page.get_by_test_id("obstacle-2-rate")
    page.get_by_test_id("obstacle-2").locator("summary").click()
    rate.fill("-1")
    rate.press("Tab")
    page.get_by_test_id("run").click()
    expect(page.get_by_test_id("status")).to_have_text("failed", timeout=30_000)
    expect(page.get_by_test_id("error")).to_contain_text("obstacles[2].rate")
    note = page.locator('[data-testid=field-error][data-for="obstacles[2].rate"]')
    expect(note).to_be_visible()
    # Beside that very box: the note is the rate input's next sibling.
    beside = rate.evaluate("input => input.nextElementSibling.dataset.testid")
    assert beside == "field-error"
    expect(rate).to_have_attribute("aria-invalid", "true")


def test_scrubbing_shades_a_cell_when_t_passes_its_time(page: Page, server: str) -> None:
    name = "paper-fig1-two-obstacles"
    load_example(page, name)
    run_to_end(page)
    end = int(page.get_by_test_id("time-slider").get_attribute("max") or 0)
    field, never = true_field(server, example(name))
    result = plan(server, example(name))
    route = {tuple(c) for c in result["trajectory"]}
    # A cell reached mid-run, away from the route, the markers and the seeds (T > 0).
    candidates = [
        (int(x), int(y))
        for y, x in zip(*np.nonzero((field > 2) & (field < end) & (field != never)), strict=True)
        if (x, y) not in route
    ]
    assert candidates
    cell = candidates[len(candidates) // 2]
    at = int(field[cell[1], cell[0]])
    set_time(page, at - 1)
    assert pixel(page, cell) == (255, 255, 255)
    set_time(page, at)
    band = int(band_of(np.array([at]), end)[0])
    assert pixel(page, cell) == field_palette(end)[band]  # the PNG's colour for that time


def test_three_planners_compared(page: Page, server: str) -> None:
    name = "paper-fig4-four-plus-two"
    load_example(page, name)
    planners = ["adaptive", "exact_time", "exact_length"]
    for planner in planners:
        expect(page.get_by_test_id(f"compare-{planner}")).to_be_checked()
    page.get_by_test_id("compare").click()
    rows = page.get_by_test_id("compare-row")
    expect(rows).to_have_count(3, timeout=60_000)
    shown = [(rows.nth(i).locator("td").nth(0).text_content() or "").strip() for i in range(3)]
    assert sorted(shown) == sorted(planners)  # in the order the service lists them
    for planner in planners:
        want = plan(server, {**example(name), "planner": {"name": planner}})
        cells = rows.nth(shown.index(planner)).locator("td")
        expect(cells.nth(0)).to_contain_text(planner)
        expect(cells.nth(1)).to_have_text(want["status"])
        expect(cells.nth(2)).to_have_text(str(want["arrival_time"]))
        expect(cells.nth(3)).to_have_text(f"{want['path_length']:.2f}")
    counts = colour_counts(page, [route_colour(p) for p in planners])
    assert all(n > 50 for n in counts), dict(zip(planners, counts, strict=True))
    png = downloaded(page, "download-png").read_bytes()
    assert png.startswith(b"\x89PNG")


def test_pause_resume_and_cancel(page: Page) -> None:
    load_example(page, "paper-fig4-four-plus-two")
    page.get_by_test_id("pace").select_option("1500")
    page.get_by_test_id("run").click()
    expect(page.get_by_test_id("ts")).to_contain_text("1 of 1:", timeout=30_000)
    page.get_by_test_id("pause").click()
    expect(page.get_by_test_id("status")).to_have_text("paused")
    shown = page.get_by_test_id("ts").text_content()
    page.wait_for_timeout(2_000)  # paused: no interval is revealed
    expect(page.get_by_test_id("ts")).to_have_text(shown or "")
    page.get_by_test_id("pause").click()  # now "Resume"
    expect(page.get_by_test_id("status")).to_have_text("running")
    page.get_by_test_id("cancel").click()
    expect(page.get_by_test_id("status")).to_have_text("cancelled")
    expect(page.get_by_test_id("run")).to_be_enabled()
    expect(page.get_by_test_id("pause")).to_be_disabled()
    run_to_end(page)
    expect(page.get_by_test_id("status")).to_have_text("reached")


def test_a_200_by_200_field_plays_at_30_fps(page: Page, server: str) -> None:
    scenario = {
        "name": "Big open field",
        "grid": {"width": 200, "height": 200, "blocked": []},
        "start": [2, 2],
        "goal": [197, 197],
        "obstacles": [
            {"id": "a", "cells": [[100, 100]], "rate": 0.5},
            {"id": "b", "cells": [[40, 160]], "rate": 0.3},
        ],
    }
    page.goto(f"{server}/{share_fragment(scenario)}")  # same page: only the fragment changes
    expect(page.get_by_test_id("grid-width")).to_have_value("200")
    expect(page.get_by_test_id("time-slider")).not_to_have_attribute("max", "0", timeout=30_000)
    page.get_by_test_id("speed").select_option("30")  # 200 steps: about 7 s of playing
    page.get_by_test_id("play").click()
    expect(page.get_by_test_id("fps")).to_contain_text("fps", timeout=10_000)
    # The page's readout, once a second; the best second counts (a busy machine steals some).
    rates = []
    for _ in range(4):
        rates.append(int((page.get_by_test_id("fps").text_content() or "0").split()[0]))
        page.wait_for_timeout(1_050)
    frame_ms = float(page.get_by_test_id("grid-canvas").get_attribute("data-frame-ms") or 99)
    print(f"200x200: {rates} frames a second, {frame_ms:.2f} ms of drawing a frame")
    assert frame_ms < 1000 / 30, f"a frame takes {frame_ms:.1f} ms"
    assert max(rates) >= 30, f"{rates} frames a second"


def test_share_link_and_local_storage_keep_the_scenario(page: Page, server: str) -> None:
    load_example(page, "quickstart")
    rate = page.get_by_test_id("obstacle-0-rate")
    page.get_by_test_id("obstacle-0").locator("summary").click()
    rate.fill("0.4")
    rate.press("Tab")
    kept = downloaded_json(page, "download-scenario")
    assert kept["obstacles"][0]["rate"] == 0.4
    page.get_by_test_id("share").click()
    link = page.get_by_test_id("share-link")
    expect(link).to_have_value(re.compile("#z="))
    url = link.input_value()
    fresh = page.context.browser.new_context(accept_downloads=True)  # type: ignore[union-attr]
    other = fresh.new_page()
    other.goto(url)
    other.wait_for_selector("body[data-ready=true]")
    assert downloaded_json(other, "download-scenario") == kept
    fresh.close()
    page.goto(f"{server}/")  # no fragment: the last scenario comes back from local storage
    page.wait_for_selector("body[data-ready=true]")
    assert downloaded_json(page, "download-scenario") == kept


def test_maps_and_hazards_open_from_disk(page: Page, server: str) -> None:
    page.get_by_test_id("open-map").set_input_files(str(REPO / "data/movingai/maze-32-32-2.map"))
    expect(page.get_by_test_id("grid-width")).to_have_value("32")
    scenario = downloaded_json(page, "download-scenario")
    rows = (REPO / "data/movingai/maze-32-32-2.map").read_text().splitlines()[4:36]
    want = ["".join("." if c in ".GS" else "@" for c in r) for r in rows]
    assert scenario["grid"]["walls"] == want
    asc = REPO / "data/farsite/flatland_centerIgnit_3mph0deg7hr_atmRAWS_ArrivalTime.asc"
    page.get_by_test_id("open-asc").set_input_files(str(asc))
    expect(page.get_by_test_id("grid-width")).to_have_value("100")
    scenario = downloaded_json(page, "download-scenario")
    (hazard,) = scenario["hazards"]
    assert len(hazard["arrival"]) == 100 and len(hazard["arrival"][0]) == 100
    assert hazard["arrival"][0][0] is None  # NODATA
    run_to_end(page)
    expect(page.get_by_test_id("error")).to_be_hidden()
    assert downloaded_json(page, "download-json") == {
        **plan(server, scenario),
        "stats": downloaded_json(page, "download-json")["stats"],
    }


def test_results_download_in_each_format(page: Page, server: str) -> None:
    load_example(page, "quickstart")
    for testid, fmt in [("download-geojson", "geojson"), ("download-csv", "csv")]:
        got = downloaded(page, testid).read_text()
        r = httpx.post(f"{server}/v1/plan?format={fmt}", json=example("quickstart"), timeout=60)
        assert r.status_code == 200
        assert got == r.text, fmt
    assert json.loads(downloaded(page, "download-geojson").read_text())["type"] == "Feature"


def test_the_forecast_a_plan_was_made_on(page: Page, server: str) -> None:
    name = "paper-fig4-four-plus-two"
    load_example(page, name)
    run_to_end(page)
    set_time(page, 0)
    first = plan(server, example(name))["intervals"][0]
    known = {
        **example(name),
        "events": [e for e in example(name).get("events", []) if e["at"] <= 0],
    }
    r = httpx.post(f"{server}/v1/predict", json={"scenario": known, "at": first["horizon"]})
    forecast = r.json()["occupied"]
    field, _ = true_field(server, example(name))
    route = {tuple(c) for c in plan(server, example(name))["trajectory"]} | set(
        map(tuple, first["plan"])
    )
    ahead = [
        (x, y)
        for y, row in enumerate(forecast)
        for x, c in enumerate(row)
        if c == "@" and field[y, x] > 1 and (x, y) not in route
    ]
    clear = [
        (x, y)
        for y, row in enumerate(forecast)
        for x, c in enumerate(row)
        if c == "." and field[y, x] > first["horizon"] + 5 and (x, y) not in route
    ]
    assert ahead and clear
    assert pixel(page, ahead[0]) == (255, 255, 255)  # not occupied yet at t = 0
    page.get_by_test_id("show-prediction").check()
    expect(page.get_by_test_id("legend")).to_contain_text("predicted at the horizon")
    page.wait_for_timeout(500)
    tinted = pixel(page, ahead[0])
    assert tinted != (255, 255, 255) and tinted[2] < tinted[0]  # orange over white
    assert pixel(page, clear[len(clear) // 2]) == (255, 255, 255)


def click_cell(page: Page, cell: Cell, shift: bool = False) -> None:
    x, y = cell_point(page, cell)
    if shift:
        page.keyboard.down("Shift")
    page.mouse.click(x, y)
    if shift:
        page.keyboard.up("Shift")


def test_editing_obstacles_events_goal_and_size(page: Page, server: str) -> None:
    load_example(page, "quickstart")
    page.get_by_test_id("tool-obstacle").check()
    click_cell(page, (3, 3))
    click_cell(page, (4, 3), shift=True)  # a second seed cell of the new, selected obstacle
    rate = page.get_by_test_id("obstacle-1-rate")
    rate.fill("0.5")
    rate.press("Tab")
    page.get_by_test_id("event-at").fill("5")
    page.get_by_test_id("tool-surprise").check()
    click_cell(page, (15, 5))
    page.get_by_test_id("event-at").fill("8")
    page.get_by_test_id("tool-move-goal").check()
    click_cell(page, (18, 8))
    page.get_by_test_id("tool-wall").check()
    gx, gy = cell_point(page, (18, 1))  # the goal: dragged, not painted over
    tx, ty = cell_point(page, (17, 3))
    page.mouse.move(gx, gy)
    page.mouse.down()
    page.mouse.move(tx, ty, steps=10)
    page.mouse.up()
    scenario = downloaded_json(page, "download-scenario")
    added = scenario["obstacles"][1]
    assert added["cells"] == [[3, 3], [4, 3]] and added["rate"] == 0.5
    surprise, move = scenario["events"]
    assert surprise["at"] == 5 and surprise["type"] == "add_obstacle"
    assert surprise["obstacle"]["cells"] == [[15, 5]]
    assert move == {"at": 8, "type": "move_goal", "goal": [18, 8]}
    assert scenario["goal"] == [17, 3]
    want = plan(server, scenario)
    run_to_end(page)
    expect(page.get_by_test_id("status")).to_have_text(want["status"])
    expect(page.get_by_test_id("arrival")).to_have_text(str(want["arrival_time"] or "none"))
    page.locator("#grid-box > summary").click()  # open the Grid section
    page.get_by_test_id("grid-width").fill("30")
    page.get_by_test_id("grid-height").fill("12")
    page.get_by_test_id("resize").click()
    resized = downloaded_json(page, "download-scenario")
    walls = resized["grid"].get("walls")
    width = len(walls[0]) if walls else resized["grid"]["width"]
    assert width == 30 and resized["obstacles"] == scenario["obstacles"]


def test_a_bad_map_file_is_a_clear_error(page: Page, tmp_path: Path) -> None:
    bad = tmp_path / "bad.map"
    bad.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n")
    page.get_by_test_id("open-map").set_input_files(str(bad))
    expect(page.get_by_test_id("error")).to_contain_text("row 1, column 1")
    expect(page.get_by_test_id("error")).to_contain_text("INVALID_FILE")

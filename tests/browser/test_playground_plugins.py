"""A third-party plugin installed for real: the playground shows it with a form generated from
its parameter schema, with no change to the page; broken plugins are listed but not choosable."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from browser_support import open_page, serve
from fixtures.plugins.support import BROKEN, WIND, caplan_env, plugin_site
from playwright.sync_api import Browser, Page, expect


@pytest.fixture(scope="module")
def wind_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    # The same site test_plugin_wind builds: the wind package beside broken ones.
    site = plugin_site(tmp_path_factory, "broken-and-wind", WIND, *BROKEN)
    log = tmp_path_factory.mktemp("serve-wind") / "serve.log"
    with serve(log, env=caplan_env(site)) as url:
        yield url


@pytest.fixture
def wind_page(browser: Browser, wind_server: str, request: pytest.FixtureRequest) -> Iterator[Page]:
    yield from open_page(browser, f"{wind_server}/", request.node.name)


def test_an_installed_plugin_brings_its_form(wind_page: Page, wind_server: str) -> None:
    page = wind_page
    page.get_by_test_id("example-select").select_option("quickstart")
    policy = page.get_by_test_id("step-policy-select")
    expect(policy.locator("option[value=cautious]")).to_be_enabled()
    policy.select_option("cautious")
    fraction = page.locator('[data-field="planner.step_policy.fraction"]')
    expect(fraction).to_be_visible()  # the form came from the plugin's own schema
    fraction.fill("0.5")
    fraction.press("Tab")
    page.get_by_test_id("obstacle-0").locator("summary").click()
    neighbourhood = page.locator('select[data-field="obstacles[0].neighborhood"]')
    neighbourhood.select_option("wind")
    for param in ("direction", "strength"):
        expect(page.locator(f'[data-field="obstacles[0].neighborhood.{param}"]')).to_be_visible()
    page.locator('[data-field="obstacles[0].neighborhood.strength"]').fill("2")
    page.locator('[data-field="obstacles[0].neighborhood.strength"]').press("Tab")
    with page.expect_download() as info:
        page.get_by_test_id("download-scenario").click()
    scenario = json.loads(Path(info.value.path()).read_text())
    assert scenario["planner"]["step_policy"] == {"name": "cautious", "fraction": 0.5}
    assert scenario["obstacles"][0]["neighborhood"]["name"] == "wind"
    assert scenario["obstacles"][0]["neighborhood"]["strength"] == 2
    page.get_by_test_id("pace").select_option("0")
    page.get_by_test_id("run").click()
    want = httpx.post(f"{wind_server}/v1/plan?format=json", json=scenario, timeout=60).json()
    expect(page.get_by_test_id("status")).to_have_text(want["status"], timeout=60_000)
    expect(page.get_by_test_id("arrival")).to_have_text(str(want["arrival_time"] or "none"))


def test_broken_plugins_are_listed_but_not_choosable(wind_page: Page, wind_server: str) -> None:
    rows = httpx.get(f"{wind_server}/v1/plugins").json()
    broken = [r for r in rows if r["status"] == "broken" and r["group"] == "caplan.step_policies"]
    assert broken, "the fixture site has a broken step policy"
    option = wind_page.get_by_test_id("step-policy-select").locator(
        f'option[value="{broken[0]["name"]}"]'
    )
    expect(option).to_be_disabled()

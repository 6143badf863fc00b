"""A real ``caplan serve`` and Debian's Chromium, driven by Playwright, for the playground tests.

Chromium comes from the distribution (``apt-get install chromium``; ``.ci/run`` installs it):
these machines cannot download Playwright's own browser build. Without it the tests fail and
say how to install it; they never skip.
"""

from __future__ import annotations

import base64
import json
import os
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from playwright.sync_api import Browser, Page
from served import free_port, serve

__all__ = [
    "ARTIFACTS",
    "CHROMIUM",
    "CHROMIUM_FLAGS",
    "REPO",
    "example",
    "free_port",
    "missing_chromium",
    "open_page",
    "serve",
    "share_fragment",
]

REPO = Path(__file__).resolve().parents[2]
ARTIFACTS = REPO / "tests" / "browser" / "artifacts"  # gitignored: screenshots of each run
CHROMIUM = os.environ.get("CHROMIUM_PATH", "/usr/bin/chromium")
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def missing_chromium() -> str | None:
    """Why the browser tests cannot run, or None."""
    if Path(CHROMIUM).is_file() and os.access(CHROMIUM, os.X_OK):
        return None
    return (
        f"no Chromium at {CHROMIUM}: the playground tests need the distribution's browser "
        "(apt-get update && apt-get install -y chromium; .ci/run does this), "
        "or set CHROMIUM_PATH to a Chromium binary"
    )


def example(name: str) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((REPO / "api" / "scenarios" / f"{name}.json").read_text())
    return data


def share_fragment(scenario: dict[str, Any]) -> str:
    """The URL fragment the page's share link makes: zlib deflate, base64url, no padding."""
    packed = zlib.compress(json.dumps(scenario).encode())
    return "#z=" + base64.urlsafe_b64encode(packed).decode().rstrip("=")


def open_page(browser: Browser, url: str, name: str) -> Iterator[Page]:
    """A page in its own context, failing its test on any script error or CSP violation."""
    context = browser.new_context(viewport={"width": 1400, "height": 950}, accept_downloads=True)
    page = context.new_page()
    problems: list[str] = []
    page.on("pageerror", lambda exc: problems.append(f"script error: {exc}"))
    page.on(
        "console",
        lambda msg: (
            problems.append(f"console {msg.type}: {msg.text}")
            if msg.type == "error" and "Failed to load resource" not in msg.text
            else None
        ),
    )
    page.goto(url)
    page.wait_for_selector("body[data-ready=true]", timeout=30_000)
    yield page
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / f"{name}.png"))
    context.close()
    assert not problems, "\n".join(problems)

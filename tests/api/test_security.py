"""Security properties of the service: what a request can and cannot make it do.

- no file paths and no code from requests: MovingAI/ROS/raster files are the command line's,
  and a plugin is chosen by name among what is installed, never imported by a path it names;
- plugins only from what is installed and allowed (CAPLAN_PLUGINS_ALLOW / _DENY): a denied
  plugin's module is never even imported;
- CORS off unless an operator names origins;
- request body and JSON depth limits, also for a chunked body with no Content-Length;
- the container: a non-root user, a read-only root filesystem with the numba cache on a
  tmpfs (what scripts/container-smoke.sh runs), dependencies pinned and used by the build.
"""

from __future__ import annotations

import json
import re
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from datafiles import MOVINGAI

from benchmarks.load import Server

REPO = Path(__file__).resolve().parents[2]
QUICKSTART: dict[str, Any] = json.loads((REPO / "examples" / "quickstart.json").read_text())
ORIGIN = "http://fleet.example"

TRUSTY_MODULE = """\
import os
import pathlib

import numpy as np

from caplan.plugin import HeuristicPlugin

# Leaves a mark when imported, so a test can tell that a denied plugin never ran.
_marker = os.environ.get("CAPLAN_TEST_IMPORT_MARKER")
if _marker:
    pathlib.Path(_marker).write_text("imported")


class Half(HeuristicPlugin):
    name = "half"
    description = "Half the Chebyshev distance (a test fixture)."

    def estimate(self, dx, dy):
        return 0.5 * np.maximum(dx, dy)
"""


def write_trusty_plugin(site: Path) -> None:
    dist = site / "caplan_trusty-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: caplan-trusty\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[caplan.heuristics]\nhalf = caplan_trusty:Half\n")
    (site / "caplan_trusty.py").write_text(TRUSTY_MODULE)


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("site")
    write_trusty_plugin(path)
    return path


@pytest.fixture(scope="module")
def locked(site: Path) -> Iterator[tuple[Server, Path]]:
    """Defaults (CORS off), the fixture plugin installed but denied."""
    marker = site.parent / "locked-imported"
    env = {
        "PYTHONPATH": str(site),
        "CAPLAN_PLUGINS_DENY": "caplan-trusty",
        "CAPLAN_TEST_IMPORT_MARKER": str(marker),
        "CAPLAN_MAX_BODY_BYTES": "100000",
    }
    with Server(workers=1, env=env) as running:
        yield running, marker


@pytest.fixture(scope="module")
def opened(site: Path) -> Iterator[tuple[Server, Path]]:
    """CORS for one origin, the fixture plugin allowed."""
    marker = site.parent / "opened-imported"
    env = {
        "PYTHONPATH": str(site),
        "CAPLAN_PLUGINS_ALLOW": "caplan-trusty",
        "CAPLAN_TEST_IMPORT_MARKER": str(marker),
        "CAPLAN_CORS_ORIGINS": ORIGIN,
    }
    with Server(workers=1, env=env) as running:
        yield running, marker


def plan(url: str, scenario: dict[str, Any]) -> httpx.Response:
    return httpx.post(f"{url}/v1/plan", json=scenario, timeout=60)


def with_(**changes: Any) -> dict[str, Any]:
    scenario: dict[str, Any] = json.loads(json.dumps(QUICKSTART))
    scenario.update(changes)
    return scenario


# -- no files, no code -------------------------------------------------------------------------

MAP = str(MOVINGAI)
FILE_FIELDS = [
    ("grid-movingai", with_(grid={"movingai": f"{MAP}/arena.map"}), "grid.movingai"),
    ("grid-ros-yaml", with_(grid={"map": "/etc/ros/map.yaml"}), "grid.map"),
    ("grid-path", with_(grid={"path": "/etc/passwd"}), "grid.path"),
    (
        "hazard-file",
        with_(hazards=[{"file": "/tmp/fire.asc", "per_step": 1}]),
        "hazards[0].arrival",
    ),
    (
        "hazard-arrival-path",
        with_(hazards=[{"arrival": "/tmp/fire.tif", "per_step": 1}]),
        "hazards[0].arrival",
    ),
]


@pytest.mark.parametrize(
    ("scenario", "field"), [(s, f) for _, s, f in FILE_FIELDS], ids=[i for i, _, _ in FILE_FIELDS]
)
def test_no_file_is_read_for_a_request(
    locked: tuple[Server, Path], scenario: dict[str, Any], field: str
) -> None:
    server, _ = locked
    response = plan(server.url, scenario)
    assert response.status_code == 422
    error = response.json()["error"]
    assert error["code"] == "INVALID_SCENARIO"
    assert error["field"] == field


@pytest.mark.parametrize(
    "name",
    [
        "os:system",
        "caplan.plugins.heuristics:Zero",
        "../../zero",
        "__import__('os')",
        "subprocess.run",
    ],
)
def test_plugin_names_are_looked_up_never_imported(locked: tuple[Server, Path], name: str) -> None:
    server, _ = locked
    response = plan(server.url, with_(planner={"heuristic": name}))
    assert response.status_code == 422
    error = response.json()["error"]
    assert (error["code"], error["field"]) == ("UNKNOWN_PLUGIN", "planner.heuristic.name")


# -- plugins only from what is installed and allowed --------------------------------------------


def rows(url: str) -> dict[str, dict[str, Any]]:
    return {
        f"{r['group']}:{r['name']}": r for r in httpx.get(f"{url}/v1/plugins", timeout=30).json()
    }


def test_denied_plugin_is_listed_never_imported_never_used(locked: tuple[Server, Path]) -> None:
    server, marker = locked
    row = rows(server.url)["caplan.heuristics:half"]
    assert row["status"] == "disabled"
    assert "CAPLAN_PLUGINS_DENY" in row["error"]
    assert not marker.exists()  # its module never ran
    response = plan(server.url, with_(planner={"heuristic": "half"}))
    assert response.status_code == 422
    assert response.json()["error"]["code"] == "UNKNOWN_PLUGIN"


def test_allowed_plugin_is_used(opened: tuple[Server, Path]) -> None:
    server, marker = opened
    assert rows(server.url)["caplan.heuristics:half"]["status"] == "ok"
    assert marker.read_text() == "imported"
    response = plan(server.url, with_(planner={"heuristic": "half"}))
    assert response.status_code == 200
    assert response.json()["status"] == "reached"


# -- CORS ----------------------------------------------------------------------------------------

PREFLIGHT = {
    "Origin": ORIGIN,
    "Access-Control-Request-Method": "POST",
    "Access-Control-Request-Headers": "content-type",
}


def test_cors_is_off_by_default(locked: tuple[Server, Path]) -> None:
    server, _ = locked
    preflight = httpx.options(f"{server.url}/v1/plan", headers=PREFLIGHT)
    assert "access-control-allow-origin" not in preflight.headers
    simple = httpx.get(f"{server.url}/healthz", headers={"Origin": ORIGIN})
    assert simple.status_code == 200
    assert "access-control-allow-origin" not in simple.headers


def test_cors_only_for_the_named_origins(opened: tuple[Server, Path]) -> None:
    server, _ = opened
    preflight = httpx.options(f"{server.url}/v1/plan", headers=PREFLIGHT)
    assert preflight.headers.get("access-control-allow-origin") == ORIGIN
    other = httpx.options(
        f"{server.url}/v1/plan", headers={**PREFLIGHT, "Origin": "http://elsewhere.example"}
    )
    assert other.headers.get("access-control-allow-origin") != "http://elsewhere.example"
    assert "*" not in other.headers.get("access-control-allow-origin", "")


# -- body limits -----------------------------------------------------------------------------


def chunks(total: int, size: int = 16384) -> Iterator[bytes]:
    yield b'{"name": "'
    for _ in range(total // size):
        yield b"x" * size
    yield b'"}'


def test_chunked_body_over_the_limit(locked: tuple[Server, Path]) -> None:
    server, _ = locked  # CAPLAN_MAX_BODY_BYTES=100000 there
    response = httpx.post(
        f"{server.url}/v1/plan",
        content=chunks(400_000),
        headers={"content-type": "application/json"},
        timeout=60,
    )
    assert response.status_code == 413
    assert response.json()["error"]["code"] == "TOO_LARGE"


def test_declared_length_over_the_limit_is_refused_before_reading(
    locked: tuple[Server, Path],
) -> None:
    server, _ = locked
    response = httpx.post(
        f"{server.url}/v1/predict",
        content=b"{" * 200_000,
        headers={"content-type": "application/json"},
        timeout=60,
    )
    assert response.status_code == 413
    assert "CAPLAN_MAX_BODY_BYTES" in response.json()["error"]["message"]


def test_depth_limit(locked: tuple[Server, Path]) -> None:
    server, _ = locked
    body = b'{"scenario": ' + b"[" * 64 + b"]" * 64 + b', "at": 1}'
    response = httpx.post(
        f"{server.url}/v1/predict",
        content=body,
        headers={"content-type": "application/json"},
        timeout=60,
    )
    assert response.status_code == 413
    assert "CAPLAN_MAX_JSON_DEPTH" in response.json()["error"]["message"]


# -- the container ---------------------------------------------------------------------------


def test_serve_listens_on_loopback_by_default() -> None:
    import importlib

    # caplan serve takes its --host default from the settings (CAPLAN_HOST).
    settings = importlib.import_module("caplan.api.settings").Settings
    assert settings.model_fields["host"].default == "127.0.0.1"


def test_container_runs_unprivileged_with_a_read_only_root() -> None:
    dockerfile = (REPO / "Dockerfile").read_text()
    users = re.findall(r"^USER\s+(\S+)", dockerfile, flags=re.MULTILINE)
    assert users and users[-1].split(":")[0] not in {"root", "0"}
    cache = re.search(r"NUMBA_CACHE_DIR=(\S+)", dockerfile)
    assert cache is not None
    smoke = (REPO / "scripts" / "container-smoke.sh").read_text()
    assert "--read-only" in smoke
    tmpfs = re.search(r"--tmpfs\s+(\S+?)(:|\s)", smoke)
    assert tmpfs is not None and cache.group(1).startswith(tmpfs.group(1))
    assert "id -u" in smoke  # the smoke run checks the uid inside the container


def test_dependencies_are_pinned_and_used_by_the_build() -> None:
    dockerfile = (REPO / "Dockerfile").read_text()
    copied = re.search(r"COPY\s+(requirements/\S+)\s", dockerfile)
    assert copied is not None
    lock = REPO / copied.group(1)
    assert re.search(r"pip install[^\n]*-r\s", dockerfile)
    pins: dict[str, str] = {}
    for line in lock.read_text().splitlines():
        line = line.split("#")[0].strip()
        if line:
            name, sep, version = line.partition("==")
            assert sep and version, f"not pinned: {line!r}"
            pins[name.lower().replace("_", "-")] = version
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    for requirement in project["dependencies"]:
        name = re.split(r"[<>=!~\[; ]", requirement, maxsplit=1)[0].lower().replace("_", "-")
        assert name in pins, f"{name} (a runtime dependency) is not pinned in {lock.name}"

"""Faults a running service must survive: a broken plugin installed under it, clients that hang
up mid-request, a worker process killed, and the largest request it accepts (memory).

Each test drives a real ``caplan serve`` subprocess on a loopback port. Timings and memory are
printed (``pytest -s``); what is asserted is behaviour: the service keeps answering correctly.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from benchmarks.load import MemorySampler, Server, _children, rss_tree

QUICKSTART = (Path(__file__).resolve().parents[2] / "examples" / "quickstart.json").read_bytes()
JSON = {"content-type": "application/json"}


def plan_ok(url: str) -> None:
    response = httpx.post(f"{url}/v1/plan", content=QUICKSTART, headers=JSON, timeout=60)
    assert response.status_code == 200, response.text[:300]
    assert response.json()["status"] == "reached"


def log_problems(log: Path) -> list[str]:
    """Lines of the server log that show an unhandled error."""
    markers = ("Traceback", "ERROR", "Exception", "never retrieved")
    return [line for line in log.read_text().splitlines() if any(m in line for m in markers)]


# -- a broken plugin installed while the server runs -------------------------------------------

BROKEN_PYPROJECT = """\
[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = "caplan-faulty"
version = "0.1.0"

[project.entry-points."caplan.neighborhoods"]
faulty = "caplan_faulty:Faulty"
"""


def pip_install_broken(target: Path, workdir: Path) -> None:
    """``pip install --target`` a distribution whose plugin module fails at import."""
    src = workdir / "caplan-faulty"
    (src / "caplan_faulty").mkdir(parents=True)
    (src / "pyproject.toml").write_text(BROKEN_PYPROJECT)
    (src / "caplan_faulty" / "__init__.py").write_text(
        'raise RuntimeError("caplan-faulty is broken on purpose")\n'
    )
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-index",
            "--no-build-isolation",
            "--target",
            str(target),
            str(src),
        ],
        check=True,
        capture_output=True,
        timeout=300,
    )


def plugin_rows(url: str) -> dict[str, dict[str, Any]]:
    rows = httpx.get(f"{url}/v1/plugins", timeout=30).json()
    return {f"{r['group']}:{r['name']}": r for r in rows}


def test_broken_plugin_installed_while_serving(tmp_path: Path) -> None:
    site = tmp_path / "site"
    site.mkdir()
    env = {"PYTHONPATH": str(site)}
    with Server(workers=1, env=env) as running:
        before = plugin_rows(running.url)
        pip_install_broken(site, tmp_path)
        # The running worker found its plugins at start: it keeps serving, listing what it had.
        plan_ok(running.url)
        assert plugin_rows(running.url).keys() == before.keys()
        assert httpx.get(f"{running.url}/healthz").status_code == 200
    # A new process (a restarted worker, a new replica) discovers it - and lists it as broken.
    with Server(workers=1, env=env) as fresh:
        row = plugin_rows(fresh.url)["caplan.neighborhoods:faulty"]
        assert row["status"] == "broken"
        assert "caplan-faulty is broken on purpose" in row["error"]
        assert httpx.get(f"{fresh.url}/healthz").json()["plugins"]["broken"] == 1
        plan_ok(fresh.url)
        scenario = json.loads(QUICKSTART)
        scenario["obstacles"][0]["neighborhood"] = "faulty"
        chosen = httpx.post(f"{fresh.url}/v1/plan", json=scenario, timeout=60)
        assert chosen.status_code == 422
        assert chosen.json()["error"]["code"] == "PLUGIN_BROKEN"
        assert chosen.json()["error"]["field"] == "obstacles[0].neighborhood.name"


# -- clients that go away ----------------------------------------------------------------------


def many_intervals() -> bytes:
    """An adaptive plan that replans every step across a 300 x 300 grid: ~300 stream lines."""
    scenario = {
        "grid": {"width": 300, "height": 300},
        "start": [0, 0],
        "goal": [299, 299],
        "obstacles": [{"cells": [[150, 140]], "rate": 0.3}],
        "planner": {"name": "adaptive", "step_policy": {"name": "fixed", "steps": 1}},
    }
    return json.dumps(scenario).encode()


def send_and_hang_up(url: str, path: str, body: bytes, read_bytes: int = 0) -> bytes:
    """POST ``body`` on a raw socket, read up to ``read_bytes`` of the answer, then close."""
    host, port = url.removeprefix("http://").split(":")
    with socket.create_connection((host, int(port)), timeout=30) as sock:
        head = (
            f"POST {path} HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n"
            f"Content-Length: {len(body)}\r\n\r\n"
        ).encode()
        sock.sendall(head + body)
        got = b""
        while len(got) < read_bytes:
            chunk = sock.recv(65536)
            if not chunk:
                break
            got += chunk
        # An RST rather than a polite FIN: the harshest way for a client to vanish.
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
    return got


@pytest.fixture(scope="module")
def lone_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    """One planning thread, so a plan that went on after its client left would be seen."""
    log = tmp_path_factory.mktemp("logs") / "serve.log"
    env = {"CAPLAN_PLAN_CONCURRENCY": "1", "CAPLAN_PLAN_TIMEOUT_S": "20"}
    with Server(workers=1, env=env, log_path=log) as running:
        yield running


def test_client_gone_mid_plan(lone_server: Server) -> None:
    for _ in range(3):
        send_and_hang_up(lone_server.url, "/v1/plan", many_intervals())
    plan_ok(lone_server.url)
    assert httpx.get(f"{lone_server.url}/healthz").status_code == 200
    assert lone_server.log_path is not None
    assert log_problems(lone_server.log_path) == []


def test_client_gone_mid_stream(lone_server: Server) -> None:
    first = send_and_hang_up(lone_server.url, "/v1/plan/stream", many_intervals(), 2000)
    assert b'"type":"interval"' in first  # it was streaming when the client left
    began = time.monotonic()
    plan_ok(lone_server.url)  # waits for the lone planning thread, if the plan went on
    waited = time.monotonic() - began
    # The whole stream, read to the end, for comparison.
    began = time.monotonic()
    with httpx.stream(
        "POST",
        f"{lone_server.url}/v1/plan/stream",
        content=many_intervals(),
        headers=JSON,
        timeout=60,
    ) as response:
        lines = [json.loads(line) for line in response.iter_lines() if line]
    whole = time.monotonic() - began
    print(
        f"\nstream: {len(lines)} lines in {whole:.2f} s read whole; after a hang-up the next "
        f"plan was answered in {waited:.2f} s"
    )
    assert lines[-1]["type"] == "result" and len(lines) > 100
    assert lone_server.log_path is not None
    assert log_problems(lone_server.log_path) == []


# -- a worker killed ---------------------------------------------------------------------------


def worker_pids(server: Server) -> list[int]:
    """uvicorn's worker processes (spawned children), not multiprocessing's resource tracker."""
    found = []
    for pid in _children(server.pid):
        try:
            if "spawn_main" in Path(f"/proc/{pid}/cmdline").read_text():
                found.append(pid)
        except OSError:
            continue
    return sorted(found)


def test_killed_worker_is_replaced_and_others_serve(tmp_path: Path) -> None:
    with Server(workers=2, log_path=tmp_path / "serve.log") as running:
        pids = {httpx.get(f"{running.url}/healthz").json()["pid"] for _ in range(40)}
        workers = worker_pids(running)
        assert len(workers) == 2 and pids <= set(workers)
        victim = workers[0]
        os.kill(victim, signal.SIGKILL)
        killed_at = time.monotonic()
        # Straight after the kill: every new request is answered by the survivor (or the new one).
        for _ in range(10):
            plan_ok(running.url)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            now = worker_pids(running)
            if len(now) == 2 and victim not in now:
                break
            time.sleep(0.2)
        replaced_after = time.monotonic() - killed_at
        now = worker_pids(running)
        assert len(now) == 2 and victim not in now, now
        # /healthz reflects it: the dead pid never answers again; the new worker does, fresh.
        seen: dict[int, float] = {}
        until = time.monotonic() + 30
        while time.monotonic() < until and set(now) - set(seen):
            with httpx.Client() as fresh:  # a new connection each time, to reach any worker
                body = fresh.get(f"{running.url}/healthz").json()
            seen[body["pid"]] = body["uptime_s"]
        print(
            f"\nkilled worker {victim}; uvicorn started {set(now) - set(workers)} within "
            f"{replaced_after:.2f} s; healthz answered by {seen}"
        )
        assert victim not in seen
        newcomer = (set(now) - set(workers)).pop()
        if newcomer in seen:
            assert seen[newcomer] < time.monotonic() - killed_at + 1
        plan_ok(running.url)
        assert running.log_path is not None
        assert f"Child process [{victim}] died" in running.log_path.read_text()


# -- memory of the largest request ---------------------------------------------------------------


def test_memory_of_the_largest_request() -> None:
    """A plan on a grid of exactly CAPLAN_MAX_CELLS cells; peak RSS of the server measured."""
    cells = 4_000_000
    scenario = {
        "grid": {"width": 2000, "height": 2000},
        "start": [0, 0],
        "goal": [1999, 1999],
        "obstacles": [{"cells": [[1000, 1000]], "rate": 0.25}],
        "planner": {"name": "exact_time"},
    }
    with Server(
        workers=1, env={"CAPLAN_MAX_CELLS": str(cells), "CAPLAN_PLAN_TIMEOUT_S": "60"}
    ) as running:
        idle = rss_tree(running.pid)
        with MemorySampler(running.pid, every_s=0.05) as sampler:
            response = httpx.post(f"{running.url}/v1/plan", json=scenario, timeout=120)
        assert response.status_code == 200, response.text[:300]
        peak = sampler.peak
        print(
            f"\nmax-cells plan ({cells} cells, exact_time): server RSS idle "
            f"{idle / 2**20:.0f} MB, peak {peak / 2**20:.0f} MB "
            f"(+{(peak - idle) / 2**20:.0f} MB, {(peak - idle) / cells:.0f} B/cell)"
        )
        # Bounded: well under the 2 GiB the Kubernetes manifest gives a pod.
        assert peak - idle < 1.5 * 2**30
        plan_ok(running.url)

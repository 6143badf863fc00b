"""A real ``caplan serve`` on a free loopback port, spoken to over HTTP."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx
import pytest
from service_helpers import example

import caplan


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def serve(workers: int, log: Path, **env: str) -> Iterator[str]:
    port = free_port()
    cmd = [sys.executable, "-m", "caplan", "serve", "--port", str(port), "--workers", str(workers)]
    with log.open("wb") as out:
        proc = subprocess.Popen(
            cmd,
            env={**os.environ, **env},
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # its own group: the stop below reaches its workers only
        )
    url = f"http://127.0.0.1:{port}"
    try:
        until = time.monotonic() + 120  # a first start may compile the kernels
        while True:
            assert proc.poll() is None, f"caplan serve exited: {log.read_text()}"
            try:
                if httpx.get(f"{url}/healthz", timeout=2).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            assert time.monotonic() < until, f"no /healthz: {log.read_text()}"
            time.sleep(0.1)
        yield url
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    log = tmp_path_factory.mktemp("serve") / "serve.log"
    with serve(1, log, CAPLAN_MAX_BODY_BYTES="200000") as url:
        yield url


def test_healthz(server: str) -> None:
    r = httpx.get(f"{server}/healthz")
    assert r.status_code == 200
    assert r.json()["status"] == "ok"


def test_plan_over_http_equals_library(server: str) -> None:
    scenario = example("paper-fig1-two-obstacles")
    r = httpx.post(f"{server}/v1/plan", json=scenario, timeout=60)
    assert r.status_code == 200
    got, want = r.json(), caplan.plan(scenario).model_dump(mode="json")
    got["stats"].pop("planning_ms")
    want["stats"].pop("planning_ms")
    assert got == want


def test_stream_over_http(server: str) -> None:
    scenario = example("paper-fig1-two-obstacles")
    want = caplan.plan(scenario)
    with httpx.stream("POST", f"{server}/v1/plan/stream", json=scenario, timeout=60) as r:
        assert r.status_code == 200
        lines = [json.loads(line) for line in r.iter_lines() if line]
    assert [line["type"] for line in lines] == ["interval"] * len(want.intervals) + ["result"]
    assert lines[0]["interval"] == want.intervals[0].model_dump(mode="json")
    assert lines[-1]["result"]["trajectory"] == [list(c) for c in want.trajectory]


def test_errors_over_http(server: str) -> None:
    bad = httpx.post(f"{server}/v1/plan", content=b"{nope", timeout=10)
    assert bad.status_code == 422
    assert bad.json()["error"]["code"] == "MALFORMED_JSON"
    big = httpx.post(f"{server}/v1/plan", content=b" " * 300_000, timeout=10)
    assert big.status_code == 413  # CAPLAN_MAX_BODY_BYTES reached the server
    assert big.json()["error"]["code"] == "TOO_LARGE"
    missing = httpx.get(f"{server}/v2/plan")
    assert missing.status_code == 404
    assert missing.json()["error"]["code"] == "NOT_FOUND"
    assert httpx.get(f"{server}/healthz").status_code == 200  # still up


def test_two_workers_through_the_app_factory(tmp_path: Path) -> None:
    with serve(2, tmp_path / "serve2.log") as url:
        for _ in range(4):
            r = httpx.post(f"{url}/v1/plan", json=example("quickstart"), timeout=60)
            assert r.status_code == 200 and r.json()["status"] == "reached"


def test_a_bad_setting_is_one_clear_line() -> None:
    env = {**os.environ, "CAPLAN_WORKERS": "many"}
    done = subprocess.run(
        [sys.executable, "-m", "caplan", "serve"], env=env, capture_output=True, text=True
    )
    assert done.returncode == 2
    assert "CAPLAN_WORKERS" in done.stderr and "Traceback" not in done.stderr

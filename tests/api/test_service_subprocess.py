"""A real ``caplan serve`` on a free loopback port, spoken to over HTTP."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from served import serve
from service_helpers import example

import caplan


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    log = tmp_path_factory.mktemp("serve") / "serve.log"
    with serve(log, env={**os.environ, "CAPLAN_MAX_BODY_BYTES": "200000"}) as url:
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
    with serve(tmp_path / "serve2.log", workers=2) as url:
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


def _get_healthz(sock: socket.socket) -> bytes:
    """One whole response (head and a Content-Length body), or what came before the close."""
    sock.sendall(b"GET /healthz HTTP/1.1\r\nHost: caplan\r\n\r\n")
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = sock.recv(65536)
        if not chunk:
            return data
        data += chunk
    head, body = data.split(b"\r\n\r\n", 1)
    length = next(
        int(line.split(b":", 1)[1])
        for line in head.lower().split(b"\r\n")
        if line.startswith(b"content-length:")
    )
    while len(body) < length:
        chunk = sock.recv(65536)
        if not chunk:
            break
        body += chunk
    return head + b"\r\n\r\n" + body


def test_an_idle_connection_outlives_the_client_pool_expiry(server: str) -> None:
    """httpx drops pooled connections after 5 s idle; at uvicorn's default keep-alive (also 5 s)
    the server closed them at the same moment and a request sent on one was lost (#16)."""
    host, port = server.removeprefix("http://").split(":")
    with socket.create_connection((host, int(port)), timeout=10) as sock:
        assert _get_healthz(sock).startswith(b"HTTP/1.1 200")
        time.sleep(6.0)  # past both 5 s defaults
        assert _get_healthz(sock).startswith(b"HTTP/1.1 200")

"""Deadlines: a plan that would run long answers TIMEOUT on time, frees its thread, blocks nobody.

The pathological request is a 2000 x 2000 serpentine maze (4 million cells, the default cell
limit) whose path winds 400 000 steps, planned with ``adaptive`` (which replans along it: far
more than the deadline), and one of 990 000 steps with ``exact_length`` (one search, about 4 s
on our machine; if a faster machine finishes it in time the test says so instead of passing
silently). Longer adaptive paths answer later (README, Robustness). The server
runs with a 2 s deadline and two planning threads, so the deadline lands while the run is
still busy (searching, or turning a path of 10^5-10^6 cells into the result, both checked every
few milliseconds). Timings are printed
(``pytest -s``) and only the issue's bound is asserted: TIMEOUT within the deadline + 0.5 s,
counted as the service counts its deadline, from the moment the body has been sent.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from benchmarks.load import Server

# 2 s, not 1: the small plan and /healthz share two cores and the GIL with a 4 MB plan, and in
# CI the 1 s deadline once left the small plan (467 ms, /healthz 389 ms) ending 26 ms after the
# slow one's TIMEOUT. Both slow scenarios take over 8 s, so they still time out.
DEADLINE_S = 2.0
BOUND_S = DEADLINE_S + 0.5  # the bound, measured from the first byte sent
QUICKSTART = (Path(__file__).resolve().parents[2] / "examples" / "quickstart.json").read_bytes()


def serpentine(n: int) -> list[str]:
    """Open even rows joined by one gap per odd row, alternating ends: one long corridor."""
    rows = []
    for y in range(n):
        if y % 2 == 0:
            rows.append("." * n)
        else:
            gap = n - 1 if (y // 2) % 2 == 0 else 0
            rows.append("@" * gap + "." + "@" * (n - gap - 1))
    return rows


def pathological(planner: str, rows: int, n: int = 2000) -> bytes:
    scenario = {
        "grid": {"walls": serpentine(n)},
        "start": [0, 0],
        "goal": [0, rows],  # rows / 2 corridors down: about rows * 1000 steps
        "obstacles": [{"cells": [[n // 2, n - 2]], "rate": 0.01, "through_walls": False}],
        "planner": {"name": planner},
        "limits": {"max_time": 1_000_000},
    }
    return json.dumps(scenario).encode()


@pytest.fixture(scope="module")
def server() -> Iterator[Server]:
    env = {"CAPLAN_PLAN_TIMEOUT_S": str(DEADLINE_S), "CAPLAN_PLAN_CONCURRENCY": "2"}
    with Server(workers=1, env=env) as running:
        yield running


@pytest.fixture(
    scope="module",
    params=[("adaptive", 400), ("exact_length", 990)],
    ids=["adaptive-400k-steps", "exact_length-990k-steps"],
)
def slow_body(request: pytest.FixtureRequest) -> bytes:
    planner, rows = request.param
    return pathological(planner, rows)


def marked(body: bytes, sent: list[float]) -> Iterator[bytes]:
    """The body as one chunk; appends the time once httpx has handed all of it to the socket."""
    yield body
    sent.append(time.monotonic())


def headers_for(body: bytes) -> dict[str, str]:
    return {"content-type": "application/json", "content-length": str(len(body))}


class Timed(threading.Thread):
    """One request in a thread; keeps the response and its times.

    ``seconds`` runs from the last byte of the body sent to the answer, which is how the
    service counts its deadline (from the arrival of the body); ``total`` from the start.
    """

    def __init__(self, method: str, url: str, body: bytes = b"") -> None:
        super().__init__(daemon=True)
        self.method, self.url, self.body = method, url, body
        self.response: httpx.Response | None = None
        self.seconds = self.total = self.ended = float("nan")

    def run(self) -> None:
        began = time.monotonic()
        sent: list[float] = []
        content = marked(self.body, sent) if self.body else None
        self.response = httpx.request(
            self.method, self.url, content=content, timeout=60, headers=headers_for(self.body)
        )
        self.ended = time.monotonic()
        self.total = self.ended - began
        self.seconds = self.ended - (sent[0] if sent else began)

    def result(self) -> httpx.Response:
        self.join(60)
        assert self.response is not None, f"{self.method} {self.url} never answered"
        return self.response


def assert_timeout(response: httpx.Response) -> None:
    assert response.status_code != 200, (
        "the pathological scenario finished within the deadline: make it harder"
    )
    assert response.status_code == 503, response.text[:300]
    error = response.json()["error"]
    assert error["code"] == "TIMEOUT"
    assert "deadline" in error["message"]


def test_slow_plan_times_out_while_others_are_served(server: Server, slow_body: bytes) -> None:
    slow = Timed("POST", f"{server.url}/v1/plan", slow_body)
    slow.start()
    time.sleep(0.5)  # the slow one is uploading or planning now
    health = Timed("GET", f"{server.url}/healthz")
    small = Timed("POST", f"{server.url}/v1/plan", QUICKSTART)
    health.start()
    small.start()

    assert health.result().status_code == 200
    small_response = small.result()
    assert small_response.status_code == 200
    assert small_response.json()["status"] == "reached"
    assert_timeout(slow.result())
    print(
        f"\nslow: TIMEOUT {slow.seconds:.2f} s after its body ({slow.total:.2f} s in all; "
        f"deadline {DEADLINE_S} s); "
        f"meanwhile healthz {health.seconds * 1000:.0f} ms, small plan "
        f"{small.seconds * 1000:.0f} ms"
    )
    # Served while the slow one was still running, not queued behind it.
    assert health.ended < slow.ended and small.ended < slow.ended
    assert slow.seconds <= BOUND_S, f"TIMEOUT came {slow.seconds:.2f} s after the request"


def test_threads_are_freed_after_timeouts(server: Server, slow_body: bytes) -> None:
    # As many slow requests as planning threads: if a timed-out plan kept its thread, the small
    # request after them would queue behind it and time out too.
    slow = [Timed("POST", f"{server.url}/v1/plan", slow_body) for _ in range(2)]
    for request in slow:
        request.start()
    for request in slow:
        assert_timeout(request.result())
    began = time.monotonic()
    after = httpx.post(f"{server.url}/v1/plan", content=QUICKSTART, timeout=60)
    seconds = time.monotonic() - began
    print(
        f"\ntwo slow: TIMEOUT {', '.join(f'{r.seconds:.2f}' for r in slow)} s after their "
        f"bodies ({', '.join(f'{r.total:.2f}' for r in slow)} s in all); "
        f"then a small plan in {seconds * 1000:.0f} ms"
    )
    assert after.status_code == 200
    assert after.json()["status"] == "reached"
    assert all(r.seconds <= BOUND_S for r in slow), [r.seconds for r in slow]


def test_stream_times_out_with_an_error_line(server: Server, slow_body: bytes) -> None:
    sent: list[float] = []
    arrivals: list[tuple[float, str]] = []
    with httpx.stream(
        "POST",
        f"{server.url}/v1/plan/stream",
        content=marked(slow_body, sent),
        timeout=60,
        headers=headers_for(slow_body),
    ) as response:
        began = sent[0]
        if response.status_code == 503:  # the deadline passed before the first line
            response.read()
            assert_timeout(response)
            return
        assert response.status_code == 200
        for line in response.iter_lines():
            if line:
                arrivals.append((time.monotonic() - began, line))
    lines: list[dict[str, Any]] = [json.loads(text) for _, text in arrivals]
    print(
        "\nstream, after its body: "
        + ", ".join(
            f"{body['type']} ({len(text) / 1e6:.1f} MB) at {at:.2f} s"
            for (at, text), body in zip(arrivals, lines, strict=True)
        )
    )
    assert lines[-1]["type"] == "error"
    assert lines[-1]["error"]["code"] == "TIMEOUT"
    assert arrivals[-1][0] <= BOUND_S

"""Load test of ``caplan serve``: N concurrent clients for D seconds on the paper's scenarios.

Everything stays on the loopback interface and stops by itself (a duration and a request cap):

    python -m benchmarks.load                      # full run: 32 clients, 60 s, --workers 2
    python -m benchmarks.load --ci                 # 10 s, exits 1 if any request failed
    python -m benchmarks.load --url http://127.0.0.1:8000   # against a server already running
    python -m benchmarks.load --tool wrk           # the same load from wrk (C, a Lua script)

It prints one JSON report: plans/s, latency p50/p95/p99 (ms), errors, the server's peak memory
(RSS of the server process and its workers from /proc, sampled every 100 ms) and the CPU the load
generator itself used - on a 2-core machine the clients compete with the server for the cores -
and the server's CPU time per plan (from /proc), which does not depend on what else runs.

``--tool wrk`` drives the server with wrk (a Debian package) instead of httpx: an event loop in
C that uses a small share of the cores it measures, where the Python clients take about as much
CPU as the server. wrk counts errors by kind (connect, read, write, timeout, non-2xx status).

``Server`` (a ``caplan serve`` subprocess on a free loopback port) is also used by the service's
hardening tests and by ``benchmarks.fuzz``.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import resource
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import httpx

from benchmarks.harness import emit_report

__all__ = [
    "CLIENT_KEEPALIVE_S",
    "LoadReport",
    "MemorySampler",
    "Server",
    "cpu_tree",
    "free_port",
    "main",
    "paper_scenarios",
    "rss_tree",
    "run_load",
    "run_wrk",
]

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _children(pid: int) -> list[int]:
    found: list[int] = []
    for task in Path(f"/proc/{pid}/task").glob("*/children"):
        with contextlib.suppress(OSError):
            found += [int(c) for c in task.read_text().split()]
    return found


def _rss(pid: int) -> int:
    with contextlib.suppress(OSError, ValueError, IndexError):
        pages = int(Path(f"/proc/{pid}/statm").read_text().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE")
    return 0


def _cpu_s(pid: int) -> float:
    with contextlib.suppress(OSError, ValueError, IndexError):
        stat = Path(f"/proc/{pid}/stat").read_text()
        fields = stat[stat.rindex(")") + 2 :].split()  # after "pid (comm) "
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    return 0.0


def _tree(pid: int) -> Iterator[int]:
    """``pid`` and every live descendant of it (Linux /proc)."""
    todo = [pid]
    while todo:
        current = todo.pop()
        yield current
        todo += _children(current)


def cpu_tree(pid: int) -> float:
    """CPU seconds (user + system) used so far by process ``pid`` and its live descendants."""
    return sum((_cpu_s(p) for p in _tree(pid)), 0.0)


def rss_tree(pid: int) -> int:
    """Resident memory (bytes) of process ``pid`` and all its descendants (Linux /proc)."""
    return sum(_rss(p) for p in _tree(pid))


class MemorySampler:
    """Samples ``rss_tree(pid)`` in a thread and keeps the peak."""

    def __init__(self, pid: int, every_s: float = 0.1) -> None:
        self.pid = pid
        self.every_s = every_s
        self.peak = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            self.peak = max(self.peak, rss_tree(self.pid))
            self._stop.wait(self.every_s)

    def __enter__(self) -> MemorySampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


@dataclass
class Server:
    """``caplan serve`` in a subprocess on a free loopback port; use as a context manager."""

    workers: int = 1
    env: Mapping[str, str] = field(default_factory=dict)
    port: int = 0
    ready_timeout_s: float = 120.0  # first start may compile the numba kernels
    extra_args: tuple[str, ...] = ()
    log_path: Path | None = None
    process: subprocess.Popen[bytes] | None = None
    _log: IO[bytes] | None = None

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    @property
    def pid(self) -> int:
        assert self.process is not None
        return self.process.pid

    def start(self) -> Server:
        self.port = self.port or free_port()
        env = {**os.environ, **self.env}
        cmd = [
            sys.executable,
            "-m",
            "caplan",
            "serve",
            "--host",
            "127.0.0.1",
            "--port",
            str(self.port),
            "--workers",
            str(self.workers),
            *self.extra_args,
        ]
        log: Any = subprocess.DEVNULL
        if self.log_path is not None:
            log = self._log = open(self.log_path, "wb")  # noqa: SIM115 - closed by stop()
        # Own process group, so stop() reaches the uvicorn supervisor and its workers only.
        self.process = subprocess.Popen(
            cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
        self.wait_ready()
        return self

    def wait_ready(self) -> None:
        assert self.process is not None
        deadline = time.monotonic() + self.ready_timeout_s
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"caplan serve exited with {self.process.returncode}")
            with contextlib.suppress(httpx.HTTPError):
                if httpx.get(f"{self.url}/healthz", timeout=2.0).status_code == 200:
                    return
            time.sleep(0.2)
        self.stop()
        raise RuntimeError(f"caplan serve did not answer /healthz within {self.ready_timeout_s} s")

    def stop(self) -> None:
        try:
            self._stop()
        finally:
            if self._log is not None:
                self._log.close()
                self._log = None

    def _stop(self) -> None:
        if self.process is None or self.process.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.process.pid, signal.SIGTERM)
        try:
            self.process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait(timeout=15)

    def __enter__(self) -> Server:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def paper_scenarios(pattern: str = "paper-*.json") -> dict[str, bytes]:
    """The example scenarios, name -> JSON body ready to send."""
    found = {p.stem: p.read_bytes() for p in sorted(EXAMPLES.glob(pattern))}
    if not found:
        raise FileNotFoundError(f"no scenario matches {EXAMPLES / pattern}")
    return {name: json.dumps(json.loads(raw)).encode() for name, raw in found.items()}


@dataclass
class LoadReport:
    url: str
    clients: int
    duration_s: float
    requests: int
    plans_per_s: float
    errors: int
    error_samples: list[str]
    latency_ms: dict[str, float]
    per_scenario_p50_ms: dict[str, float]
    server_peak_rss_mb: float | None
    server_cpu_ms_per_plan: float | None
    client_cpu_percent: float
    workers: int | None
    retried: int = 0  # requests sent again after the connection closed before any answer


def _percentile(sorted_values: list[float], q: float) -> float:
    if not sorted_values:
        return float("nan")
    index = min(len(sorted_values) - 1, max(0, round(q / 100 * (len(sorted_values) - 1))))
    return sorted_values[index]


CLIENT_KEEPALIVE_S = 2.0
"""httpx's pool expiry, below uvicorn's ``timeout_keep_alive`` (5 s): the client never reuses a
connection the server may be closing at that moment (``benchmarks.keepalive`` shows the race)."""

_CLOSED_UNANSWERED = (httpx.ReadError, httpx.RemoteProtocolError)


async def _post_plan(http: httpx.AsyncClient, body: bytes, retried: list[int]) -> httpx.Response:
    """POST /v1/plan; sent once more (and counted) if the connection closed before any answer.

    Planning has no side effects, so sending the same body again is safe; a second failure
    is an error like any other.
    """
    headers = {"content-type": "application/json"}
    try:
        return await http.post("/v1/plan", content=body, headers=headers)
    except _CLOSED_UNANSWERED:
        retried[0] += 1
        return await http.post("/v1/plan", content=body, headers=headers)


async def _client(
    http: httpx.AsyncClient,
    bodies: list[tuple[str, bytes]],
    offset: int,
    stop_at: float,
    budget: list[int],
    latencies: dict[str, list[float]],
    errors: list[str],
    retried: list[int],
) -> None:
    i = offset
    while time.monotonic() < stop_at and budget[0] > 0:
        budget[0] -= 1
        name, body = bodies[i % len(bodies)]
        i += 1
        began = time.perf_counter()
        try:
            response = await _post_plan(http, body, retried)
            elapsed = (time.perf_counter() - began) * 1000
            if response.status_code != 200:
                errors.append(f"{name}: HTTP {response.status_code} {response.text[:200]}")
                continue
            status = response.json().get("status")
            if status != "reached":
                errors.append(f"{name}: result status {status!r}")
                continue
        except httpx.HTTPError as exc:
            at = time.perf_counter() - began
            errors.append(f"{name}: {type(exc).__name__} after {at:.2f} s: {exc!r}")
            continue
        latencies[name].append(elapsed)


async def _load(
    url: str, bodies: dict[str, bytes], clients: int, duration_s: float, max_requests: int
) -> tuple[dict[str, list[float]], list[str], float, int]:
    limits = httpx.Limits(
        max_connections=clients,
        max_keepalive_connections=clients,
        keepalive_expiry=CLIENT_KEEPALIVE_S,
    )
    timeout = httpx.Timeout(60.0)
    latencies: dict[str, list[float]] = {name: [] for name in bodies}
    errors: list[str] = []
    items = list(bodies.items())
    budget = [max_requests]
    retried = [0]
    async with httpx.AsyncClient(base_url=url, limits=limits, timeout=timeout) as http:
        # One untimed request per scenario, so connection set-up is not in the figures.
        for _, body in items:
            await http.post("/v1/plan", content=body, headers={"content-type": "application/json"})
        began = time.monotonic()
        stop_at = began + duration_s
        await asyncio.gather(
            *(
                _client(http, items, k, stop_at, budget, latencies, errors, retried)
                for k in range(clients)
            )
        )
        elapsed = time.monotonic() - began
    return latencies, errors, elapsed, retried[0]


def run_load(
    url: str,
    *,
    clients: int = 32,
    duration_s: float = 60.0,
    max_requests: int = 1_000_000,
    scenarios: str = "paper-*.json",
    server_pid: int | None = None,
    workers: int | None = None,
) -> LoadReport:
    """Drive ``url`` with ``clients`` concurrent clients; stop after ``duration_s`` or the cap."""
    bodies = paper_scenarios(scenarios)
    cpu_before = os.times()
    sampler = MemorySampler(server_pid) if server_pid else None
    server_cpu_before = cpu_tree(server_pid) if server_pid else 0.0
    with sampler or contextlib.nullcontext():
        latencies, errors, elapsed, retried = asyncio.run(
            _load(url, bodies, clients, duration_s, max_requests)
        )
    server_cpu = cpu_tree(server_pid) - server_cpu_before if server_pid else None
    cpu_after = os.times()
    cpu_s = (cpu_after.user - cpu_before.user) + (cpu_after.system - cpu_before.system)
    every = sorted(v for values in latencies.values() for v in values)
    done = len(every) + len(errors)
    return LoadReport(
        url=url,
        clients=clients,
        duration_s=round(elapsed, 2),
        requests=done,
        plans_per_s=round(len(every) / elapsed, 1),
        errors=len(errors),
        error_samples=errors[:5],
        latency_ms={
            "p50": round(_percentile(every, 50), 1),
            "p95": round(_percentile(every, 95), 1),
            "p99": round(_percentile(every, 99), 1),
            "mean": round(statistics.fmean(every), 1) if every else float("nan"),
        },
        per_scenario_p50_ms={
            name: round(_percentile(sorted(v), 50), 1) for name, v in latencies.items()
        },
        server_peak_rss_mb=round(sampler.peak / 2**20, 1) if sampler else None,
        # Includes the untimed warm-up requests; a figure that does not depend on other load.
        server_cpu_ms_per_plan=(
            round(1000 * server_cpu / max(1, len(every)), 2) if server_cpu is not None else None
        ),
        client_cpu_percent=round(100 * cpu_s / elapsed, 1),
        workers=workers,
        retried=retried,
    )


def _lua_string(text: str) -> str:
    """``text`` as a Lua long string: a level of ``=`` that does not occur inside it."""
    level = 0
    while f"]{'=' * level}]" in text:
        level += 1
    eq = "=" * level
    return f"[{eq}[{text}]{eq}]"


_WRK_DONE = r"""
local threads = {}
function setup(thread) table.insert(threads, thread) end
function init(args) n = 0 end
request = function()
  n = n + 1
  return wrk.format("POST", "/v1/plan", headers, bodies[(n % #bodies) + 1])
end
function done(summary, latency, requests)
  local e = summary.errors
  io.write(string.format(
    '\n{"requests":%d,"duration_us":%d,"connect":%d,"read":%d,"write":%d,"timeout":%d,' ..
    '"status":%d,"p50_ms":%.2f,"p95_ms":%.2f,"p99_ms":%.2f,"mean_ms":%.2f}\n',
    summary.requests, summary.duration, e.connect, e.read, e.write, e.timeout, e.status,
    latency:percentile(50) / 1000, latency:percentile(95) / 1000,
    latency:percentile(99) / 1000, latency.mean / 1000))
end
"""


_WRK_ERRORS = ("connect", "read", "write", "timeout", "status")


def wrk_script(bodies: Mapping[str, bytes]) -> str:
    """A wrk Lua script that POSTs the bodies in turn and prints a JSON summary at the end."""
    items = ",\n".join(_lua_string(b.decode()) for b in bodies.values())
    head = 'headers = {["Content-Type"] = "application/json"}\n'
    return f"{head}bodies = {{\n{items}\n}}\n{_WRK_DONE}"


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_wrk(
    url: str,
    *,
    clients: int = 32,
    duration_s: float = 60.0,
    scenarios: str = "paper-*.json",
    server_pid: int | None = None,
    threads: int = 1,
) -> dict[str, Any]:
    """The load of ``run_load`` from wrk; the report adds errors by kind and wrk's own CPU."""
    wrk = shutil.which("wrk")
    if wrk is None:
        raise RuntimeError("wrk is not installed (Debian: apt-get install -y wrk)")
    bodies = paper_scenarios(scenarios)
    script = Path(os.environ.get("TMPDIR", "/tmp")) / f"caplan-wrk-{os.getpid()}.lua"
    script.write_text(wrk_script(bodies))
    try:
        server_cpu_before = cpu_tree(server_pid) if server_pid else 0.0
        client_before = _children_cpu_s()
        sampler = MemorySampler(server_pid) if server_pid else None
        command = [wrk, "-t", str(threads), "-c", str(clients), "-d", f"{duration_s:g}s"]
        command += ["--timeout", "60s", "-s", str(script), url]
        with sampler or contextlib.nullcontext():
            out = subprocess.run(
                command, capture_output=True, text=True, timeout=duration_s + 60, check=True
            ).stdout
        server_cpu = cpu_tree(server_pid) - server_cpu_before if server_pid else None
        client_cpu = _children_cpu_s() - client_before
    finally:
        script.unlink(missing_ok=True)
    ours = [line for line in out.splitlines() if line.startswith('{"requests"')]
    if not ours:
        raise RuntimeError(f"wrk printed no summary: {out[-500:]!r}")
    summary = json.loads(ours[-1])
    elapsed = summary["duration_us"] / 1e6
    errors = sum(summary[k] for k in _WRK_ERRORS)
    done = summary["requests"]
    return {
        "tool": "wrk",
        "url": url,
        "clients": clients,
        "duration_s": round(elapsed, 2),
        "requests": done,
        "plans_per_s": round((done - summary["status"]) / elapsed, 1),
        "errors": errors,
        "errors_by_kind": {k: summary[k] for k in _WRK_ERRORS},
        "latency_ms": {k: summary[f"{k}_ms"] for k in ("p50", "p95", "p99", "mean")},
        "server_peak_rss_mb": round(sampler.peak / 2**20, 1) if sampler else None,
        "server_cpu_ms_per_plan": (
            round(1000 * server_cpu / max(1, done), 2) if server_cpu is not None else None
        ),
        "client_cpu_percent": round(100 * client_cpu / elapsed, 1),
    }


@contextlib.contextmanager
def _target(args: argparse.Namespace) -> Iterator[tuple[str, int | None]]:
    if args.url:
        yield args.url.rstrip("/"), None
        return
    env = {"CAPLAN_PLAN_TIMEOUT_S": str(args.timeout)}
    with Server(workers=args.workers, env=env, log_path=args.server_log) as server:
        yield server.url, server.pid


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.load", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--clients", type=int, default=32)
    parser.add_argument("--duration", type=float, default=60.0, help="seconds of load")
    parser.add_argument("--workers", type=int, default=2, help="caplan serve --workers")
    parser.add_argument("--max-requests", type=int, default=200_000, help="hard cap on requests")
    parser.add_argument("--scenarios", default="paper-*.json", help="glob under examples/")
    parser.add_argument("--timeout", type=float, default=10.0, help="CAPLAN_PLAN_TIMEOUT_S")
    parser.add_argument("--url", help="use a running server instead of starting one (loopback)")
    parser.add_argument("--json", type=Path, help="also write the report here")
    parser.add_argument("--server-log", type=Path, help="write the server's output here")
    parser.add_argument(
        "--tool", choices=("httpx", "wrk"), default="httpx", help="the load generator"
    )
    parser.add_argument(
        "--ci",
        action="store_true",
        help="short run (10 s, 8 clients); exit 1 when any request failed",
    )
    args = parser.parse_args(argv)
    if args.ci:
        args.duration, args.clients = min(args.duration, 10.0), min(args.clients, 8)
    if args.url and not args.url.startswith(
        ("http://127.0.0.1", "http://localhost", "http://[::1]")
    ):
        parser.error("--url must be a loopback address")
    if args.tool == "wrk":
        with _target(args) as (url, pid):
            summary = run_wrk(
                url,
                clients=args.clients,
                duration_s=args.duration,
                scenarios=args.scenarios,
                server_pid=pid,
            )
        summary["workers"] = None if args.url else args.workers
        text = json.dumps(summary, indent=2)
        print(text)
        if args.json:
            args.json.write_text(text + "\n")
        return 1 if summary["errors"] else 0
    with _target(args) as (url, pid):
        report = run_load(
            url,
            clients=args.clients,
            duration_s=args.duration,
            max_requests=args.max_requests,
            scenarios=args.scenarios,
            server_pid=pid,
            workers=None if args.url else args.workers,
        )
    emit_report(report, args.json)
    return 1 if report.errors else 0


if __name__ == "__main__":
    sys.exit(main())

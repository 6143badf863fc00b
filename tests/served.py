"""A real ``caplan serve`` on a free loopback port, for the tests that speak HTTP to it."""

from __future__ import annotations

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

__all__ = ["free_port", "serve"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def serve(log: Path, *, workers: int = 1, env: dict[str, str] | None = None) -> Iterator[str]:
    """``caplan serve`` until the block ends; yields its base URL. ``env`` is the whole
    environment of the server (default: ours)."""
    port = free_port()
    cmd = [sys.executable, "-m", "caplan", "serve", "--port", str(port), "--workers", str(workers)]
    with log.open("wb") as out:
        proc = subprocess.Popen(
            cmd,
            env=env if env is not None else dict(os.environ),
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

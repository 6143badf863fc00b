"""Fuzzing against the contract: schemathesis over the served /openapi.json, bounded for CI.

Every operation gets its documented examples and generated requests, valid and invalid by the
schema; every answer must be a status the document declares, never a 5xx other than the
documented 503 TIMEOUT, with the declared content type and a body matching the declared schema.
``python -m benchmarks.fuzz`` runs the same driver for much longer.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from benchmarks.fuzz import FUZZ_ENV, fuzz
from benchmarks.load import Server

EXAMPLES = 40  # per operation and generation mode: a few hundred cases in all
BUDGET_S = 240.0  # wall-clock cap; well under a minute on a quiet machine, 150 s at load 10


@pytest.fixture(scope="module")
def server() -> Iterator[Server]:
    with Server(workers=1, env=FUZZ_ENV) as running:
        yield running


def test_every_operation_keeps_its_contract(server: Server) -> None:
    report = fuzz(server.url, examples=EXAMPLES, seed=7, budget_s=BUDGET_S)
    print(
        f"\nfuzz: {report.cases} cases over {len(report.operations)} operations in "
        f"{report.seconds} s, statuses {report.status_counts} ({report.timeouts} TIMEOUT), "
        f"{len(report.failures)} failures; seconds {report.seconds_by_operation}"
    )
    assert {
        "POST /v1/plan",
        "POST /v1/plan/stream",
        "POST /v1/predict",
        "GET /v1/plugins",
        "GET /healthz",
    } <= set(report.operations)
    assert report.failures == []
    assert report.cases >= 300
    # The only 5xx allowed is the documented 503 TIMEOUT (checked in fuzz as such).
    fives = sum(n for status, n in report.status_counts.items() if status.startswith("5"))
    assert fives == report.timeouts

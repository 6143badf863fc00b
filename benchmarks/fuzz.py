"""Fuzz ``caplan serve`` against its own contract with schemathesis.

Every operation of the served ``/openapi.json`` gets its documented examples, generated valid
requests (positive) and ones that break the schema (negative); every response is checked: no
5xx, a status the document declares, the declared content type, a body that matches the
declared schema. The one 5xx the contract has, 503 TIMEOUT (a plan past its deadline), is
counted apart in ``timeouts`` and still checked against its declared schema.

    python -m benchmarks.fuzz                      # long run: 2000 examples per operation and mode
    python -m benchmarks.fuzz --examples 40        # the size tests/api/test_fuzz.py runs
    python -m benchmarks.fuzz --url http://127.0.0.1:8000

The run is bounded (examples per operation, and a wall-clock budget); the server is a real
``caplan serve`` subprocess on a free loopback port unless ``--url`` names one.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from benchmarks.harness import emit_report

__all__ = ["FUZZ_ENV", "FuzzReport", "fuzz", "main"]

# Server settings for fuzzing: small limits so that generated "valid" scenarios stay cheap.
FUZZ_ENV = {
    "CAPLAN_PLAN_TIMEOUT_S": "2",
    "CAPLAN_MAX_CELLS": "250000",
    "CAPLAN_MAX_BODY_BYTES": "1048576",
}


@dataclass
class FuzzReport:
    url: str
    operations: list[str]
    cases: int = 0
    failures: list[dict[str, Any]] = field(default_factory=list)
    status_counts: dict[str, int] = field(default_factory=dict)
    timeouts: int = 0  # 503 TIMEOUT answers (documented, not failures), counted apart
    seconds_by_operation: dict[str, float] = field(default_factory=dict)
    skipped: list[str] = field(default_factory=list)  # operation and mode with nothing to generate
    seconds: float = 0.0


def _checks() -> list[Callable[..., Any]]:
    from schemathesis.checks import not_a_server_error
    from schemathesis.specs.openapi.checks import (
        content_type_conformance,
        response_schema_conformance,
        status_code_conformance,
    )

    return [
        not_a_server_error,  # first: dropped for documented TIMEOUT answers
        status_code_conformance,
        content_type_conformance,
        response_schema_conformance,
    ]


def _is_deadline_answer(response: Any) -> bool:
    """A 503 TIMEOUT: the contract's answer to a plan that runs past its deadline."""
    if response.status_code != 503:
        return False
    try:
        return bool(response.json()["error"]["code"] == "TIMEOUT")
    except (ValueError, KeyError, TypeError):
        return False


def _fuzz_operation(
    operation: Any,
    mode: str,
    url: str,
    report: FuzzReport,
    *,
    examples: int,
    seed: int,
    stop_at: float,
    session: Any,
) -> None:
    """``examples`` cases of one operation in one generation mode, recorded in ``report``."""
    import requests
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as hypothesis_seed
    from hypothesis.errors import Unsatisfiable
    from schemathesis import GenerationMode

    checks = _checks()
    if mode == "examples":  # the document's own request examples (the paper's scenarios)
        from hypothesis import strategies as st

        found = operation.get_strategies_from_examples()
        if not found:
            report.skipped.append(f"{operation.label} ({mode})")
            return
        strategy = st.one_of(found)
    else:
        strategy = operation.as_strategy(generation_mode=GenerationMode(mode))

    @hypothesis_seed(seed)
    @settings(
        max_examples=examples,
        deadline=None,
        database=None,
        phases=[Phase.explicit, Phase.generate],  # no shrinking: failures are recorded
        suppress_health_check=list(HealthCheck),
    )
    @given(case=strategy)
    def one(case: Any) -> None:
        if time.monotonic() > stop_at:
            return
        report.cases += 1
        where = {"operation": operation.label, "mode": mode}
        try:
            response = case.call(base_url=url, session=session, timeout=60)
        except requests.RequestException as exc:
            report.failures.append({**where, "error": repr(exc)})
            return
        key = str(response.status_code)
        report.status_counts[key] = report.status_counts.get(key, 0) + 1
        use = checks
        if _is_deadline_answer(response):  # documented 503; the other checks still apply
            report.timeouts += 1
            use = checks[1:]
        try:
            case.validate_response(response, checks=use)
        except (Exception, BaseExceptionGroup) as exc:  # a check failed: keep it and go on
            report.failures.append(
                {**where, "status": response.status_code, "error": str(exc)[:2000]}
            )

    try:
        one()
    except Unsatisfiable:  # nothing to break, e.g. negative cases of GET /healthz
        report.skipped.append(f"{operation.label} ({mode})")


def fuzz(
    url: str,
    *,
    examples: int = 100,
    seed: int = 0,
    budget_s: float = 600.0,
    modes: tuple[str, ...] = ("examples", "positive", "negative"),
) -> FuzzReport:
    """Run ``examples`` generated cases per operation and mode against ``url``; collect failures.

    A failing case is recorded and the run goes on, so the report counts every case tried.
    """
    import requests
    import schemathesis
    from schemathesis.core.result import Ok

    schema = schemathesis.openapi.from_url(f"{url}/openapi.json")
    report = FuzzReport(url=url, operations=[])
    operations = []
    for result in schema.get_all_operations():
        if isinstance(result, Ok):
            operations.append(result.ok())
            report.operations.append(result.ok().label)
        else:  # the document itself is wrong: that is a failure too
            report.failures.append({"operation": None, "error": str(result.err())[:2000]})
    session = requests.Session()
    began = time.monotonic()
    for operation in operations:
        for mode in modes:
            started = time.monotonic()
            _fuzz_operation(
                operation,
                mode,
                url,
                report,
                examples=examples,
                seed=seed,
                stop_at=began + budget_s,
                session=session,
            )
            spent = report.seconds_by_operation.get(operation.label, 0.0)
            report.seconds_by_operation[operation.label] = round(
                spent + time.monotonic() - started, 1
            )
    report.seconds = round(time.monotonic() - began, 1)
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.fuzz", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--examples", type=int, default=2000, help="per operation and mode")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--budget", type=float, default=1800.0, help="wall-clock cap, seconds")
    parser.add_argument("--url", help="a running server (loopback) instead of starting one")
    parser.add_argument("--json", help="also write the report to this file")
    args = parser.parse_args(argv)

    if args.url:
        report = fuzz(
            args.url.rstrip("/"), examples=args.examples, seed=args.seed, budget_s=args.budget
        )
    else:
        from benchmarks.load import Server

        with Server(workers=1, env=FUZZ_ENV) as server:
            report = fuzz(server.url, examples=args.examples, seed=args.seed, budget_s=args.budget)
    emit_report(report, args.json)
    return 1 if report.failures else 0


if __name__ == "__main__":
    sys.exit(main())

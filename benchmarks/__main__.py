"""``python -m benchmarks [--smoke] [--quick] [--only SECTION,...]`` (sections: SECTIONS below).

Runs caplan and its peers in this process, prints the markdown table and writes
``benchmarks/results/<section>.json``, ``latest.json``, ``latest.md`` and ``growth.png``
(``--smoke``: tiny cases, one run each, written under ``results/smoke/``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from benchmarks import agents, fronts, growth, paper, startup, static
from benchmarks.harness import Config, machine_info, write_json
from benchmarks.report import markdown

LONG = frozenset({"agents"})  # hours at full size: run only when named in --only

SECTIONS: dict[str, Callable[[Config], dict[str, Any]]] = {
    "static": static.run,
    "fronts": fronts.run,
    "paper": paper.run,
    "growth": growth.run,
    "field": growth.run_field,
    "startup": startup.run,
    "agents": agents.run,
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument("--smoke", action="store_true", help="tiny cases, one run (for CI)")
    parser.add_argument(
        "--only",
        default=None,
        help="comma-separated sections: "
        + ", ".join(SECTIONS)
        + " (default: all; agents only when named, or with --smoke)",
    )
    parser.add_argument(
        "--quick", action="store_true", help="long sections (agents) on a small subset"
    )
    parser.add_argument("--repeat", type=int, default=None, help="runs per timing (default 5)")
    parser.add_argument("--out", type=Path, default=None, help="results directory")
    parser.add_argument(
        "--keep",
        action="store_true",
        help="put the sections not run now into latest.md from their last JSON",
    )
    args = parser.parse_args(argv)
    only = args.only or ",".join(s for s in SECTIONS if args.smoke or s not in LONG)
    chosen = [s.strip() for s in only.split(",") if s.strip()]
    unknown = [s for s in chosen if s not in SECTIONS]
    if unknown:
        parser.error(f"unknown section(s) {', '.join(unknown)}; choose from {', '.join(SECTIONS)}")
    cfg = Config.make(args.smoke, args.repeat, args.quick)
    out = args.out or Path(__file__).resolve().parent / "results" / ("smoke" if args.smoke else "")
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, Any] = {
        "command": "python -m benchmarks " + " ".join(argv if argv is not None else sys.argv[1:]),
        "repeat": cfg.repeat,
        "machine": machine_info(),
        "sections": {},
    }
    for name in SECTIONS:
        if name not in chosen:
            # A section not run now keeps its last results, so latest.md stays whole.
            earlier = out / f"{name}.json"
            if args.keep and earlier.exists():
                results["sections"][name] = json.loads(earlier.read_text())
            continue
        began = time.perf_counter()
        section = SECTIONS[name](cfg)
        section["seconds"] = time.perf_counter() - began
        section["measured"] = {
            "when": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "load_average": machine_info()["load_average"],
            "repeat": cfg.repeat,
        }
        results["sections"][name] = section
        write_json(out / f"{name}.json", section)
        print(f"[{name}: {section['seconds']:.1f} s]", file=sys.stderr, flush=True)
    apart = out / "service.json"  # the service's runs, measured apart (README: the commands)
    if apart.exists():
        results["apart"] = {"service": json.loads(apart.read_text())}
    if "growth" in results["sections"]:
        growth.plot(results["sections"]["growth"], out / "growth.png")
    write_json(out / "latest.json", results)
    text = markdown(results)
    (out / "latest.md").write_text(text)
    print(text)
    problems = [p for s in results["sections"].values() for p in s.get("problems", [])]
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The markdown tables of a benchmark run (benchmarks/results/latest.md)."""

from __future__ import annotations

import math
from typing import Any

from benchmarks.agents import markdown as agents_markdown

__all__ = ["markdown"]


def _ms(v: float | None) -> str:
    if v is None:
        return "-"
    return f"{v:.3g}" if v < 100 else f"{v:.0f}"


def _x(r: float | None) -> str:
    """caplan / peer as 'k x faster' or 'k x slower'."""
    if r is None:
        return "-"
    return f"{1 / r:.1f}x faster" if r <= 1 else f"{r:.1f}x slower"


def _static(res: dict[str, Any]) -> list[str]:
    out = [
        "## Static queries (8-connected, octile, no corner cutting)",
        "",
        "Milliseconds for all the map's longest-bucket queries together (median of runs).",
        "caplan = `StaticMap.path` (default `auto`: Jump Point Search or A* per map, both with "
        'the landmark bounds the map prepared); `caplan A*` = `method="astar"` with the same '
        "landmarks. Preparing (`StaticMap(walls)`, and w9's `Grid`) is not timed. "
        "pyastar2d's model differs (a diagonal costs 1, corners always cut): its path "
        "length, measured in ours, is in the last column beside caplan's.",
        "",
        "| map | size | q | caplan | caplan A* | w9 AStar | vs w9 | pyastar2d | vs pyastar2d "
        "| python-pathfinding | networkx | length caplan / pyastar2d |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in res["rows"]:
        ms, ratio, length = r["ms"], r["ratio"], r["length"]
        lp = length.get("pyastar2d")
        out.append(
            f"| {r['map']} | {r['size']} | {r['queries']} | {_ms(ms['caplan'])} "
            f"| {_ms(ms.get('caplan_astar'))} | {_ms(ms.get('w9_astar'))} "
            f"| {_x(ratio.get('w9_astar'))} | {_ms(ms.get('pyastar2d'))} "
            f"| {_x(ratio.get('pyastar2d'))} | {_ms(ms.get('python_pathfinding'))} "
            f"| {_ms(ms.get('networkx'))} "
            f"| {length['caplan']:.1f} / {lp:.1f} |"
            if lp is not None
            else f"| {r['map']} | {r['size']} | {r['queries']} | {_ms(ms['caplan'])} "
            f"| {_ms(ms.get('caplan_astar'))} | {_ms(ms.get('w9_astar'))} "
            f"| {_x(ratio.get('w9_astar'))} | - | - | - | - | - |"
        )
    return out


def _fronts(res: dict[str, Any]) -> list[str]:
    out = [
        "## Expanding fronts: `exact_time` vs w9 `SpaceTimeAStar`",
        "",
        "Robot: 8 moves, corners cut (w9 `DiagonalMovement.always`). End to end: caplan "
        "`plan()` (validate, build the field, search, verify) vs w9 building its reservation "
        "table from the same occupancy times, then searching. Search only: the search alone. "
        "w9 runs slower than 5 s are timed once.",
        "",
        "| grid | K | fronts | arrival (caplan = w9) | caplan e2e | w9 e2e | e2e | caplan search "
        "| w9 search | search |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in res["rows"]:
        w9 = r.get("w9") or {}
        same = "-" if not w9 else ("yes" if w9.get("arrival") == r["arrival"] else "**no**")
        out.append(
            f"| {r['grid']} | {r['obstacles']} | {r['neighborhood']} | {r['arrival']} ({same}) "
            f"| {_ms(r['caplan']['end_to_end_ms'])} | {_ms(w9.get('end_to_end_ms'))} "
            f"| {_x(r.get('ratio_end_to_end'))} | {_ms(r['caplan']['search_ms'])} "
            f"| {_ms(w9.get('search_ms'))} | {_x(r.get('ratio_search'))} |"
        )
    return out


def _paper(res: dict[str, Any]) -> list[str]:
    out = [
        "## The paper's four simulations",
        "",
        "| scenario | grid | planner | status | arrival | length | replans | expanded "
        "| planning ms | wall ms |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in res["rows"]:
        out.append(
            f"| {r['scenario']} | {r['grid']} | {r['planner']} | {r['status']} | {r['arrival']} "
            f"| {r['path_length']} | {r['replans']} | {r['expanded']} | {_ms(r['planning_ms'])} "
            f"| {_ms(r['wall_ms'])} |"
        )
    return out


def _growth(res: dict[str, Any]) -> list[str]:
    out = [
        "## Field growth",
        "",
        "Build = `build_field` (walls, obstacles); query = the predicted map at one time. "
        "Plot: `growth.png`.",
        "",
        "| grid | obstacles | rates | build ms | query ms |",
        "|---|---|---|---|---|",
    ]
    for r in res["rows"]:
        rates = "one per obstacle" if r["distinct_rates"] else "4"
        out.append(
            f"| {r['grid']}² | {r['obstacles']} | {rates} | {_ms(r['build_ms'])} "
            f"| {_ms(r['query_ms'])} |"
        )
    return out


def _field(res: dict[str, Any]) -> list[str]:
    out = [
        "## Field with every rate different (target: 1000² x 100 obstacles <= 50 ms, "
        "1000 obstacles <= 200 ms)",
        "",
        "`build_field` on an open grid, single-cell obstacles through walls, half Moore, half "
        "von Neumann.",
        "",
        "| grid | obstacles | rates | build ms | build ms CPU |",
        "|---|---|---|---|---|",
    ]
    for r in res["rows"]:
        rates = "one per obstacle" if r["distinct_rates"] else "4"
        out.append(
            f"| {r['grid']}² | {r['obstacles']} | {rates} | {_ms(r['build_ms'])} "
            f"| {_ms(r['build_cpu_ms'])} |"
        )
    return out


def _startup(res: dict[str, Any]) -> list[str]:
    out = [
        "## Start-up: one whole `caplan plan` process, caches warm",
        "",
        "| command | kernels | runs | wall s (min / median / max) | CPU s (min / median / max) "
        "| target |",
        "|---|---|---|---|---|---|",
    ]
    for r in res["rows"]:
        wall, cpu = r["wall_s"], r["cpu_s"]
        out.append(
            f"| `{r['command']}` | {r.get('kernels', 'numba')} | {r['runs']} "
            f"| {wall['min']:.2f} / {wall['median']:.2f} / {wall['max']:.2f} "
            f"| {cpu['min']:.2f} / {cpu['median']:.2f} / {cpu['max']:.2f} "
            f"| <= {r['target_s']} s wall |"
        )
    return out


def _verdict(ok: bool) -> str:
    return "met" if ok else "**not met**"


def _static_target(res: dict[str, Any]) -> str | None:
    ratios = {r["map"]: r["ratio"].get("w9_astar") for r in res["rows"]}
    known = {m: v for m, v in ratios.items() if v is not None}
    if not known:
        return None
    short = sorted((v, m) for m, v in known.items() if v > 0.5)
    worst = ", ".join(f"{m} {_x(v)}" for v, m in short) or "none"
    return (
        f"| static >= 2x faster than w9 AStar on every map | {_verdict(not short)}: "
        f"{len(known) - len(short)} of {len(known)} maps; short of 2x: {worst} |"
    )


def _fronts_target(res: dict[str, Any]) -> str | None:
    ratios = [r["ratio_end_to_end"] for r in res["rows"] if r.get("ratio_end_to_end")]
    if not ratios:
        return None
    speedups = [1 / r for r in ratios]
    geo = math.exp(sum(math.log(v) for v in speedups) / len(speedups))
    slowest = min(speedups)
    return (
        f"| exact_time >= 20x w9 SpaceTimeAStar (geo-mean), no case slower "
        f"| {_verdict(geo >= 20 and slowest >= 1)}: geo-mean {geo:.1f}x, "
        f"slowest case {slowest:.2f}x |"
    )


def _field_target(res: dict[str, Any]) -> str | None:
    rows = [r for r in res["rows"] if r["distinct_rates"]]
    if not rows or rows[0]["grid"] != 1000:
        return None
    bound = {100: 50.0, 1000: 200.0}
    parts = [
        f"{r['obstacles']} obstacles {_ms(r['build_cpu_ms'])} ms CPU ({_ms(r['build_ms'])} wall)"
        for r in rows
    ]
    # CPU, not wall: on the shared 2-core machine wall time is mostly waiting for a core.
    ok = all(r["build_cpu_ms"] <= bound.get(r["obstacles"], math.inf) for r in rows)
    target = "field 1000², every rate different: <= 50 / 200 ms (CPU)"
    return f"| {target} | {_verdict(ok)}: {', '.join(parts)} |"


def _startup_target(res: dict[str, Any]) -> str | None:
    row = res["rows"][0]
    wall = row["wall_s"]["median"]
    return (
        f"| `caplan plan` fig. 3 <= {row['target_s']} s wall, warm caches "
        f"({row.get('kernels', 'numba')}) "
        f"| {_verdict(wall <= row['target_s'])}: median {wall:.2f} s wall, "
        f"{row['cpu_s']['median']:.2f} s CPU (shared machine: see its load) |"
    )


def _service_targets(apart: dict[str, Any]) -> list[str]:
    """Target rows of the service runs measured apart (``results/service.json``)."""
    rows = []
    cost = apart.get("cost", {}).get("rows", [])
    if cost:
        over = [r["over_plan_ms"] for r in cost]
        each = ", ".join(f"{r['scenario']} {r['over_plan_ms']:.1f}" for r in cost)
        rows.append(
            "| service: server CPU per plan <= in-process plan() + 0.5 ms "
            f"| {_verdict(max(over) <= 0.5)}: {min(over):.1f} - {max(over):.1f} ms over plan() "
            f"({each}) |"
        )
    groups: dict[str, list[dict[str, Any]]] = {}
    for run in apart.get("wrk", []):
        groups.setdefault(run["scenarios"], []).append(run)
    for scenarios, runs in groups.items():  # every run is in the section's table
        rates = sorted(r["plans_per_s"] for r in runs)
        rows.append(
            f"| service: >= 400 plans/s, `--workers 2` ({scenarios}, wrk, "
            f"{runs[0]['clients']} connections) | {_verdict(rates[-1] >= 400)}: "
            f"{rates[0]} - {rates[-1]} plans/s in {len(runs)} runs |"
        )
    load = apart.get("load", [])
    if load:
        errors = [r["errors"] for r in load]
        rows.append(
            f"| load: {load[0]['clients']} clients x {round(load[0]['duration_s'])} s, no errors "
            f"in three runs | {_verdict(len(load) >= 3 and not any(errors))}: "
            + " / ".join(f"{r['requests']} requests, {r['errors']} errors" for r in load)
            + " |"
        )
    return rows


def _service(apart: dict[str, Any]) -> list[str]:
    when = apart.get("measured", {})
    out = [
        "## Service (measured apart: `benchmarks.service_cost`, `benchmarks.load`)",
        "",
        f"_Measured {when.get('when', '?')}, load average {when.get('load_average', '?')}._ "
        "CPU ms per request, one client, sequential (`service_cost`), then throughput.",
        "",
        "| scenario | parse | validate | plan() | serialise | server CPU | over plan() |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in apart.get("cost", {}).get("rows", []):
        out.append(
            f"| {r['scenario']} | {r['parse_ms']:.2f} | {r['validate_ms']:.2f} "
            f"| {r['plan_ms']:.2f} | {r['serialise_ms']:.2f} | {r['server_cpu_ms']:.2f} "
            f"| {r['over_plan_ms']:.2f} |"
        )
    out += [
        "",
        "| tool | when | scenarios | clients | s | requests | plans/s | errors "
        "| server CPU ms a plan | client CPU % |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for tool, runs in (("wrk", apart.get("wrk", [])), ("httpx", apart.get("load", []))):
        for r in runs:
            out.append(
                f"| {tool} | {r.get('when', '')} | {r.get('scenarios', 'paper-*')} "
                f"| {r['clients']} | {r['duration_s']} "
                f"| {r['requests']} | {r['plans_per_s']} | {r['errors']} "
                f"| {r['server_cpu_ms_per_plan']} | {r['client_cpu_percent']} |"
            )
    return out


def _targets(results: dict[str, Any]) -> list[str]:
    makers = {
        "static": _static_target,
        "fronts": _fronts_target,
        "field": _field_target,
        "startup": _startup_target,
    }
    rows = [
        line
        for name, make in makers.items()
        if name in results["sections"]
        for line in [make(results["sections"][name])]
        if line is not None
    ]
    rows += _service_targets(results.get("apart", {}).get("service", {}))
    if not rows:
        return []
    return ["## Targets (issue 16)", "", "| target | this run |", "|---|---|", *rows, ""]


def markdown(results: dict[str, Any]) -> str:
    info = results["machine"]
    lines = [
        "# caplan benchmarks",
        "",
        f"`{results['command']}` — {info['when']}; Python {info['python']}, {info['cpu']} "
        f"({info['cpus']} cpus, load {info['load_average']}); repeats: {results['repeat']} "
        "after a warm-up, medians. Ratios are caplan / peer.",
        "",
        "Versions: " + ", ".join(f"{k} {v}" for k, v in info["versions"].items() if v) + ".",
        "",
        *_targets(results),
    ]
    makers = {
        "static": _static,
        "fronts": _fronts,
        "paper": _paper,
        "growth": _growth,
        "field": _field,
        "startup": _startup,
        "agents": agents_markdown,
    }
    for name, make in makers.items():
        if name in results["sections"]:
            section = results["sections"][name]
            body = make(section)
            when = section.get("measured")
            if when:  # which run these numbers are from (sections may come from separate runs)
                body[1:1] = [
                    "",
                    f"_Measured {when['when']}, load average "
                    f"{[round(x, 1) for x in when['load_average'] or []]}, "
                    f"{when['repeat']} runs._",
                ]
            lines += [*body, ""]
    service = results.get("apart", {}).get("service")
    if service:
        lines += [*_service(service), ""]
    problems = [p for s in results["sections"].values() for p in s.get("problems", [])]
    lines += ["## Answer checks", ""]
    lines += [f"- {p}" for p in problems] or ["- every checked answer agreed"]
    return "\n".join(lines) + "\n"

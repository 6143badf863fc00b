# mypy: disable-error-code="import-untyped"
"""Many agents on the MovingAI MAPF benchmarks: caplan ``cbs`` and ``prioritized`` beside
w9-pathfinding's CBS, ICTS, HCA* and WHCA*.

Like for like: 4-connected moves (the MAPF benchmarks' rule; no diagonals, so no corner rule),
every move and every wait one step, agents stay on their goals (``at_goal: stay``: w9 keeps
finished agents on their goals too and lets them pass over them earlier), vertex and swap
conflicts forbidden (w9 ``edge_collision=True``; its default allows swaps). Cost = sum over
agents of the arrival time (w9: ``len(path) - 1``). Paths are bounded by the same length
(``MAX_LENGTH``: caplan's ``max_time``, w9's ``max_length``) and every solver gets the same
wall-clock limit. Every answer, the peers' included, is checked here for conflicts and for the
agents' own starts and goals; an optimal solver's sum of costs must match caplan ``cbs``.

Each caplan solve starts from the grid and the agents (``make_problem`` and every heuristic
included, nothing cached from an earlier solver); the compiled kernels are loaded once before
the first timing, as w9's extension module is. A solver that failed on a map at some k is not
run on that map at larger k (shown as such in the table): it keeps the full grid within an
hour on a shared machine.
"""

from __future__ import annotations

import itertools
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.harness import Config, data_dir
from caplan.field import NEVER
from caplan.io.mapf import read_mapf_scen
from caplan.io.movingai import read_movingai_map
from caplan.multi.cbs import CbsOptions, cbs
from caplan.multi.conflicts import Track, find_conflicts
from caplan.multi.prioritized import prioritized
from caplan.multi.problem import MultiProblem, make_problem
from caplan.search import Moves

__all__ = ["markdown", "run", "write_markdown"]

MAPS = [
    "empty-16-16",
    "random-32-32-20",
    "maze-32-32-2",
    "room-64-64-8",
    "warehouse-10-20-10-2-1",
    "den312d",
    "lak303d",
    "orz900d",
]
AGENTS = [10, 20, 50, 100, 200]
LIMIT_S = 30.0
MAX_LENGTH = 2000
SOLVERS = [
    "cbs",
    "cbs_no_bypass",
    "cbs_plain",
    "prioritized",
    "w9_cbs",
    "w9_icts",
    "w9_hca",
    "w9_whca",
]
OPTIMAL = {"cbs", "cbs_no_bypass", "cbs_plain", "w9_cbs", "w9_icts"}
# The improvements measured one by one: all on, bypass off, both off (plain CBS).
CBS_OPTIONS = {
    "cbs": CbsOptions(),
    "cbs_no_bypass": CbsOptions(bypass=False),
    "cbs_plain": CbsOptions(prioritize=False, bypass=False),
}
Cell = tuple[int, int]


def _moves4() -> Moves:
    off = np.array([(1, 0), (-1, 0), (0, 1), (0, -1)], dtype=np.int64)
    return Moves(off[:, 0].copy(), off[:, 1].copy(), np.ones(4), np.zeros(4, dtype=np.bool_))


def _instance(name: str, k: int) -> tuple[np.ndarray, list[Cell], list[Cell]]:
    scen = read_mapf_scen(data_dir() / f"{name}-random-1.scen", k)
    rows = read_movingai_map(scen.map_path)
    walls = np.array([[ch in "@OTW" for ch in row] for row in rows], dtype=np.bool_)
    return walls, [a.start for a in scen.agents], [a.goal for a in scen.agents]


def _check(paths: list[list[Cell]], starts: list[Cell], goals: list[Cell]) -> str | None:
    """Why a set of paths is not a solution (None when it is one)."""
    if len(paths) != len(starts):
        return f"{len(paths)} paths for {len(starts)} agents"
    for i, p in enumerate(paths):
        if tuple(p[0]) != starts[i] or tuple(p[-1]) != goals[i]:
            return f"agent {i} does not go from its start to its goal"
        for a, b in itertools.pairwise(p):
            if abs(a[0] - b[0]) + abs(a[1] - b[1]) > 1:
                return f"agent {i} jumps from {a} to {b}"
    tracks = [Track([tuple(c) for c in p], 0, True) for p in paths]
    found = find_conflicts(tracks)
    return f"{len(found)} conflicts, first {found[0]}" if found else None


def _cost(paths: list[list[Cell]]) -> int:
    """Sum of arrival times: a path that waits on its goal at the end arrived earlier."""
    total = 0
    for p in paths:
        end = len(p) - 1
        while end > 0 and tuple(p[end - 1]) == tuple(p[-1]):
            end -= 1
        total += end
    return total


def _problem(walls: np.ndarray, starts: list[Cell], goals: list[Cell]) -> MultiProblem:
    field = np.where(walls, 0, NEVER).astype(np.int64)
    return make_problem(
        field, _moves4(), starts, [[g] for g in goals], at_goal="stay", max_time=MAX_LENGTH
    )


def _caplan(
    walls: np.ndarray, starts: list[Cell], goals: list[Cell], solver: str
) -> Callable[[], list[list[Cell]] | None]:
    def once() -> list[list[Cell]] | None:
        deadline = time.monotonic() + LIMIT_S
        problem = _problem(walls, starts, goals)
        space = problem.space
        if solver in CBS_OPTIONS:
            out = cbs(problem, deadline=deadline, options=CBS_OPTIONS[solver])
        else:
            out = prioritized(problem, deadline=deadline)
        if out.status != "reached":
            return None
        return [[space.xy(c) for c in p.path] for p in out.plans]

    return once


def _w9(walls: np.ndarray, starts: list[Cell], goals: list[Cell], solver: str) -> Any:
    from w9_pathfinding.diagonal_movement import DiagonalMovement
    from w9_pathfinding.envs import Grid
    from w9_pathfinding.mapf import CBS, ICTS, HCAStar, WHCAStar

    grid = Grid(
        weights=np.where(walls, -1, 1).tolist(),
        diagonal_movement=DiagonalMovement.never,
        edge_collision=True,
    )

    def once() -> list[list[Cell]] | None:
        try:
            if solver == "w9_cbs":
                paths = CBS(grid).mapf(
                    starts,
                    goals,
                    max_length=MAX_LENGTH,
                    max_time=LIMIT_S,
                    disjoint_splitting=True,
                )
            elif solver == "w9_icts":
                paths = ICTS(grid).mapf(starts, goals, max_length=MAX_LENGTH, max_time=LIMIT_S)
            elif solver == "w9_hca":
                paths = HCAStar(grid).mapf(starts, goals, max_length=MAX_LENGTH)
            else:
                paths = WHCAStar(grid).mapf(starts, goals, max_length=MAX_LENGTH)
        except RuntimeError:  # 'Timeout'
            return None
        return [[tuple(c) for c in p] for p in paths] if paths else None

    return once


def _measure(fn: Callable[[], list[list[Cell]] | None]) -> tuple[list[list[Cell]] | None, float]:
    began = time.perf_counter()
    paths = fn()
    return paths, (time.perf_counter() - began) * 1000.0


def _row(
    name: str, k: int, peers: bool, problems: list[str], failed: dict[str, int]
) -> dict[str, Any]:
    """One (map, k); ``failed``: solver -> the k it failed at on this map (updated here)."""
    walls, starts, goals = _instance(name, k)
    row: dict[str, Any] = {"map": name, "agents": k, "solvers": {}}
    for solver in SOLVERS:
        if solver.startswith("w9") and not peers:
            continue
        if solver in failed:
            row["solvers"][solver] = {
                "ms": None,
                "solved": False,
                "sum_of_costs": None,
                "skipped_after": failed[solver],
            }
            continue
        if solver.startswith("w9"):
            fn = _w9(walls, starts, goals, solver)
        else:
            fn = _caplan(walls, starts, goals, solver)
        paths, ms = _measure(fn)
        entry: dict[str, Any] = {"ms": ms, "solved": False, "sum_of_costs": None}
        if paths is not None and ms <= LIMIT_S * 1000.0:
            why = _check(paths, starts, goals)
            if why is None:
                entry.update(solved=True, sum_of_costs=_cost(paths))
            else:
                entry["invalid"] = why
                if not solver.startswith("w9"):
                    problems.append(f"agents {name} k={k} {solver}: {why}")
        if not entry["solved"]:
            failed[solver] = k
        row["solvers"][solver] = entry
    ours = row["solvers"]["cbs"]
    for solver in OPTIMAL - {"cbs"}:
        theirs = row["solvers"].get(solver)
        both = theirs is not None and theirs["solved"] and ours["solved"]
        if both and theirs["sum_of_costs"] != ours["sum_of_costs"]:
            problems.append(
                f"agents {name} k={k}: {solver} sum of costs {theirs['sum_of_costs']} "
                f"!= caplan cbs {ours['sum_of_costs']}"
            )
    print(json.dumps(row), file=sys.stderr, flush=True)  # progress, and a record if cut short
    return row


def _warehouse_500(problems: list[str]) -> dict[str, Any]:
    walls, starts, goals = _instance("warehouse-10-20-10-2-1", 500)
    began = time.perf_counter()
    out = prioritized(_problem(walls, starts, goals))
    ms = (time.perf_counter() - began) * 1000.0
    stuck = {i for i, p in enumerate(out.plans) if p.status != "reached"}
    # SPEC section 11: an agent left on its start may conflict with one planned before it
    unexpected = [k for k in out.conflicts if not stuck.intersection(k.agents)]
    if unexpected:
        problems.append(f"prioritized 500 on warehouse: {len(unexpected)} conflicts")
    return {
        "ms": ms,
        "status": out.status,
        "reached": sum(p.status == "reached" for p in out.plans),
        "sum_of_costs": out.sum_of_costs,
        "conflicts": len(out.conflicts),
        "conflicts_of_agents_left_on_start": len(out.conflicts) - len(unexpected),
    }


def _fire(walls: np.ndarray, seeds: list[Cell], steps_per_ring: int) -> np.ndarray:
    """Occupancy time of a fire spreading one 8-neighbour ring every ``steps_per_ring`` steps
    through free cells (SPEC section 2 with rate 1 / steps_per_ring, through_walls false)."""
    height, width = walls.shape
    dist = np.full(walls.shape, -1, dtype=np.int64)
    frontier = [s for s in seeds if not walls[s[1], s[0]]]
    for x, y in frontier:
        dist[y, x] = 0
    while frontier:
        nxt = []
        for x, y in frontier:
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    qx, qy = x + dx, y + dy
                    inside = 0 <= qx < width and 0 <= qy < height
                    if inside and not walls[qy, qx] and dist[qy, qx] < 0:
                        dist[qy, qx] = dist[y, x] + 1
                        nxt.append((qx, qy))
        frontier = nxt
    return np.where(dist >= 0, dist * steps_per_ring, NEVER).astype(np.int64)


def _evacuation(problems: list[str], agents: int = 200) -> dict[str, Any]:
    """Agents of room-64-64-8 leave through 3 exits while two fires spread (no peer can)."""
    walls, starts, _ = _instance("room-64-64-8", agents)
    free = [(x, y) for y in range(walls.shape[0]) for x in range(walls.shape[1]) if not walls[y, x]]
    exits = [min(free), max(free), min(free, key=lambda c: (c[1], -c[0]))]
    seeds = [
        min(free, key=lambda c: abs(c[0] - x) + abs(c[1] - y)) for x, y in ((20, 20), (45, 40))
    ]
    fires = [_fire(walls, [seed], 3) for seed in seeds]
    field = np.minimum(np.where(walls, 0, NEVER), np.minimum(*fires)).astype(np.int64)
    safe = [i for i, s in enumerate(starts) if field[s[1], s[0]] > 0]
    problem = make_problem(
        field,
        _moves4(),
        [starts[i] for i in safe],
        [exits] * len(safe),
        at_goal="leave",
        max_time=MAX_LENGTH,
    )
    began = time.perf_counter()
    out = prioritized(problem, order="far_first")
    ms = (time.perf_counter() - began) * 1000.0
    space = problem.space
    burnt = sum(
        1
        for p in out.plans
        if p.status == "reached"
        and any(field[space.xy(c)[1], space.xy(c)[0]] <= t for t, c in enumerate(p.path))
    )
    stuck = {i for i, p in enumerate(out.plans) if p.status != "reached"}
    unexpected = [k for k in out.conflicts if not stuck.intersection(k.agents)]
    if burnt or unexpected:
        problems.append(f"evacuation: {burnt} burnt paths, {len(unexpected)} conflicts")
    egress = [p.arrival for p in out.plans if p.arrival is not None]
    return {
        "agents": agents,
        "exits": [list(e) for e in exits],
        "fires": [list(c) for c in seeds],
        "out": len(egress),
        "mean_egress": sum(egress) / len(egress) if egress else None,
        "worst_egress": max(egress, default=None),
        "ms": ms,
    }


def run(cfg: Config) -> dict[str, Any]:
    """``cfg.smoke``: one tiny case; ``cfg.quick``: small maps, 10 and 20 agents; else all."""
    if cfg.smoke:
        cases = [("empty-16-16", 5)]
    elif cfg.quick:
        cases = [
            (m, k) for m in ("empty-16-16", "random-32-32-20", "maze-32-32-2") for k in (10, 20)
        ]
    else:
        cases = [(m, k) for m in MAPS for k in AGENTS]
    rows_in = {m: len(read_mapf_scen(data_dir() / f"{m}-random-1.scen").agents) for m, _ in cases}
    too_many = [(m, k) for m, k in cases if k > rows_in[m]]  # e.g. empty-16-16 has 128 rows
    cases = [(m, k) for m, k in cases if k <= rows_in[m]]
    problems: list[str] = []
    _warm_up()
    failed: dict[str, dict[str, int]] = {}
    rows = [_row(m, k, True, problems, failed.setdefault(m, {})) for m, k in cases]
    out: dict[str, Any] = {"rows": rows, "problems": problems, "limit_s": LIMIT_S}
    out["not_in_scen"] = [{"map": m, "agents": k, "rows": rows_in[m]} for m, k in too_many]
    out["geo_mean_cbs_vs_w9"] = _geo_mean(rows)
    if not cfg.smoke:
        out["warehouse_500"] = _warehouse_500(problems)
        out["evacuation"] = _evacuation(problems)
    return out


def _warm_up() -> None:
    """Load every compiled kernel once (conflicts, diagrams and all), so no first timing pays."""
    walls, starts, goals = _instance("empty-16-16", 10)
    for solver in SOLVERS:
        if not solver.startswith("w9"):
            _caplan(walls, starts, goals, solver)()


def _geo_mean(rows: list[dict[str, Any]]) -> float | None:
    """caplan cbs time / w9 CBS time, geometric mean where both solved (below 1: faster)."""
    logs = []
    for r in rows:
        ours, theirs = r["solvers"]["cbs"], r["solvers"].get("w9_cbs")
        if theirs and ours["solved"] and theirs["solved"]:
            logs.append(math.log(ours["ms"] / max(theirs["ms"], 1e-3)))
    return math.exp(sum(logs) / len(logs)) if logs else None


def _cell(entry: dict[str, Any] | None) -> str:
    if entry is None:
        return "-"
    if "skipped_after" in entry:
        return "·"
    if not entry["solved"]:
        return "invalid" if "invalid" in entry else "✗"
    ms = entry["ms"]
    t = f"{ms:.0f} ms" if ms < 10_000 else f"{ms / 1000:.1f} s"
    return f"{entry['sum_of_costs']} / {t}"


def markdown(res: dict[str, Any]) -> list[str]:
    names = {
        "cbs": "caplan cbs",
        "cbs_no_bypass": "cbs, no bypass",
        "cbs_plain": "cbs, plain",
        "prioritized": "caplan prioritized",
        "w9_cbs": "w9 CBS",
        "w9_icts": "w9 ICTS",
        "w9_hca": "w9 HCA*",
        "w9_whca": "w9 WHCA*",
    }
    out = [
        "## Many agents: MovingAI MAPF (`*-random-1.scen`, first k rows)",
        "",
        "4-connected, agents stay on their goals, vertex and swap conflicts forbidden; each cell: "
        f"sum of costs / wall time, ✗ = no solution within {res['limit_s']:.0f} s, "
        "· = not run (the solver had already failed on this map at a smaller k). "
        "Every answer is checked for conflicts here.",
        "",
        "| map | k | " + " | ".join(names[s] for s in SOLVERS) + " |",
        "|---|---|" + "---|" * len(SOLVERS),
    ]
    for r in res["rows"]:
        cells = " | ".join(_cell(r["solvers"].get(s)) for s in SOLVERS)
        out.append(f"| {r['map']} | {r['agents']} | {cells} |")
    for miss in res.get("not_in_scen", []):
        out += [
            "",
            f"{miss['map']}, k = {miss['agents']}: not run, its scen file has only "
            f"{miss['rows']} agents.",
        ]
    if res.get("cut"):
        out += ["", f"Grid cut: {res['cut']}."]
    gm = res.get("geo_mean_cbs_vs_w9")
    if gm is not None:
        out += ["", f"caplan cbs / w9 CBS time, geometric mean where both solved: {gm:.3f}"]
    wh = res.get("warehouse_500")
    if wh:
        out += [
            "",
            f"Prioritized, 500 agents on warehouse-10-20-10-2-1: {wh['status']}, "
            f"{wh['reached']} reached, sum of costs {wh['sum_of_costs']}, "
            f"{wh['conflicts']} conflicts (all of agents left on their starts: "
            f"{wh['conflicts'] == wh['conflicts_of_agents_left_on_start']}), {wh['ms']:.0f} ms.",
        ]
    ev = res.get("evacuation")
    if ev:
        mean = "-" if ev["mean_egress"] is None else f"{ev['mean_egress']:.1f}"
        out += [
            "",
            f"Evacuation, room-64-64-8, {ev['agents']} agents, exits {ev['exits']}, fires from "
            f"{ev['fires']} (one 8-neighbour ring every 3 steps, not through walls), "
            f"prioritized far_first, leave: {ev['out']} out, mean egress {mean}, "
            f"worst {ev['worst_egress']}, {ev['ms']:.0f} ms.",
        ]
    return out


def write_markdown(json_path: Path, command: str) -> Path:
    """``agents.md`` beside a results file: the command, when, the load, then the tables."""
    res = json.loads(json_path.read_text())
    measured = res.get("measured", {})
    load = ", ".join(f"{v:.1f}" for v in measured.get("load_average", []))
    head = [
        f"Command: `{command}` ({res.get('seconds', 0.0) / 60:.0f} min).",
        f"Measured {measured.get('when', '?')} on a 2-core machine shared with other jobs "
        f"(load average at the end: {load}); wall times, one run each.",
        "",
    ]
    out = json_path.with_suffix(".md")
    out.write_text("\n".join([*head, *markdown(res)]) + "\n")
    return out


if __name__ == "__main__":
    print(write_markdown(Path(sys.argv[1]), " ".join(sys.argv[2:]) or "python -m benchmarks"))

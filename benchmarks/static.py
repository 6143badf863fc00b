# mypy: disable-error-code="import-untyped"
"""Static 8-connected queries: caplan (``StaticMap``: JPS or A* as it picks per map, both with
landmark bounds; and its A*) beside w9, pyastar2d and the pure-Python finders, on the
longest-bucket rows of every MovingAI map and on 1000x1000 grids. Every finder is prepared
outside the timing (caplan's ``StaticMap``, its landmarks included: ``prepare_ms`` per row).
The compiled finders are timed in turns, round by round (``_interleaved_ms``), so that the
shared machine's changing load falls on all of them alike.

Model: octile costs (1 and sqrt 2), no corner cutting, as the MovingAI optimal lengths assume.
w9 ``AStar`` (``only_when_no_obstacle``, diagonal cost sqrt 2), python-pathfinding
(``only_when_no_obstacle``) and networkx (graph built once, not timed) use the same model and
must return the same length. pyastar2d's model differs: every move costs its cell weight
(a diagonal costs 1, not sqrt 2) and diagonals always cut corners, so its paths are valid only
in its own model; its length is reported in ours, beside caplan's.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from benchmarks.harness import Config, data_dir, median_ms, ratio
from caplan.io.movingai import read_movingai_map, read_movingai_scen
from caplan.static import StaticMap

__all__ = ["run"]

Cell = tuple[int, int]
Query = tuple[Cell, Cell, float | None]  # start, goal, known optimal length
SQRT2 = math.sqrt(2.0)
PURE_PYTHON_MAX_CELLS = 128 * 128  # python-pathfinding and networkx take seconds beyond this
MAX_QUERIES = 10
MIN_TIMED_S = 0.002  # a timed pass shorter than this is repeated inside the timing


def _length(cells: Any) -> float:
    pts = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 2:
        return 0.0
    d = np.diff(pts, axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum())


def _maps(cfg: Config) -> list[tuple[str, np.ndarray, list[Query]]]:
    root = data_dir()
    out = []
    names = sorted(p.stem for p in root.glob("*.map"))
    if cfg.smoke:
        names = [n for n in names if n in ("empty-16-16", "maze-32-32-2", "arena")]
    for name in names:
        scen = root / f"{name}.map.scen"
        if not scen.exists():
            matches = sorted(root.glob(f"{name}-*.scen"))
            if not matches:
                continue
            scen = matches[0]
        rows = read_movingai_map(root / f"{name}.map")
        walls = np.array([[ch in "@OTW" for ch in row] for row in rows], dtype=np.bool_)
        problems = read_movingai_scen(scen)
        top = max(p.bucket for p in problems)
        queries: list[Query] = [
            (p.start, p.goal, p.optimal_length) for p in problems if p.bucket == top
        ]
        out.append((name, walls, queries[: (1 if cfg.smoke else MAX_QUERIES)]))
    return out


def _synthetic(cfg: Config) -> list[tuple[str, np.ndarray, list[Query]]]:
    n = 64 if cfg.smoke else 1000
    empty = np.zeros((n, n), dtype=np.bool_)
    rng = np.random.default_rng(20)
    blocked = rng.random((n, n)) < 0.2
    probe = StaticMap(blocked)
    queries: list[Query] = []
    for _ in range(50):  # far-apart pairs that are connected
        s = (int(rng.integers(0, n // 10)), int(rng.integers(0, n // 10)))
        g = (int(rng.integers(n - n // 10, n)), int(rng.integers(n - n // 10, n)))
        if blocked[s[1], s[0]] or blocked[g[1], g[0]] or probe.path(s, g).cells is None:
            continue
        queries.append((s, g, None))
        if len(queries) >= (1 if cfg.smoke else 3):
            break
    return [
        (f"random-{n}-{n}-20%", blocked, queries),
        (f"empty-{n}-{n}", empty, [((0, 0), (n - 1, n - 1), None)]),
    ]


# -- the finders: each returns (prepare(walls) -> query(start, goal) -> path cells) -------------

Finder = Callable[[np.ndarray], Callable[[Cell, Cell], Any]]


def _caplan(method: str) -> Finder:
    """caplan's ``StaticMap`` ("auto": the method it picks for the map, A* or JPS)."""

    def prepare(walls: np.ndarray) -> Callable[[Cell, Cell], Any]:
        return _query(StaticMap(walls), method)

    return prepare


def _query(m: StaticMap, method: str) -> Callable[[Cell, Cell], Any]:
    return lambda s, g: m.path(s, g, method=method).cells  # type: ignore[arg-type]


def _w9(walls: np.ndarray) -> Callable[[Cell, Cell], Any]:
    from w9_pathfinding.diagonal_movement import DiagonalMovement
    from w9_pathfinding.envs import Grid
    from w9_pathfinding.pf import AStar

    grid = Grid(
        weights=np.where(walls, -1, 1).tolist(),
        diagonal_movement=DiagonalMovement.only_when_no_obstacle,
        diagonal_movement_cost_multiplier=SQRT2,
    )
    finder = AStar(grid)
    return lambda s, g: finder.find_path(s, g)


def _pyastar2d(walls: np.ndarray) -> Callable[[Cell, Cell], Any]:
    import pyastar2d

    weights = np.where(walls, np.inf, 1.0).astype(np.float32)

    def query(s: Cell, g: Cell) -> Any:
        path = pyastar2d.astar_path(weights, (s[1], s[0]), (g[1], g[0]), allow_diagonal=True)
        return None if path is None else path[:, ::-1]

    return query


def _python_pathfinding(walls: np.ndarray) -> Callable[[Cell, Cell], Any]:
    from pathfinding.core.diagonal_movement import DiagonalMovement
    from pathfinding.core.grid import Grid
    from pathfinding.finder.a_star import AStarFinder

    grid = Grid(matrix=np.where(walls, 0, 1).tolist())
    finder = AStarFinder(diagonal_movement=DiagonalMovement.only_when_no_obstacle)

    def query(s: Cell, g: Cell) -> Any:
        grid.cleanup()
        path, _ = finder.find_path(grid.node(*s), grid.node(*g), grid)
        return [(n.x, n.y) for n in path] or None

    return query


def _networkx(walls: np.ndarray) -> Callable[[Cell, Cell], Any]:
    import networkx as nx

    height, width = walls.shape
    graph: Any = nx.Graph()
    free = [(x, y) for y in range(height) for x in range(width) if not walls[y, x]]
    graph.add_nodes_from(free)
    for x, y in free:
        for dx, dy in ((1, 0), (0, 1), (1, 1), (-1, 1)):
            nx_, ny = x + dx, y + dy
            if not (0 <= nx_ < width and 0 <= ny < height) or walls[ny, nx_]:
                continue
            if dx and dy and (walls[y, nx_] or walls[ny, x]):
                continue
            graph.add_edge((x, y), (nx_, ny), weight=SQRT2 if dx and dy else 1.0)

    def query(s: Cell, g: Cell) -> Any:
        def h(a: Cell, b: Cell) -> float:
            ax, ay = abs(a[0] - b[0]), abs(a[1] - b[1])
            return max(ax, ay) + (SQRT2 - 1) * min(ax, ay)

        try:
            return nx.astar_path(graph, s, g, heuristic=h, weight="weight")
        except nx.NetworkXNoPath:
            return None

    return query


PEERS: dict[str, tuple[Finder, bool, str]] = {
    # name: (finder, same model as caplan, note)
    "w9_astar": (_w9, True, "C++ A*, octile, no corner cutting"),
    "pyastar2d": (_pyastar2d, False, "C++ A*; diagonal costs 1 and always cuts corners"),
    "python_pathfinding": (_python_pathfinding, True, "pure Python A*"),
    "networkx": (_networkx, True, "pure Python A* on a prebuilt graph"),
}


def _batch(query: Callable[[Cell, Cell], Any], todo: list[Query], times: int) -> Callable[[], None]:
    def go() -> None:
        for _ in range(times):
            for s, g, _ in todo:
                query(s, g)

    return go


def _interleaved_ms(
    finders: dict[str, Callable[[Cell, Cell], Any]], todo: list[Query], repeat: int
) -> dict[str, float]:
    """Median ms of one pass over ``todo`` per finder, the finders taking turns in every round
    (so a change in the machine's load falls on all of them alike). A pass shorter than
    ``MIN_TIMED_S`` (first finder's) is repeated inside each timing and divided out: timer
    and scheduler noise would otherwise swamp passes of a few microseconds."""
    first = next(iter(finders.values()))
    one = median_ms(_batch(first, todo, 1), 3) / 1000.0
    times = max(1, math.ceil(MIN_TIMED_S / max(one, 1e-9)))
    batches = {name: _batch(query, todo, times) for name, query in finders.items()}
    for go in batches.values():
        go()  # warm-up
    runs: dict[str, list[float]] = {name: [] for name in finders}
    for _ in range(max(1, repeat)):
        for name, go in batches.items():
            began = time.perf_counter()
            go()
            runs[name].append((time.perf_counter() - began) * 1000.0 / times)
    return {name: statistics.median(ms) for name, ms in runs.items()}


def run(cfg: Config) -> dict[str, Any]:
    rows: list[dict[str, Any]] = []
    problems: list[str] = []
    for name, walls, queries in _maps(cfg) + _synthetic(cfg):
        if not queries:
            continue
        row: dict[str, Any] = {
            "map": name,
            "size": f"{walls.shape[1]}x{walls.shape[0]}",
            "queries": len(queries),
            "ms": {},
            "length": {},
            "ratio": {},
        }
        began = time.perf_counter()
        prepared = StaticMap(walls)
        row["prepare_ms"] = (time.perf_counter() - began) * 1000.0
        row["method"] = "jps" if prepared.prefers_jps else "astar"
        row["landmarks"] = prepared.landmarks
        ours = _query(prepared, "auto")
        lengths = []
        for s, g, opt in queries:
            cells = ours(s, g)
            length = _length(cells) if cells is not None else math.inf
            lengths.append(length)
            if opt is not None and abs(length - opt) > 1e-4 * max(1.0, opt):
                problems.append(f"{name} {s}->{g}: caplan {length:.6f} != MovingAI {opt:.6f}")
        row["length"]["caplan"] = float(sum(lengths))

        timed: dict[str, Callable[[Cell, Cell], Any]] = {
            "caplan": ours,
            "caplan_astar": _query(prepared, "astar"),
        }
        for peer, (finder, same_model, _) in PEERS.items():
            pure = peer in ("python_pathfinding", "networkx")
            if pure and walls.size > PURE_PYTHON_MAX_CELLS:
                continue
            try:
                query = finder(walls)
            except ImportError:
                row["ms"][peer] = None
                continue
            total = 0.0
            for (s, g, _), mine in zip(queries, lengths, strict=True):
                cells = query(s, g)
                theirs = _length(cells) if cells is not None else math.inf
                total += theirs
                if same_model and not math.isclose(theirs, mine, rel_tol=1e-9, abs_tol=1e-9):
                    problems.append(f"{name} {s}->{g}: {peer} {theirs:.6f} != caplan {mine:.6f}")
            row["length"][peer] = total
            if pure:  # seconds per run: once, on its own
                row["ms"][peer] = median_ms(_batch(query, queries, 1), 1)
            else:
                timed[peer] = query
        row["ms"].update(_interleaved_ms(timed, queries, cfg.repeat))
        for peer in PEERS:
            if row["ms"].get(peer) is not None:
                row["ratio"][peer] = ratio(row["ms"]["caplan"], row["ms"][peer])
        rows.append(row)
    notes = {peer: note for peer, (_, _, note) in PEERS.items()}
    return {"rows": rows, "problems": problems, "peer_notes": notes}

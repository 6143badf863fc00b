"""Conflict-based search (Sharon et al., AIJ 2015): the least sum of arrival times, exact.

The high level is a best-first search over nodes, each a set of constraints ("agent i is not on
cell v at t", "agent i does not move a -> b at t") and, for every agent, its earliest arrival
under its own constraints (``caplan.multi.sipp``). A node without conflicts is a solution; one
with conflicts is split on one of them into two children, each forbidding the conflict to one of
the two agents. Nodes come out cheapest first, so the first solution is optimal.

Improvements that keep it exact, each a switch in ``CbsOptions`` so they can be measured:

* ``prioritize``: split on a cardinal conflict first (both agents' cheapest paths all pass
  through it, so both children cost more), then a semi-cardinal one (Boyarski et al., IJCAI
  2015), told apart with ``caplan.multi.mdd``;
* ``bypass``: a child as cheap as its parent and with fewer conflicts gives the parent its path
  instead of being added (Boyarski et al., SoCS 2015);
* ordering ties between nodes of one cost by fewer conflicts.

Agents that cannot reach a goal even alone (hazards, walls, agents already stuck) stay on their
starts for ever, as in prioritized planning; the others are planned around them.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from caplan.multi.conflicts import Conflict, track_conflicts
from caplan.multi.mdd import mdd_singletons
from caplan.multi.problem import AgentPlan, MultiOutcome, MultiProblem, outcome_of
from caplan.multi.reservations import Reservations
from caplan.multi.sipp import Workspace, sipp

__all__ = ["CbsOptions", "cbs"]

# A constraint on one agent: ("v", cell, -1, t) or ("e", from, to, t).
Key = tuple[str, int, int, int]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class CbsOptions:
    prioritize: bool = True
    bypass: bool = True


@dataclass(frozen=True)
class _Chain:
    """The constraints of a node: its own, then its parent's (shared, never copied)."""

    agent: int
    key: Key
    parent: _Chain | None


@dataclass
class _Node:
    cost: int
    paths: list[IntArray]
    arrivals: list[int]
    conflicts: list[Conflict[int]]
    chain: _Chain | None


class _Cut(Exception):
    """The deadline or the expansion budget ran out."""


@dataclass
class _Search:
    problem: MultiProblem
    agents: list[int]  # the agents CBS plans (the others are stuck on their starts)
    base: Reservations
    deadline: float | None
    max_expansions: int | None
    options: CbsOptions
    expanded: int = 0
    nodes: int = 0
    # per (agent, constraints, arrival): each MDD level's one cell, or -1 (caplan.multi.mdd)
    mdds: dict[tuple[int, frozenset[Key], int], IntArray] = field(default_factory=dict)
    workspace: Workspace = field(default_factory=Workspace)

    # Low level -------------------------------------------------------------------------------

    def constraints(self, chain: _Chain | None, agent: int) -> frozenset[Key]:
        keys = set()
        while chain is not None:
            if chain.agent == agent:
                keys.add(chain.key)
            chain = chain.parent
        return frozenset(keys)

    def table(self, keys: frozenset[Key]) -> Reservations:
        table = self.base.copy()
        for kind, a, b, t in keys:
            if kind == "v":
                table.reserve_vertex(a, t)
            else:  # forbid a -> b: the search avoids moves that swap with a reserved b -> a
                table.reserve_edge(b, a, t)
        return table

    def plan(self, agent: int, keys: frozenset[Key]) -> tuple[IntArray, int] | None:
        p = self.problem
        budget = None if self.max_expansions is None else self.max_expansions - self.expanded
        if budget is not None and budget <= 0:
            raise _Cut
        found = sipp(
            p.space,
            p.starts[agent],
            p.goals[agent],
            self.table(keys),
            stay=p.stay,
            t0=p.t0,
            max_time=p.max_time,
            heuristic=p.heuristic_array(agent),
            deadline=self.deadline,
            max_expansions=budget,
            workspace=self.workspace,
        )
        self.expanded += found.expanded
        if found.cut:
            raise _Cut
        if found.path is None or found.arrival is None:
            return None
        return np.asarray(found.path, dtype=np.int64), found.arrival

    def mdd(self, agent: int, keys: frozenset[Key], arrival: int) -> IntArray:
        known = self.mdds.get((agent, keys, arrival))
        if known is None:
            p = self.problem
            known = mdd_singletons(
                p.space,
                self.table(keys),
                p.starts[agent],
                p.goals[agent],
                p.heuristic_array(agent),
                stay=p.stay,
                t0=p.t0,
                arrival=arrival,
            )
            self.mdds[(agent, keys, arrival)] = known
        return known

    # Conflicts -------------------------------------------------------------------------------

    def conflicts_of(self, node: _Node, agent: int) -> list[Conflict[int]]:
        """Conflicts between ``agent`` and every other planned agent in ``node``."""
        others = [o for o in self.agents if o != agent]
        return track_conflicts(agent, node.paths[agent], others, node.paths, self.problem.stay)

    def singleton(self, node: _Node, agent: int, cells: Sequence[int], t: int) -> bool:
        """Every cheapest path of ``agent`` stands on ``cells[i]`` at ``t + i``."""
        keys = self.constraints(node.chain, agent)
        only = self.mdd(agent, keys, node.arrivals[agent])
        for i, c in enumerate(cells):
            level = min(t + i - self.problem.t0, only.shape[0] - 1)  # a stay holds the last level
            if level < 0 or only[level] != c:
                return False
        return True

    def kind(self, node: _Node, k: Conflict[int]) -> int:
        """2 cardinal, 1 semi-cardinal, 0 neither."""
        a, b = k.agents
        if k.cell is not None:
            ca, cb = (
                self.singleton(node, a, [k.cell], k.time),
                self.singleton(node, b, [k.cell], k.time),
            )
        else:
            assert k.edge is not None
            p, q = k.edge
            ca = self.singleton(node, a, [p, q], k.time)
            cb = self.singleton(node, b, [q, p], k.time)
        return int(ca) + int(cb)

    def choose(self, node: _Node) -> tuple[Conflict[int], int]:
        if not self.options.prioritize:
            return min(node.conflicts, key=lambda k: k.time), 0
        best: tuple[Conflict[int], int] | None = None
        for k in sorted(node.conflicts, key=lambda k: k.time):
            kind = self.kind(node, k)
            if kind == 2:
                return k, 2
            if best is None or kind > best[1]:
                best = (k, kind)
        assert best is not None
        return best

    # High level ------------------------------------------------------------------------------

    def child(self, node: _Node, k: Conflict[int], side: int) -> _Node | None:
        agent = k.agents[side]
        if k.cell is not None:
            key: Key = ("v", k.cell, -1, k.time)
        else:
            assert k.edge is not None
            p, q = k.edge if side == 0 else (k.edge[1], k.edge[0])
            key = ("e", p, q, k.time)
        chain = _Chain(agent, key, node.chain)
        found = self.plan(agent, self.constraints(chain, agent))
        if found is None:
            return None
        path, arrival = found
        paths = list(node.paths)
        arrivals = list(node.arrivals)
        paths[agent], arrivals[agent] = path, arrival
        out = _Node(node.cost - node.arrivals[agent] + arrival, paths, arrivals, [], chain)
        out.conflicts = [c for c in node.conflicts if agent not in c.agents]
        out.conflicts += self.conflicts_of(out, agent)
        return out

    def check(self) -> None:
        self.nodes += 1
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise _Cut
        if self.max_expansions is not None and self.expanded >= self.max_expansions:
            raise _Cut

    def run(self, root: _Node) -> _Node | None:
        counter = itertools.count()
        open_: list[tuple[int, int, int, _Node]] = []
        heapq.heappush(open_, (root.cost, len(root.conflicts), next(counter), root))
        while open_:
            node = heapq.heappop(open_)[3]
            while True:  # a bypass changes the node in place: split it again
                self.check()
                if not node.conflicts:
                    return node
                k, kind = self.choose(node)
                kids = []
                bypassed = False
                for side in (0, 1):
                    kid = self.child(node, k, side)
                    if kid is None:
                        continue
                    if (
                        self.options.bypass
                        and kind < 2
                        and kid.cost == node.cost
                        and len(kid.conflicts) < len(node.conflicts)
                    ):
                        node.paths, node.arrivals = kid.paths, kid.arrivals
                        node.conflicts = kid.conflicts
                        bypassed = True
                        break
                    kids.append(kid)
                if bypassed:
                    continue
                for kid in kids:
                    heapq.heappush(open_, (kid.cost, len(kid.conflicts), next(counter), kid))
                break
        return None


def _stuck_agents(search: _Search) -> dict[int, tuple[IntArray, int]]:
    """Plan every agent alone; those with no path stay on their starts, until none is new."""
    p = search.problem
    solo: dict[int, tuple[IntArray, int]] = {}
    while True:
        solo.clear()
        newly = []
        for i in search.agents:
            found = search.plan(i, frozenset())
            if found is None:
                newly.append(i)
            else:
                solo[i] = found
        if not newly:
            return solo
        for i in newly:
            search.base.reserve_stay(p.starts[i], p.t0)
            search.agents.remove(i)


def cbs(
    problem: MultiProblem,
    *,
    deadline: float | None = None,
    max_expansions: int | None = None,
    options: CbsOptions | None = None,
) -> MultiOutcome:
    """The plan with the least sum of arrival times (status ``time_limit`` when cut)."""
    began = time.perf_counter()
    n = len(problem.starts)
    search = _Search(
        problem,
        list(range(n)),
        problem.reserved.copy(),
        deadline,
        max_expansions,
        options or CbsOptions(),
    )
    plans = [AgentPlan("no_path", [s], None) for s in problem.starts]
    cut = False
    try:
        solo = _stuck_agents(search)
        root = _Node(0, [np.array([s], np.int64) for s in problem.starts], [0] * n, [], None)
        for i, (path, arrival) in solo.items():
            root.paths[i], root.arrivals[i] = path, arrival
        root.cost = sum(root.arrivals[i] for i in solo)
        root.conflicts = _all_conflicts(search, root)
        found = search.run(root)
        if found is not None:
            for i in search.agents:
                plans[i] = AgentPlan("reached", found.paths[i].tolist(), found.arrivals[i])
    except _Cut:
        cut = True
        plans = [
            AgentPlan("no_path" if i not in search.agents else "time_limit", [s], None)
            for i, s in enumerate(problem.starts)
        ]
    stats = {
        "planning_ms": (time.perf_counter() - began) * 1000.0,
        "nodes": float(search.nodes),
        "mdds": float(len(search.mdds)),
    }
    return outcome_of(problem, plans, search.expanded, stats, cut=cut)


def _all_conflicts(search: _Search, node: _Node) -> list[Conflict[int]]:
    out: list[Conflict[int]] = []
    agents = search.agents
    for x, a in enumerate(agents):
        out.extend(
            track_conflicts(a, node.paths[a], agents[x + 1 :], node.paths, search.problem.stay)
        )
    return out

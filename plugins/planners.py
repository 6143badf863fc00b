"""Built-in planners (SPEC section 5): the paper's adaptive method and the two exact planners.

Each is a ``caplan.planners`` plugin like any third party's, built on the searches a
``Situation`` offers. The engine knows none of them by name.
"""

from __future__ import annotations

from typing import cast

import numpy as np
import numpy.typing as npt

from caplan.errors import PluginError
from caplan.margin import max_margin_search
from caplan.plugin import (
    PlannerPlugin,
    PlannerSetup,
    Proposal,
    Situation,
    StepDecision,
    StepPolicyPlugin,
    plugin_call,
    step_context,
    step_decision_problem,
)

__all__ = ["Adaptive", "ExactLength", "ExactTime", "MaxMargin"]

IntArray = npt.NDArray[np.int64]


class Adaptive(PlannerPlugin):
    name = "adaptive"
    description = (
        "The paper's method: A* on the map predicted Ts steps ahead, execute Ts moves, replan "
        "(Ts from planner.step_policy)."
    )
    cost = "length"

    def setup(self, setup: PlannerSetup) -> None:
        self.policy: StepPolicyPlugin = setup.step_policy()

    def propose(self, situation: Situation) -> Proposal:
        expanded = 0
        hint = situation.previous_plan
        if hint is None or len(hint) < 2:
            # No plan yet (or the goal moved): the robot's path is A* on the present map.
            first = situation.search_frozen(situation.time)
            expanded += first.expanded
            hint = first.path if first.path is not None else _straight(situation)
        steps, considered = self._choose(situation, hint)
        ts = max(1, min(steps, situation.max_time - situation.time))
        while True:
            out = situation.search_frozen(situation.time + ts)
            expanded += out.expanded
            if out.path is not None or ts == 1:
                break
            # Nothing is open on the map predicted that far ahead: predict less far.
            ts = max(1, ts // 2)
        return Proposal(
            out.path, ts, situation.time + ts, considered, expanded, out.time_cut, steps
        )

    def _choose(self, situation: Situation, path: IntArray) -> tuple[int, tuple[str, ...]]:
        with plugin_call(self.policy, "choose", field="planner.step_policy"):
            answer = self.policy.choose(step_context(situation, path))
        problem = step_decision_problem(answer, {o.id for o in situation.obstacles})
        if problem is not None:
            raise PluginError(
                f"step policy {self.policy.name!r}: {problem[1]}", field="planner.step_policy"
            )
        if isinstance(answer, StepDecision):
            return int(answer.steps), tuple(str(c) for c in answer.considered)
        return int(cast(int, answer)), ()


def _straight(situation: Situation) -> IntArray:
    return np.array([situation.position, situation.goal], dtype=np.int64)


class ExactTime(PlannerPlugin):
    name = "exact_time"
    description = "Earliest safe arrival with everything known: one search through time."
    cost = "steps"

    def propose(self, situation: Situation) -> Proposal:
        return Proposal.whole(situation.search_earliest(), situation)


class ExactLength(PlannerPlugin):
    name = "exact_length"
    description = "Least path length with everything known, waiting allowed: a label search."
    cost = "length"

    def propose(self, situation: Situation) -> Proposal:
        return Proposal.whole(situation.search_shortest(), situation)


class MaxMargin(PlannerPlugin):
    """SPEC section 9. Its field is the planning field T_q - m (robot.margin m), so the largest
    margin on it is the largest on T_q less m, and 'at least m' is 'at least 0' on it."""

    name = "max_margin"
    description = (
        "The path with the largest safety margin against everything known, then the earliest "
        "arrival with it (replans only at events)."
    )
    cost = "steps"

    def propose(self, situation: Situation) -> Proposal:
        found = max_margin_search(
            situation.field,
            situation.moves,
            situation.heuristic,
            situation.position,
            situation.goal,
            t0=situation.time,
            max_time=situation.max_time,
            deadline=situation.deadline,
            grid=situation.grid,
        )
        step = 0 if found.path is None else len(found.path) - 1
        return Proposal(
            found.path,
            step,
            situation.time + step,
            tuple(o.id for o in situation.obstacles),
            found.expanded,
            found.time_cut,
        )

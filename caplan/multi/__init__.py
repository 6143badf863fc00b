"""Many agents among spreading hazards (SPEC section 11): safe intervals, prioritized, CBS.

Everything here works on plain arrays: the known occupancy-time field T (shifted by the margin),
the shared ``caplan.search.Moves``, and each agent's start and goals. ``make_problem`` checks the
agents and builds a ``MultiProblem``; ``prioritized`` and ``cbs`` answer a ``MultiOutcome``.
"""

from caplan.io.mapf import MapfAgent, MapfScenario, read_mapf_scen
from caplan.multi.cbs import CbsOptions, cbs
from caplan.multi.conflicts import Conflict, Track, find_conflicts
from caplan.multi.prioritized import Order, planning_order, prioritized
from caplan.multi.problem import AgentPlan, MultiOutcome, MultiProblem, make_problem
from caplan.multi.reservations import Reservations
from caplan.multi.sipp import SippResult, sipp

__all__ = [
    "AgentPlan",
    "CbsOptions",
    "Conflict",
    "MapfAgent",
    "MapfScenario",
    "MultiOutcome",
    "MultiProblem",
    "Order",
    "Reservations",
    "SippResult",
    "Track",
    "cbs",
    "find_conflicts",
    "make_problem",
    "planning_order",
    "prioritized",
    "read_mapf_scen",
    "sipp",
]

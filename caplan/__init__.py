"""caplan: safe, short robot paths on grids where obstacles spread over time.

>>> import caplan
>>> result = caplan.plan({"grid": {"walls": ["....", "....", "...."]},
...                       "start": [0, 0], "goal": [3, 2]})
>>> result.status, result.arrival_time
('reached', 3)
"""

from caplan.core import occupancy_times, plan, predict, prepare, warm_up
from caplan.errors import (
    BrokenPluginError,
    CaplanError,
    LimitExceeded,
    PlanningTimeout,
    PluginError,
    ScenarioError,
    UnknownPluginError,
)
from caplan.limits import InputLimits
from caplan.result import Result
from caplan.scenario import Scenario, load_scenario

__version__ = "0.1.0"

__all__ = [
    "BrokenPluginError",
    "CaplanError",
    "InputLimits",
    "LimitExceeded",
    "PlanningTimeout",
    "PluginError",
    "Result",
    "Scenario",
    "ScenarioError",
    "UnknownPluginError",
    "__version__",
    "load_scenario",
    "occupancy_times",
    "plan",
    "predict",
    "prepare",
    "warm_up",
]

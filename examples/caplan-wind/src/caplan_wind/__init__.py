"""caplan-wind: a downwind-biased spread neighbourhood (``wind``), a ``cautious`` step policy and
a ``lookahead`` planner.

Both reach caplan through entry points (see ``pyproject.toml``); nothing here is imported by
caplan by name.
"""

from caplan_wind.cautious import Cautious
from caplan_wind.lookahead import LookAhead
from caplan_wind.wind import Wind, wind_offsets

__all__ = ["Cautious", "LookAhead", "Wind", "wind_offsets"]
__version__ = "0.1.0"

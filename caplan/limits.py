"""Size limits on inputs. The service sets them from its settings; the library has defaults."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["InputLimits"]


@dataclass(frozen=True)
class InputLimits:
    max_cells: int = 4_000_000
    max_obstacles: int = 1_000
    max_events: int = 1_000
    max_hazards: int = 16
    max_time: int = 1_000_000
    max_members: int = 100  # ensemble members K (each is a field of the grid's size)
    max_agents: int = 1_000  # agents in one scenario (SPEC 11)

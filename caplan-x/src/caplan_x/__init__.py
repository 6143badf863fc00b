"""caplan-x: the caplan planner plugin `x`."""

from caplan_x.plugin import X

__all__ = ["X"]

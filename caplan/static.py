"""Shortest paths on a static map (``StaticMap``): the search layer's face for MovingAI queries.

The code lives in ``caplan.search.static``; this module is the public path users import.
"""

from caplan.search.static import StaticMap, StaticPath, moore_moves, shortest_path

__all__ = ["StaticMap", "StaticPath", "moore_moves", "shortest_path"]

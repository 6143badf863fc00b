"""The search layer: moves, the padded grid, the A* / JPS / label searches and their kernels.

``search_cells`` and ``search_labels`` are the searches every planner stands on (see
``caplan.search.cells``); ``padded_grid`` builds the form of the field they read, once per
version of the field. The compiled kernels (``astar``, ``jps``; ``compact``, the static map's)
are private to this package.
"""

from caplan.search.cells import (
    KERNEL_NORMS,
    KernelHeuristic,
    SearchOutcome,
    search_cells,
    search_labels,
)
from caplan.search.moves import Moves, moore_moves
from caplan.search.padded import PaddedGrid, padded_grid

__all__ = [
    "KERNEL_NORMS",
    "KernelHeuristic",
    "Moves",
    "PaddedGrid",
    "SearchOutcome",
    "moore_moves",
    "padded_grid",
    "search_cells",
    "search_labels",
]

"""The outline of a set of cells, as line segments along cell edges (no smoothing).

Cell ``(x, y)`` covers ``[x - 0.5, x + 0.5] x [y - 0.5, y + 0.5]`` in drawing coordinates, so a
cell's centre is at ``(x, y)``, as in ``imshow`` with its default extent.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["Segment", "mask_outline"]

Segment = tuple[tuple[float, float], tuple[float, float]]
BoolGrid = npt.NDArray[np.bool_]


def _runs(flags: npt.NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Half-open index runs ``[a, b)`` where ``flags`` is True."""
    padded = np.concatenate([[False], flags, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def mask_outline(mask: BoolGrid) -> list[Segment]:
    """Segments between cells inside ``mask`` and cells outside it (or off the grid)."""
    inside = np.pad(np.asarray(mask, dtype=np.bool_), 1)
    segments: list[Segment] = []
    # Horizontal edges: between row y-1 and row y, at height y - 0.5.
    horizontal = inside[1:, 1:-1] != inside[:-1, 1:-1]
    for y, row in enumerate(horizontal):
        for a, b in _runs(row):
            segments.append(((a - 0.5, y - 0.5), (b - 0.5, y - 0.5)))
    vertical = inside[1:-1, 1:] != inside[1:-1, :-1]
    for x, col in enumerate(vertical.T):
        for a, b in _runs(col):
            segments.append(((x - 0.5, a - 0.5), (x - 0.5, b - 0.5)))
    return segments

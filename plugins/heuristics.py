"""Built-in heuristics: distance estimates on the grid (all of them norms, so subadditive)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from caplan.plugin import HeuristicPlugin, KernelForm

__all__ = ["Chebyshev", "Euclidean", "Manhattan", "Octile", "Zero"]

FloatArray = npt.NDArray[np.float64]

_DIAGONAL_EXTRA = math.sqrt(2.0) - 2.0


class Octile(HeuristicPlugin):
    name = "octile"
    description = "Exact length on an open 8-connected grid: max + (sqrt2 - 1) * min."

    def kernel_form(self) -> KernelForm:
        return KernelForm("octile")

    def estimate(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        return dx + dy + _DIAGONAL_EXTRA * np.minimum(dx, dy)


class Euclidean(HeuristicPlugin):
    name = "euclidean"
    description = "Straight-line distance; admissible for length with any moves."

    def kernel_form(self) -> KernelForm:
        return KernelForm("euclidean")

    def estimate(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        return np.hypot(dx, dy)


class Chebyshev(HeuristicPlugin):
    name = "chebyshev"
    description = "max(|dx|, |dy|): exact steps on an open 8-connected grid."

    def kernel_form(self) -> KernelForm:
        return KernelForm("chebyshev")

    def estimate(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        return np.maximum(dx, dy)


class Manhattan(HeuristicPlugin):
    name = "manhattan"
    description = "|dx| + |dy|: exact on an open 4-connected grid, length or steps."

    def kernel_form(self) -> KernelForm:
        return KernelForm("manhattan")

    def estimate(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        return dx + dy


class Zero(HeuristicPlugin):
    name = "zero"
    description = "No estimate: A* becomes Dijkstra; always admissible."

    def kernel_form(self) -> KernelForm:
        return KernelForm("zero")

    def estimate(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        return np.zeros_like(dx, dtype=np.float64)

"""Random small worlds for the multi-agent tests: walls, a random field T, reservations."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st
from multi_brute import Booked

from caplan.field import NEVER
from caplan.multi.space import Space, make_space
from caplan.search import Moves

__all__ = ["MOVE_SETS", "World", "moves_named", "worlds"]

_UNIT4 = [(1, 0), (-1, 0), (0, 1), (0, -1)]
_DIAG = [(1, 1), (1, -1), (-1, 1), (-1, -1)]
MOVE_SETS = ("4", "8", "8cut", "knight")


def moves_named(name: str) -> Moves:
    """4-connected, 8 without corner cutting, 8 with it, or 4 plus two long knight moves."""
    offsets = _UNIT4 + _DIAG if name.startswith("8") else list(_UNIT4)
    if name == "knight":
        offsets += [(2, 1), (-1, -2)]
    arr = np.array(offsets, dtype=np.int64)
    unit_diag = (np.abs(arr[:, 0]) == 1) & (np.abs(arr[:, 1]) == 1)
    return Moves(
        dx=arr[:, 0].copy(),
        dy=arr[:, 1].copy(),
        length=np.hypot(arr[:, 0], arr[:, 1]).astype(np.float64),
        check_corners=unit_diag & (name == "8"),
    )


@dataclass
class World:
    space: Space
    field: np.ndarray
    booked: Booked

    def cells(self) -> list[int]:
        h, w = self.field.shape
        return [self.space.flat((x, y)) for y in range(h) for x in range(w)]


@st.composite
def worlds(
    draw: st.DrawFn,
    max_side: int = 6,
    max_t: int = 12,
    reservations: bool = True,
    moves: str | None = None,
) -> World:
    w = draw(st.integers(1, max_side))
    h = draw(st.integers(1, max_side))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    wall_p = draw(st.sampled_from([0.0, 0.15, 0.3]))
    hazard_p = draw(st.sampled_from([0.0, 0.3, 0.7]))
    field = np.full((h, w), NEVER, dtype=np.int64)
    hazard = rng.random((h, w)) < hazard_p
    field[hazard] = rng.integers(1, max_t + 1, size=int(hazard.sum()))
    field[rng.random((h, w)) < wall_p] = 0
    space = make_space(field, moves_named(moves or draw(st.sampled_from(MOVE_SETS))))
    booked = Booked()
    if reservations:
        cells = [space.flat((x, y)) for y in range(h) for x in range(w)]
        for _ in range(draw(st.integers(0, 3 * w * h))):
            booked.vertices.add((int(rng.choice(cells)), int(rng.integers(0, max_t + 2))))
        for _ in range(draw(st.integers(0, w * h))):
            a = int(rng.choice(cells))
            b = a + int(rng.choice(space.steps))
            booked.edges.add((a, b, int(rng.integers(0, max_t + 2))))
        for _ in range(draw(st.integers(0, 2))):
            booked.stays[int(rng.choice(cells))] = int(rng.integers(0, max_t + 2))
    return World(space, field, booked)

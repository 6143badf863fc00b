"""ObstacleView's derived numbers (centroid, seed radius, ring reach) take shortcuts for
single-cell seeds and shared offsets; they must equal the plain computation on any seed."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from caplan.plugin import ObstacleView

cells = st.tuples(st.integers(0, 300), st.integers(0, 300))
offsets = st.lists(
    st.tuples(st.integers(-4, 4), st.integers(-4, 4)).filter(lambda o: o != (0, 0)),
    min_size=1,
    max_size=8,
)


@settings(max_examples=80, deadline=None)
@given(seed=st.lists(cells, min_size=1, max_size=5), moves=offsets, share=st.booleans())
def test_derived_numbers_equal_the_plain_computation(
    seed: list[tuple[int, int]], moves: list[tuple[int, int]], share: bool
) -> None:
    seed_arr = np.array(seed, dtype=np.int64)
    offs = np.array(moves, dtype=np.int64)
    if share:  # a second view on the same offsets array hits the cached reach
        ObstacleView("other", seed_arr[:1], Fraction(1), offs, 0, None)
    view = ObstacleView("o", seed_arr, Fraction(1, 3), offs, 0, None)
    pts = seed_arr.astype(np.float64)
    cx, cy = pts[:, 0].mean(), pts[:, 1].mean()
    assert view.centroid == (float(cx), float(cy))
    assert view.seed_radius == float(np.max(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy)))
    assert view.ring_reach == float(np.max(np.hypot(offs[:, 0], offs[:, 1])))


def test_a_changed_offsets_array_is_not_taken_for_the_cached_one() -> None:
    first = np.array([[1, 0]], dtype=np.int64)
    assert ObstacleView("a", first, Fraction(1), first, 0, None).ring_reach == 1.0
    other = np.array([[3, 4]], dtype=np.int64)  # a new array: its own reach
    assert ObstacleView("b", first, Fraction(1), other, 0, None).ring_reach == 5.0

"""``trace_labels`` (compiled) follows label parents as the plain loop it replaced did."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from caplan.search.astar import trace_labels


@st.composite
def label_trees(draw: st.DrawFn) -> tuple[list[int], list[int], int, int, int]:
    """Labels whose parents come earlier (as the search makes them), the root's being -1."""
    n = draw(st.integers(1, 60))
    pad = draw(st.integers(1, 3))
    pwidth = draw(st.integers(2 * pad + 1, 40))
    cells = draw(st.lists(st.integers(0, pwidth * 40 - 1), min_size=n, max_size=n))
    parents = [-1] + [draw(st.integers(0, i - 1)) for i in range(1, n)]
    return cells, parents, draw(st.integers(0, n - 1)), pwidth, pad


def plain_chain(
    cells: list[int], parents: list[int], last: int, pwidth: int, pad: int
) -> np.ndarray:
    chain = []
    lab = last
    while lab >= 0:
        chain.append(cells[lab])
        lab = parents[lab]
    flat = np.asarray(chain[::-1], dtype=np.int64)
    return np.stack([flat % pwidth - pad, flat // pwidth - pad], axis=1)


@settings(max_examples=2000)
@given(tree=label_trees())
def test_trace_labels_is_the_plain_chain(tree: tuple[list[int], list[int], int, int, int]) -> None:
    cells, parents, last, pwidth, pad = tree
    got = trace_labels(
        np.asarray(cells, dtype=np.int64), np.asarray(parents, dtype=np.int64), last, pwidth, pad
    )
    assert got.dtype == np.int64
    assert np.array_equal(got, plain_chain(cells, parents, last, pwidth, pad))

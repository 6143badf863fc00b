"""The walls check's fast path (one pass over all rows) against a plain per-row scan.

Valid rows must pass; any bad row must raise the error the row-by-row scan names: the first row
of the wrong length or with a foreign character, its column and the character.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from caplan.errors import ScenarioError
from caplan.scenario import load_scenario

GRID = ".GS@OTW"


def scan_error(rows: list[str]) -> str | None:
    """The first problem a reader going row by row, character by character, would name."""
    width = len(rows[0])
    for y, row in enumerate(rows):
        if len(row) != width:
            return f"row {y} has {len(row)} characters, expected {width} like row 0"
        for x, ch in enumerate(row):
            if ch not in GRID:
                return f"row {y}, column {x}: character '{ch}'"
    return None


rows_strategy = st.lists(
    st.text(alphabet=st.sampled_from(GRID + "x é\t#"), min_size=1, max_size=8),
    min_size=1,
    max_size=6,
)


def scenario(rows: list[str]) -> dict[str, object]:
    return {"grid": {"walls": rows}, "start": [0, 0], "goal": [0, 0]}


@settings(max_examples=300, deadline=None)
@given(rows_strategy, st.booleans())
def test_walls_check_names_what_a_row_scan_names(rows: list[str], same_width: bool) -> None:
    if same_width:
        width = len(rows[0])
        rows = [(row * width)[:width] for row in rows]
    rows[0] = "." + rows[0][1:]  # the start and goal cell, free
    want = scan_error(rows)
    if want is None:
        assert load_scenario(scenario(rows)).grid.walls == rows
        return
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario(rows))
    assert want in str(err.value)
    assert "walls" in str(err.value)


def test_a_big_valid_grid_passes() -> None:
    rows = ["." * 1000] * 1000
    assert load_scenario(scenario(rows)).grid.walls == rows

"""``api.serialize.model_json`` writes long results in pieces: the bytes of ``model_dump_json``.

The twin is pydantic's own ``model_dump_json``. ``BLOCK`` is made tiny so that every list of
more than two items goes the piecewise way, for results, fleets, intervals' ``plans`` dicts and
floats that JSON cannot hold (written as null either way).
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from api import serialize
from caplan.result import AgentResult, Interval, Result, Stats, Verified

cells = st.lists(st.tuples(st.integers(-3, 10**6), st.integers(-3, 10**6)), max_size=9)
floats = st.floats(allow_nan=True, allow_infinity=True)
ids = st.text(max_size=4)

intervals = st.builds(
    Interval,
    start_time=st.integers(0, 99),
    step=st.integers(1, 9),
    policy_step=st.none() | st.integers(1, 9),
    horizon=st.integers(0, 99),
    plan=cells,
    executed=st.integers(0, 9),
    obstacles_considered=st.lists(ids, max_size=3),
    expanded=st.integers(0, 10**9),
    plans=st.none() | st.dictionaries(ids, cells, max_size=3),
    margin=st.none() | st.integers(-5, 5),
)
verdicts = st.builds(
    Verified,
    collision_free=st.booleans(),
    min_margin=st.none() | st.integers(-5, 5),
    survival=st.none() | floats,
)
agents = st.builds(
    AgentResult,
    id=ids,
    status=st.sampled_from(["reached", "no_path", "collision", "time_limit"]),
    arrival_time=st.none() | st.integers(0, 99),
    path_length=floats,
    trajectory=cells,
    goal=st.none() | st.tuples(st.integers(0, 9), st.integers(0, 9)),
    verified=st.none() | verdicts,
)
results = st.builds(
    Result,
    status=st.sampled_from(["reached", "no_path", "collision", "time_limit"]),
    arrival_time=st.none() | st.integers(0, 99),
    path_length=floats,
    trajectory=cells,
    intervals=st.lists(intervals, max_size=4),
    verified=verdicts,
    stats=st.builds(
        Stats, planning_ms=floats, expanded=st.integers(0, 9), replans=st.integers(0, 9)
    ),
    planner=ids,
    message=st.none() | st.text(max_size=8),
    agents=st.none() | st.lists(agents, max_size=3),
)


@pytest.fixture
def tiny_blocks(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setattr(serialize, "BLOCK", 2)
    yield


@settings(max_examples=1500, deadline=None)
@given(result=results)
def test_pieces_are_the_bytes_of_model_dump_json(result: Result) -> None:
    expected = result.model_dump_json().encode()
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(serialize, "BLOCK", 2)
        assert serialize.model_json(result) == expected
    assert serialize.model_json(result) == expected  # the default: in one piece when short


def test_a_long_plan_is_written_in_pieces(tiny_blocks: None) -> None:
    interval = Interval(
        start_time=0,
        step=1,
        horizon=0,
        plan=[(i, i) for i in range(7)],
        executed=1,
        obstacles_considered=[],
        expanded=3,
    )
    pieces = list(serialize._value_pieces(interval))
    assert len(pieces) > 4  # not one call
    assert b"".join(pieces) == interval.model_dump_json().encode()


def test_no_piece_of_a_long_result_holds_more_than_a_block() -> None:
    """The reason for the pieces: each is one serializer call holding the GIL, so none may
    hold more than ``BLOCK`` cells of a 10^6-cell trajectory (one call held it 0.2-0.8 s)."""
    path = [(i % 2000, i // 2000) for i in range(1_000_000)]
    result = Result.model_construct(
        status="reached",
        arrival_time=len(path) - 1,
        path_length=1.0,
        trajectory=path,
        intervals=[],
        verified=Verified(collision_free=True),
        stats=Stats(planning_ms=0.0, expanded=0, replans=0),
    )
    pieces = list(serialize._value_pieces(result))
    assert b"".join(pieces) == result.model_dump_json().encode()
    assert max(len(p) for p in pieces) <= serialize.BLOCK * len(b"[1999,499],")

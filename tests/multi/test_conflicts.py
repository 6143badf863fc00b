"""Conflicts of a set of tracks: the time sweep against a pair-by-pair, step-by-step check."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from caplan.multi.conflicts import Conflict, Track, find_conflicts, pair_conflicts


def _naive(tracks: list[Track[int]]) -> set[tuple[int, tuple[int, int], str]]:
    out = set()
    last = max(tr.end_time for tr in tracks) + 2
    for a in range(len(tracks)):
        for b in range(a + 1, len(tracks)):
            met_on = None  # the cell they stood on together at t - 1
            for t in range(last):
                pa, pb = tracks[a].at(t), tracks[b].at(t)
                meeting = pa if pa is not None and pa == pb else None
                if meeting is not None and meeting != met_on:
                    out.add((t, (a, b), "cell"))
                met_on = meeting
                na, nb = tracks[a].at(t + 1), tracks[b].at(t + 1)
                if None not in (pa, pb, na, nb) and pa != pb and na == pb and nb == pa:
                    out.add((t, (a, b), "edge"))
    return out


def _kinds(found: list[Conflict[int]]) -> set[tuple[int, tuple[int, int], str]]:
    return {(k.time, k.agents, "cell" if k.cell is not None else "edge") for k in found}


tracks_st = st.lists(
    st.builds(
        Track,
        st.lists(st.integers(0, 4), min_size=1, max_size=7),
        st.integers(0, 2),
        st.booleans(),
    ),
    min_size=1,
    max_size=4,
)


@settings(max_examples=800, deadline=None)
@given(tracks=tracks_st)
def test_sweep_equals_naive(tracks: list[Track[int]]) -> None:
    found = find_conflicts(tracks)
    assert _kinds(found) == _naive(tracks)
    assert len(found) == len(_kinds(found))
    pairwise = [
        k
        for a in range(len(tracks))
        for b in range(a + 1, len(tracks))
        for k in pair_conflicts(a, tracks[a], b, tracks[b])
    ]
    assert _kinds(pairwise) == _naive(tracks)


def test_swap_and_leave() -> None:
    swap = [Track([0, 1], 0, False), Track([1, 0], 0, False)]
    (k,) = find_conflicts(swap)
    assert k.edge == (0, 1) and k.time == 0 and k.agents == (0, 1)
    # agent 0 leaves through cell 1 at t = 1; agent 1 steps on it at t = 2: no conflict
    gone = [Track([0, 1], 0, False), Track([2, 2, 1], 0, False)]
    assert find_conflicts(gone) == []
    # ... but with stay, agent 0 is still there
    parked = [Track([0, 1], 0, True), Track([2, 2, 1], 0, False)]
    assert [(k.time, k.cell) for k in find_conflicts(parked)] == [(2, 1)]

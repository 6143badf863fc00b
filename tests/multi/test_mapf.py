"""MAPF .scen files: the first k rows, and bad files named with their line."""

from __future__ import annotations

from pathlib import Path

import pytest

from caplan.errors import ScenarioError
from caplan.io.mapf import read_mapf_scen

DATA = Path(__file__).resolve().parents[2] / "data" / "movingai"


def test_first_rows_of_a_benchmark_file() -> None:
    scen = read_mapf_scen(DATA / "random-32-32-20-random-1.scen", 3)
    assert len(scen.agents) == 3
    assert scen.map_path == DATA / "random-32-32-20.map" and scen.map_path.exists()
    first = (DATA / "random-32-32-20-random-1.scen").read_text().splitlines()[1].split("\t")
    assert scen.agents[0].start == (int(first[4]), int(first[5]))
    assert scen.agents[0].goal == (int(first[6]), int(first[7]))
    assert len(read_mapf_scen(DATA / "empty-16-16-random-1.scen").agents) == 128


@pytest.mark.parametrize(
    ("text", "field", "words"),
    [
        ("", "mapf_scen", "version"),
        ("version 1\n1\tm.map\t4\t4\t0\t0\t9\t0\t3\n", "mapf_scen", "gx = 9"),
        ("version 1\n1\tm.map\t4\t4\t0\t0\n", "mapf_scen", "9 columns"),
        ("version 1\n1\tm.map\t4\t4\t0\t0\tx\t0\t3\n", "mapf_scen", "integers"),
        ("version 1\n1\tm.map\t4\t4\t0\t0\t1\t0\t1\n", "agents", "fewer than the 2"),
    ],
)
def test_bad_files_say_where(tmp_path: Path, text: str, field: str, words: str) -> None:
    path = tmp_path / "bad.scen"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        read_mapf_scen(path, 2)
    assert info.value.field == field and words in info.value.message

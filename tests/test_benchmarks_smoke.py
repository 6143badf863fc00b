"""The benchmark suite runs end to end on tiny cases (so it cannot rot); no timing is asserted."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:  # plain `pytest` puts tests/ on the path, not the repository
    sys.path.insert(0, str(REPO))

from benchmarks.__main__ import main  # noqa: E402


def test_smoke_run_writes_results_and_every_answer_agrees(tmp_path: Path) -> None:
    code = main(["--smoke", "--out", str(tmp_path)])
    latest = json.loads((tmp_path / "latest.json").read_text())
    problems = [p for s in latest["sections"].values() for p in s["problems"]]
    assert problems == []
    assert code == 0
    assert set(latest["sections"]) == {
        "static",
        "fronts",
        "paper",
        "growth",
        "field",
        "startup",
        "agents",
    }
    for name in latest["sections"]:
        assert json.loads((tmp_path / f"{name}.json").read_text())["rows"]
    text = (tmp_path / "latest.md").read_text()
    assert "## Static queries" in text and "## Field growth" in text
    assert "## Field with every rate different" in text and "## Start-up" in text
    paper = latest["sections"]["paper"]["rows"]
    assert {r["planner"] for r in paper} == {"adaptive", "exact_time", "exact_length"}
    assert all(r["collision_free"] for r in paper)
    for row in latest["sections"]["fronts"]["rows"]:
        assert row["status"] == "reached"
        if row["w9"] is not None:  # the bench extra is installed: same earliest arrival
            assert row["w9"]["arrival"] == row["arrival"]


def test_unknown_section_is_refused() -> None:
    with pytest.raises(SystemExit):
        main(["--only", "nonsense"])

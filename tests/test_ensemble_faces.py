"""Ensembles and margins through the faces: Python predict, the CLI (predict --probability,
--hazard ... --ensemble, caplan ensemble), the max_margin planner listed as a plugin."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import caplan
from caplan.cli import main
from caplan.ensemble import sample

REPO = Path(__file__).resolve().parent.parent
FARSITE = REPO / "data" / "farsite"
NORTH = FARSITE / "flatland_centerIgnit_3mph0deg7hr_atmRAWS_ArrivalTime.asc"
SOUTH = FARSITE / "flatland_centerIgnit_3mph180deg7hr_atmRAWS_ArrivalTime.asc"
CROSSING = REPO / "examples" / "maps" / "flatland-crossing.json"

TWO: dict[str, Any] = {
    "grid": {"walls": ["....."] * 3},
    "start": [0, 0],
    "goal": [4, 2],
    "ensemble": 4,
    "obstacles": [{"cells": [[4, 0]], "rate": 1, "appears_at": [1, 2, 3, 50]}],
}


def test_predict_probability() -> None:
    chance = caplan.predict(TWO, 2, probability=True)
    assert chance.dtype == np.float64 and chance.shape == (3, 5)
    assert chance[0, 4] == 0.5  # members 0 and 1 have it by t = 2
    assert chance[0, 3] == 0.25  # member 0 only (one ring by t = 2)
    assert chance[2, 0] == 0.0
    one = caplan.predict({**TWO, "ensemble": 1, "obstacles": [{"cells": [[4, 0]], "rate": 1}]}, 0,
                         probability=True)  # fmt: skip
    assert set(np.unique(one)) == {0.0, 1.0}


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> Any:
    code = main([*args])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


def test_cli_predict_probability(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "two.json"
    path.write_text(json.dumps(TWO))
    got = run_cli(capsys, "predict", str(path), "--at", "2", "--probability")
    assert got["time"] == 2
    assert np.array_equal(np.array(got["probability"]), caplan.predict(TWO, 2, probability=True))


def test_cli_hazard_files_as_an_ensemble(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    flags = ["--hazard", str(NORTH), "--hazard", str(SOUTH), "--hazard-unit", "min"]
    res = run_cli(capsys, "plan", str(CROSSING), *flags, "--ensemble", "--per-step", "1")
    v = res["verified"]
    assert res["status"] == "reached" and v["members_safe"] == 2 and v["survival"] == 1.0
    chance = run_cli(capsys, "predict", str(CROSSING), *flags, "--ensemble", "--at", "200",
                     "--probability")  # fmt: skip
    values = {x for row in chance["probability"] for x in row}
    assert values <= {0.0, 0.5, 1.0} and 0.5 in values  # the winds disagree somewhere


def test_cli_ensemble_writes_the_sample(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ranged = {**TWO, "ensemble": 1, "obstacles": [
        {"cells": [[4, 0]], "rate": 1, "uncertain": {"rate": 0.5, "appears_at": 2}}]}  # fmt: skip
    path = tmp_path / "ranged.json"
    path.write_text(json.dumps(ranged))
    out = tmp_path / "k.json"
    got = run_cli(capsys, "ensemble", str(path), "--members", "6", "--seed", "3", "-o", str(out))
    assert got == json.loads(out.read_text()) == sample(ranged, members=6, seed=3)
    assert main(["ensemble", str(path), "--members", "0"]) == 2
    assert "members" in capsys.readouterr().err


def test_max_margin_is_a_listed_plugin() -> None:
    res = caplan.plan({**TWO, "planner": {"name": "max_margin", "confidence": 0.25}})
    assert res.planner == "max_margin" and res.status == "reached"
    from caplan.registry import discover

    names = {(p.entry.group, p.entry.name) for p in discover().plugins}
    assert ("caplan.planners", "max_margin") in names

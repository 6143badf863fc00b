"""The service serialises results straight to bytes: the same bytes as pydantic's JSON text."""

from __future__ import annotations

import json

import caplan
from api import formats


def test_result_json_is_model_dump_json_as_bytes() -> None:
    scenario = {
        "grid": {"walls": ["....", ".@..", "...."]},
        "start": [0, 0],
        "goal": [3, 2],
        "obstacles": [{"cells": [[3, 0]], "rate": 0.5}],
    }
    result = caplan.plan(scenario)
    body = formats.result_json(result)
    assert isinstance(body, bytes)
    assert body == result.model_dump_json().encode()
    assert json.loads(body) == result.model_dump(mode="json")
    rendered, media = formats.render(result, formats.JSON, caplan.load_scenario(scenario).grid)
    assert rendered == body and media.startswith("application/json")

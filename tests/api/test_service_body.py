"""The body reader's JSON depth count and the packaged OpenAPI examples."""

from __future__ import annotations

import json

import pytest
from caplan.api.body import json_depth, parse_json
from caplan.api.examples import scenarios
from service_helpers import EXAMPLES_DIR

from caplan.errors import LimitExceeded


@pytest.mark.parametrize(
    ("text", "depth"),
    [
        ("1", 0),
        ('"[[[["', 0),
        ("[]", 1),
        ('{"a": [1, [2, {"b": "]]]}"}]]}', 4),
        ('{"a": "\\"[[[", "b": [[]]}', 3),
        ('["\\\\", [["\\\\\\"]"]]]', 3),
    ],
)
def test_json_depth_ignores_brackets_in_strings(text: str, depth: int) -> None:
    assert json_depth(text.encode()) == depth


def test_depth_limit() -> None:
    assert parse_json(b"[[[1]]]", max_depth=3) == [[[1]]]
    with pytest.raises(LimitExceeded, match="4 levels deep"):
        parse_json(b"[[[[1]]]]", max_depth=3)
    with pytest.raises(LimitExceeded):  # deeper than Python's own parser goes
        parse_json(b"[" * 100_000 + b"]" * 100_000, max_depth=32)


def test_packaged_examples_equal_the_repository_examples() -> None:
    repo = {p.stem: json.loads(p.read_text("utf-8")) for p in EXAMPLES_DIR.glob("*.json")}
    assert scenarios() == repo
    assert any(name.startswith("paper-") for name in repo)

"""The body reader's JSON depth count and the packaged OpenAPI examples."""

from __future__ import annotations

import json

import pytest
from caplan.api.body import json_depth, parse_json
from caplan.api.examples import scenarios
from hypothesis import given, settings
from hypothesis import strategies as st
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


_TRICKY = st.text(alphabet=st.sampled_from('[]{}"\\/ab\n\té'), max_size=8)
_JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | _TRICKY,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(_TRICKY, inner, max_size=4),
    max_leaves=30,
)


def _depth(value: object) -> int:
    """The plain definition: one more than the deepest member, for arrays and objects."""
    if isinstance(value, list):
        return 1 + max(map(_depth, value), default=0)
    if isinstance(value, dict):
        return 1 + max(map(_depth, value.values()), default=0)
    return 0


@settings(max_examples=1000, deadline=None)
@given(_JSON, st.booleans(), st.sampled_from([None, 1]))
def test_json_depth_is_the_nesting_of_the_parsed_value(
    value: object, ascii_only: bool, indent: int | None
) -> None:
    raw = json.dumps(value, ensure_ascii=ascii_only, indent=indent).encode()
    assert json_depth(raw) == _depth(value)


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

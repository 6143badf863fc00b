"""Results as JSON bytes, the same bytes as ``model.model_dump_json()``, in pieces when long.

pydantic's serializer holds the GIL through one call. A plan of 10^6 cells is a 10 MB answer, a
quarter of a second in one call, and every other request (and the event loop that times the
deadlines out) waited that long. A model with a list longer than ``BLOCK`` is therefore written
field by field, and its long lists ``BLOCK`` items per call; between calls the other threads run.
Each piece still comes from pydantic's serializer, so the bytes do not change.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from pydantic import BaseModel
from pydantic_core import to_json as _any_to_json

__all__ = ["BLOCK", "model_json", "to_json"]

BLOCK = 8192  # items per serializer call in a long list


def to_json(value: Any) -> bytes:
    """A piece of a model's JSON, written with model_dump_json's defaults (names, NaN as null)."""
    return _any_to_json(value, by_alias=False, inf_nan_mode="null")


def model_json(model: BaseModel) -> bytes:
    """``model.model_dump_json().encode()``, written in pieces when it holds a long list."""
    if not _has_long_list(model):
        return model.__pydantic_serializer__.to_json(model)
    return b"".join(_model_pieces(model))


def _has_long_list(value: Any) -> bool:
    """Whether ``value`` holds a list longer than ``BLOCK``, at any depth (a loop, not calls:
    it runs on every answer)."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, BaseModel):
            stack.extend(item.__dict__.values())
        elif isinstance(item, list):
            if len(item) > BLOCK:
                return True
            # Lists are of one kind of item: only a list of models (or containers) is looked into.
            if item and isinstance(item[0], _CONTAINERS):
                stack.extend(item)
        elif isinstance(item, dict):
            stack.extend(item.values())
    return False


_CONTAINERS = (BaseModel, list, dict)


def _model_pieces(model: BaseModel) -> Iterator[bytes]:
    serializer = model.__pydantic_serializer__
    yield b"{"
    first = True
    for name in type(model).model_fields:
        value = getattr(model, name)
        if _has_long_list(value):
            pieces: Iterator[bytes] = _value_pieces(value)
            key = to_json(name) + b":"  # model_dump_json writes field names, not aliases
        else:
            member = serializer.to_json(model, include={name})[1:-1]  # b'"name":value'
            if not member:  # a field the model excludes
                continue
            pieces, key = iter((member,)), b""
        if not first:
            yield b","
        first = False
        yield key
        yield from pieces
    yield b"}"


def _value_pieces(value: Any) -> Iterator[bytes]:
    """The JSON of a value that holds a long list."""
    if isinstance(value, BaseModel):
        yield from _model_pieces(value)
    elif isinstance(value, dict):
        yield b"{"
        for i, (key, item) in enumerate(value.items()):
            yield (b"," if i else b"") + to_json(key) + b":"
            yield from _value_pieces(item) if _has_long_list(item) else (to_json(item),)
        yield b"}"
    elif len(value) <= BLOCK:  # a short list of items that hold long lists (intervals)
        yield b"["
        for i, item in enumerate(value):
            yield b"," if i else b""
            yield from _value_pieces(item) if _has_long_list(item) else (to_json(item),)
        yield b"]"
    else:  # a long list (of cells): a block per call
        yield b"["
        for i in range(0, len(value), BLOCK):
            yield (b"," if i else b"") + to_json(value[i : i + BLOCK])[1:-1]
        yield b"]"

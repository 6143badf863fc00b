"""Results as JSON bytes, the same bytes as ``model.model_dump_json()``, in pieces when long.

pydantic's serializer holds the GIL through one call. A plan of 10^6 cells is a 10 MB answer, a
quarter of a second in one call, and every other request (and the event loop that times the
deadlines out) waited that long. A model with a list longer than ``BLOCK`` is therefore written
field by field, and its long lists ``BLOCK`` items per call; between calls the other threads run.
Each piece still comes from pydantic's serializer, so the bytes do not change.
"""

from __future__ import annotations

import operator
import types
import typing
from collections.abc import Callable, Iterator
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
    """Whether ``value`` holds a list longer than ``BLOCK``, at any depth.

    It runs on every answer, so it reads only the fields whose type can hold a list, and tests
    exact types: pydantic's ``isinstance(x, BaseModel)`` costs 0.4-0.7 us when ``x`` is not a
    model, as much as the rest of a step.
    """
    stack = [value]
    while stack:
        item = stack.pop()
        kind = type(item)
        if kind is list:
            if len(item) > BLOCK:
                return True
            # A list is of one kind of item: one of leaves (cells are tuples) is not looked into.
            if item and type(item[0]) not in _LEAVES:
                stack.extend(item)
        elif kind is dict:
            stack.extend(item.values())
        elif kind not in _LEAVES:
            read = _READERS[kind] if kind in _READERS else _reader_for(kind)
            if read is not None:  # a model
                stack.extend(read(item.__dict__))
    return False


_LEAVES = frozenset({int, float, str, bool, tuple, type(None)})


_Reader = Callable[[dict[str, Any]], tuple[Any, ...]]
_READERS: dict[type, _Reader | None] = {}


def _reader_for(kind: type) -> _Reader | None:
    """Reads, from a model's ``__dict__``, the fields whose declared type can hold a list (or
    a model, or a dict); None for a type that is not a model (nothing in it is looked into)."""
    if not issubclass(kind, BaseModel):
        _READERS[kind] = None
        return None
    fields = kind.model_fields.items()
    names = tuple(name for name, info in fields if _may_hold_list(info.annotation))
    read: _Reader
    if len(names) > 1:
        read = operator.itemgetter(*names)  # a tuple of the values, in C
    else:
        read = lambda values: tuple(values[name] for name in names)  # noqa: E731
    _READERS[kind] = read
    return read


def _may_hold_list(annotation: Any) -> bool:
    if annotation in _LEAVES:
        return False
    origin = typing.get_origin(annotation)
    if origin is typing.Literal:
        return False
    if origin in (tuple, typing.Union, types.UnionType):
        return any(_may_hold_list(arg) for arg in typing.get_args(annotation) if arg is not ...)
    return True  # lists, dicts, models, and anything not known to be a leaf


def _model_pieces(model: BaseModel) -> Iterator[bytes]:
    serializer = model.__pydantic_serializer__
    yield b"{"
    comma = b""
    for name in type(model).model_fields:
        value = getattr(model, name)
        if _has_long_list(value):
            yield comma + to_json(name) + b":"  # model_dump_json writes names, not aliases
            yield from _value_pieces(value)
        else:
            member = serializer.to_json(model, include={name})[1:-1]  # b'"name":value'
            if not member:  # a field the model excludes
                continue
            yield comma + member
        comma = b","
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

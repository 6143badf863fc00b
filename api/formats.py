"""Choosing the answer's format for ``POST /v1/plan``: ``?format=`` first, then ``Accept``.

JSON is built in. Other formats come from ``caplan.io.exports`` (``FORMATS``: name -> media type,
``export_result(result, fmt) -> str``) when that module is installed; it is imported lazily so
the service works without it. An ``Accept`` header that names nothing known falls back to JSON
(HTTP lets a server ignore it); an unknown ``?format=`` is a 422 naming the known ones.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from pydantic import BaseModel

from caplan.errors import ScenarioError
from caplan.result import Result
from caplan.scenario import Grid

from .serialize import model_json

__all__ = ["JSON", "available", "choose", "render", "result_json"]

JSON = "json"
_JSON_TYPE = "application/json"


def _exports() -> ModuleType | None:
    try:
        return importlib.import_module("caplan.io.exports")
    except ImportError:
        return None


def available() -> dict[str, str]:
    """Format name -> media type, JSON first."""
    formats = {JSON: _JSON_TYPE}
    module = _exports()
    if module is not None:
        for name, media in dict(getattr(module, "FORMATS", {})).items():
            formats.setdefault(str(name), str(media))
    return formats


def _accepted(accept: str) -> list[str]:
    """Media types of an Accept header, highest q first (ties keep their order)."""
    ranked: list[tuple[float, int, str]] = []
    for i, part in enumerate(accept.split(",")):
        media, *params = (p.strip() for p in part.split(";"))
        q = 1.0
        for param in params:
            key, _, value = param.partition("=")
            if key.strip() == "q":
                try:
                    q = float(value)
                except ValueError:
                    q = 0.0
        if media and q > 0:
            ranked.append((-q, i, media.lower()))
    return [media for _, _, media in sorted(ranked)]


def choose(fmt: str | None, accept: str | None) -> str:
    """The format name to answer in."""
    formats = available()
    if fmt is not None:
        if fmt not in formats:
            raise ScenarioError(
                f"unknown format {fmt!r}; expected one of {', '.join(formats)}",
                field="format",
                code="INVALID_REQUEST",
            )
        return fmt
    by_media: dict[str, str] = {}
    for name, media in formats.items():  # first name per media type: json, not ros-path
        by_media.setdefault(media.lower(), name)
    for media in _accepted(accept or ""):
        if media in by_media:
            return by_media[media]
        if media in {"*/*", "application/*"}:
            return JSON
    return JSON


def result_json(model: BaseModel) -> bytes:
    """A model as JSON bytes straight from pydantic's serializer (no dict, no str, no copy),
    in pieces when it holds long lists (``api.serialize``)."""
    return model_json(model)


def render(result: Result, fmt: str, grid: Grid) -> tuple[bytes, str]:
    """The body (bytes) and media type of ``result`` in ``fmt`` (a name ``choose`` returned).

    ``grid`` gives the exporters the frame (row 0 is north), as ``caplan plan --format`` does.
    """
    if fmt == JSON:
        return result_json(result), _JSON_TYPE
    module = _exports()
    if module is None:  # pragma: no cover - choose() only offers what is there
        raise ScenarioError(f"format {fmt!r} is not installed", field="format")
    georef = module.Georef.from_grid(grid) if hasattr(module, "Georef") else None
    text = module.export_result(result, fmt, georef=georef)
    return str(text).encode(), available()[fmt]

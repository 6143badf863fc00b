"""The paper's scenarios, shipped with the package as OpenAPI request examples.

``api/scenarios/*.json`` (package data ``caplan.api.scenarios``) are copies of the repository's
``examples/*.json`` (a test keeps them equal), so an installed service documents itself without
the source tree.
"""

from __future__ import annotations

import functools
import json
from importlib import resources
from typing import Any

__all__ = ["openapi_examples", "scenarios"]


@functools.cache
def scenarios() -> dict[str, dict[str, Any]]:
    """Example name (file stem) -> scenario, sorted by name."""
    folder = resources.files(__package__ or "caplan.api") / "scenarios"
    found: dict[str, dict[str, Any]] = {}
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".json"):
            found[entry.name.removesuffix(".json")] = json.loads(entry.read_text("utf-8"))
    return found


def openapi_examples(wrap: str | None = None, **extra: Any) -> dict[str, dict[str, Any]]:
    """The examples in OpenAPI's ``examples`` form; ``wrap`` nests each scenario under that key."""
    out: dict[str, dict[str, Any]] = {}
    for name, scenario in scenarios().items():
        value: dict[str, Any] = {wrap: scenario, **extra} if wrap else scenario
        out[name] = {
            "summary": str(scenario.get("name", name)),
            "description": str(scenario.get("description", "")),
            "value": value,
        }
    return out

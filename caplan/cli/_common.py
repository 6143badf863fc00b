"""Helpers shared by the subcommands: reading scenario files, writing JSON."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from caplan.errors import ScenarioError
from caplan.grid import read_movingai_map

__all__ = ["emit_json", "read_scenario_file"]


def read_json(path: str | Path, what: str = "scenario") -> Any:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"cannot read {what} file {path}: {exc.strerror or exc}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            f"{path} is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}"
        ) from None


def read_scenario_file(path: str | Path, map_path: str | None = None) -> dict[str, Any]:
    """A scenario dict from a JSON file; MovingAI maps (``--map`` or ``grid.movingai``) inlined.

    A relative ``grid.movingai`` path is read relative to the scenario file. Only the command
    line reads files named in a scenario; the service never does.
    """
    data = read_json(path)
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: a scenario is a JSON object, got {type(data).__name__}")
    grid = data.get("grid")
    if map_path is not None:
        data["grid"] = {"walls": read_movingai_map(map_path)}
    elif isinstance(grid, dict) and "movingai" in grid:
        ref = Path(str(grid["movingai"]))
        if not ref.is_absolute():
            ref = Path(path).parent / ref
        rest = {k: v for k, v in grid.items() if k != "movingai"}
        data["grid"] = {**rest, "walls": read_movingai_map(ref)}
    return data


def emit_json(payload: Any, out: str | None = None, *, indent: int | None = 2) -> None:
    """Print ``payload`` as JSON; also write it to ``out`` when given."""
    text = json.dumps(payload, indent=indent)
    if out:
        Path(out).write_text(text + "\n", encoding="utf-8")
    sys.stdout.write(text + "\n")

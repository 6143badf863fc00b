"""``caplan new-plugin NAME --kind heuristic|neighborhood|step_policy [--dir DIR]``.

Writes a ready plugin package: ``pyproject.toml`` with the entry point, the plugin module, a README,
an example scenario and tests that call caplan's contract check. Installed, it passes its own
tests at once; from there the author edits the one method that matters.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from string import Template

from caplan.errors import CaplanError
from caplan.plugin import API_VERSION, GROUPS

__all__ = [
    "CONTRACT_TESTS",
    "HELP",
    "HEURISTIC",
    "INIT",
    "KINDS",
    "NAME",
    "NEIGHBORHOOD",
    "PYPROJECT",
    "README",
    "STEP_POLICY",
    "TEST",
    "files",
    "register",
    "run",
    "scenario_text",
]

NAME = "new-plugin"
HELP = "write a ready-to-install plugin package (entry point, module, README, tests)"

_NAME_RE = re.compile(r"^[a-z][a-z0-9_]{0,39}$")


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "name",
        metavar="NAME",
        help="the plugin's name, as scenarios will write it (lowercase, digits, _)",
    )
    parser.add_argument(
        "--kind", required=True, choices=sorted(KINDS), help="which kind of plugin to write"
    )
    parser.add_argument(
        "--dir", default=".", help="where to create the package folder caplan-NAME (default: here)"
    )


PYPROJECT = """\
[build-system]
requires = ["setuptools>=61"]
build-backend = "setuptools.build_meta"

[project]
name = "$dist"
version = "0.1.0"
description = "$description"
readme = "README.md"
requires-python = ">=3.11"
dependencies = ["caplan>=0.1"]

[project.optional-dependencies]
test = ["pytest>=8"]

# The entry point is what makes caplan find the plugin: group, then name = "module:Class".
[project.entry-points."$group"]
$name = "$module.plugin:$cls"

[tool.setuptools.package-data]
$module = ["py.typed"]

[tool.pytest.ini_options]
testpaths = ["tests"]
filterwarnings = ["error"]

[tool.ruff]
line-length = 100

[tool.ruff.lint]
select = ["E", "F", "W", "I", "B", "UP", "N", "SIM", "RUF"]
isort.known-first-party = ["$module"]
"""

INIT = '''\
"""$dist: the caplan $kind plugin `$name`."""

from $module.plugin import $cls

__all__ = ["$cls"]
'''

README = """\
# $dist

A caplan $kind plugin, registered as `$name` in the entry-point group `$group`.

```bash
pip install "./$dist[test]"    # add -e while you work on it
python -m pytest $dist/tests   # the contract check, the entry point, a plan that uses it
caplan plugins | grep $name
caplan plan $dist/scenario.json
```

In a scenario: `$usage`.
Edit `src/$module/plugin.py`; the tests say whether it still keeps caplan's contract.
"""

HEURISTIC = '''\
"""The `$name` heuristic: an estimate of the planner's cost from a cell to the goal."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from caplan.plugin import HeuristicPlugin
from pydantic import BaseModel, ConfigDict, Field

FloatArray = npt.NDArray[np.float64]


class ${cls}Params(BaseModel):
    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [{"weight": 0.9}]})
    weight: float = Field(default=1.0, gt=0.0, le=1.0, description="scales the estimate down")


class $cls(HeuristicPlugin):
    name = "$name"
    description = "Chebyshev distance max(dx, dy) times `weight` (admissible for weight <= 1)."
    Params = ${cls}Params
    api_version = $api_version  # the caplan plugin API this was written against

    def estimate(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        # dx, dy: absolute column and row differences to the goal, float arrays of any shape.
        return self.params.weight * np.maximum(dx, dy)
'''

NEIGHBORHOOD = '''\
"""The `$name` neighbourhood: the offsets of one step of spread (and of robot moves)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from caplan.plugin import NeighborhoodPlugin
from pydantic import BaseModel, ConfigDict, Field

IntArray = npt.NDArray[np.int64]


class ${cls}Params(BaseModel):
    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [{"range": 2}]})
    range: int = Field(default=1, ge=1, le=16, description="arm length of the cross")


class $cls(NeighborhoodPlugin):
    name = "$name"
    description = "A plus-shaped step: up to `range` cells along a row or a column."
    Params = ${cls}Params
    api_version = $api_version  # the caplan plugin API this was written against

    def offsets(self) -> IntArray:
        # (n, 2) ints (dx, dy); never (0, 0), no repeats, the same at every call.
        k = np.arange(1, self.params.range + 1, dtype=np.int64)
        zero = np.zeros_like(k)
        dx = np.concatenate([k, -k, zero, zero])
        dy = np.concatenate([zero, zero, k, -k])
        return np.stack([dx, dy], axis=1)
'''

STEP_POLICY = '''\
"""The `$name` step policy: Ts, how far the adaptive planner looks ahead and moves."""

from __future__ import annotations

import math

from caplan.plugin import StepContext, StepDecision, StepPolicyPlugin
from pydantic import BaseModel, ConfigDict, Field


class ${cls}Params(BaseModel):
    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [{"max_steps": 8}]})
    max_steps: int = Field(default=10, ge=1, le=10_000, description="Ts never exceeds this")


class $cls(StepPolicyPlugin):
    name = "$name"
    description = "Ts = half the time the nearest obstacle needs to reach the robot, capped."
    Params = ${cls}Params
    api_version = $api_version  # the caplan plugin API this was written against

    def choose(self, ctx: StepContext) -> StepDecision:
        times = [float(self.params.max_steps)]
        for o in ctx.obstacles:
            since = max(ctx.time, o.appears_at)
            gap = max(0.0, math.dist(ctx.position, o.centroid) - o.radius(since))
            times.append(since - ctx.time + gap / float(o.rate) / 2.0)
        return StepDecision(max(1, math.floor(min(times))), tuple(o.id for o in ctx.obstacles))
'''

TEST = '''\
"""Tests of $dist: the contract check, the entry point, a plan with it."""

from __future__ import annotations

import json
from pathlib import Path
$extra_imports
import caplan
import pytest
from caplan.registry import discover
from caplan.testing import $check, example_params

from $module import $cls

SCENARIO = Path(__file__).resolve().parent.parent / "scenario.json"

$contract_test

def test_caplan_finds_it_through_its_entry_point() -> None:
    # Fails until the package is installed (pip install): that is what it checks.
    assert discover().get("$group", "$name") is $cls


def test_a_scenario_plans_with_it() -> None:
    result = caplan.plan(json.loads(SCENARIO.read_text()))
    assert result.status == "reached"
    assert result.verified.collision_free
'''

CONTRACT_TESTS = {
    "heuristic": """\
Cost = Literal["length", "steps"]
COSTS: tuple[Cost, ...] = ("length", "steps")


@pytest.mark.parametrize("robot", ["moore", "von_neumann"])
@pytest.mark.parametrize("cost", COSTS)
@pytest.mark.parametrize("params", example_params($cls))
def test_contract(params: dict[str, object], robot: str, cost: Cost) -> None:
    # Admissible (never overestimates) for these robots and costs, on random walled grids.
    check_heuristic($cls, params, robot=robot, cost=cost)
""",
    "neighborhood": """\
@pytest.mark.parametrize("params", example_params($cls))
def test_contract(params: dict[str, object]) -> None:
    check_neighborhood($cls, params)
""",
    "step_policy": """\
@pytest.mark.parametrize("params", example_params($cls))
def test_contract(params: dict[str, object]) -> None:
    check_step_policy($cls, params)
""",
}

_KIND_TEXT = {
    "heuristic": (
        HEURISTIC,
        "check_heuristic",
        '"planner": {"heuristic": {"name": "$name", "weight": 0.9}}',
    ),
    "neighborhood": (
        NEIGHBORHOOD,
        "check_neighborhood",
        '"obstacles": [{"cells": [[8, 6]], '
        '"rate": 0.25, "neighborhood": {"name": "$name", "range": 2}}]',
    ),
    "step_policy": (
        STEP_POLICY,
        "check_step_policy",
        '"planner": {"step_policy": {"name": "$name", "max_steps": 8}}',
    ),
}


# The kinds this command writes: every plugin group's kind that has a template above. The group
# comes from caplan.plugin.GROUPS (one declaration); a kind without a template is not offered.
KINDS: dict[str, str] = {
    base.kind: group for group, base in GROUPS.items() if base.kind in _KIND_TEXT
}


def scenario_text(kind: str, name: str) -> str:
    """An example scenario (JSON) that uses the new plugin."""
    walls = [
        "..............",
        "..............",
        "......@.......",
        "......@.......",
        "......@.......",
        "..............",
        "..............",
    ]
    fire: dict[str, object] = {"id": "fire", "cells": [[8, 6]], "rate": 0.25}
    planner: dict[str, object] = {"name": "adaptive"}
    if kind == "neighborhood":
        fire["neighborhood"] = {"name": name, "range": 2}
    elif kind == "heuristic":
        planner["heuristic"] = {"name": name, "weight": 0.9}
    else:
        planner["step_policy"] = {"name": name, "max_steps": 8}
    scenario = {
        "name": f"{name} example",
        "grid": {"walls": walls},
        "start": [1, 3],
        "goal": [12, 4],
        "obstacles": [fire],
        "planner": planner,
    }
    return json.dumps(scenario, indent=2) + "\n"


def files(name: str, kind: str) -> dict[str, str]:
    """Relative path -> text of every file of the package."""
    group = KINDS[kind]
    module_text, check, usage = _KIND_TEXT[kind]
    cls = "".join(part.capitalize() for part in name.split("_") if part) or "Plugin"
    dist = "caplan-" + name.replace("_", "-")
    module = "caplan_" + name
    values = {
        "name": name,
        "cls": cls,
        "dist": dist,
        "module": module,
        "group": group,
        "api_version": str(API_VERSION),
        "kind": _kind_words(kind),
        "check": check,
        "description": f"A caplan {_kind_words(kind)} plugin: {name}.",
    }
    values["usage"] = Template(usage).substitute(values)
    values["extra_imports"] = "from typing import Literal\n" if kind == "heuristic" else ""
    values["contract_test"] = Template(CONTRACT_TESTS[kind]).substitute(values)

    def fill(text: str) -> str:
        return Template(text).substitute(values)

    return {
        "pyproject.toml": fill(PYPROJECT),
        "README.md": fill(README),
        f"src/{module}/__init__.py": fill(INIT),
        f"src/{module}/plugin.py": fill(module_text),
        f"src/{module}/py.typed": "",
        f"tests/test_{name}.py": fill(TEST),
        "scenario.json": scenario_text(kind, name),
    }


def _kind_words(kind: str) -> str:
    return kind.replace("_", " ")


def _refuse(message: str, field: str) -> CaplanError:
    return CaplanError(message, field=field, code="INVALID_ARGUMENT")


def run(args: argparse.Namespace) -> int:
    name, kind = str(args.name), str(args.kind)
    if not _NAME_RE.match(name):
        hint = re.sub(r"[^a-z0-9_]", "_", name.lower()).strip("_")
        raise _refuse(
            f"{name!r} cannot be a plugin name: use lowercase letters, digits and _ (starting "
            f"with a letter, at most 40 characters)" + (f"; try {hint!r}" if hint else ""),
            "NAME",
        )
    from caplan.registry import BUILTIN_DISTRIBUTION, default_registry

    group = KINDS[kind]
    for plugin in default_registry().plugins:
        if (plugin.entry.group, plugin.entry.name) == (group, name) and (
            plugin.entry.distribution == BUILTIN_DISTRIBUTION
        ):
            raise _refuse(
                f"caplan already has a built-in {kind} called {name!r}; pick another "
                "name (a second one would be listed as a duplicate and never used)",
                "NAME",
            )
    root = Path(args.dir) / ("caplan-" + name.replace("_", "-"))
    if root.exists():
        raise _refuse(f"{root} already exists; remove it or choose another --dir", "--dir")
    for rel, text in files(name, kind).items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    print(f"wrote {root}/ - a caplan {_kind_words(kind)} plugin registered as {name!r} in {group}")
    where = root.as_posix() if root.is_absolute() else f"./{root.as_posix()}"
    print("next:")
    print(f'  pip install "{where}[test]"          # add -e while you work on it')
    print(f"  python -m pytest {where}/tests")
    print(f"  caplan plan {where}/scenario.json")
    return 0

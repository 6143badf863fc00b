"""``caplan plugins [--json] [--check]``: every plugin, its group, parameters, source; broken ones
too. ``--check`` runs caplan's contract checks (``caplan.testing``) on each and prints a table."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, Literal, cast

from caplan.plugin import HeuristicPlugin, NeighborhoodPlugin, StepPolicyPlugin
from caplan.registry import LoadedPlugin, default_registry, short_group

__all__ = ["HELP", "HEURISTIC_CASES", "NAME", "register", "run"]

NAME = "plugins"
HELP = "list every installed plugin with its parameters and source (broken ones with their error)"

# The robots and costs a heuristic is checked for: caplan's two built-in robot neighbourhoods.
Cost = Literal["length", "steps"]
HEURISTIC_CASES: tuple[tuple[str, Cost], ...] = (
    ("moore", "length"),
    ("moore", "steps"),
    ("von_neumann", "length"),
    ("von_neumann", "steps"),
)


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="machine-readable output")
    parser.add_argument(
        "--check",
        action="store_true",
        help="run the contract checks on every plugin and print a table (plugin, group, check, "
        "result); exit status 1 if any plugin is broken or fails",
    )


def _params(schema: dict[str, Any] | None) -> str:
    if not schema:
        return "-"
    props = schema.get("properties", {})
    parts = []
    for key, spec in props.items():
        default = f"={spec['default']!r}" if "default" in spec else ""
        parts.append(f"{key}{default}")
    return ", ".join(parts) or "-"


def _list(args: argparse.Namespace) -> int:
    rows = default_registry().describe()
    if args.json:
        sys.stdout.write(json.dumps(rows, indent=2) + "\n")
        return 0
    for row in rows:
        group = short_group(row["group"])
        if row["status"] == "ok":
            print(f"{group:15} {row['name']:14} {row['description']}")
            print(f"{'':15} {'':14} params: {_params(row['parameters'])}  [{row['source']}]")
        else:
            print(f"{group:15} {row['name']:14} {row['status'].upper()}: {row['error']}")
            print(f"{'':15} {'':14} [{row['source']}]")
    return 0


def _short(params: dict[str, Any]) -> str:
    return json.dumps(params, separators=(",", ":")) if params else "defaults"


def _check_one(plugin: LoadedPlugin) -> list[dict[str, str]]:
    """One row per check run on ``plugin``: {plugin, group, check, result, outcome}."""
    from caplan import testing

    base = {"plugin": plugin.entry.display_name, "group": plugin.entry.group}
    if plugin.cls is None:
        outcome = "broken" if plugin.status == "broken" else "disabled"
        return [
            {
                **base,
                "check": "load",
                "result": f"{outcome.upper()}: {plugin.error}",
                "outcome": outcome,
            }
        ]
    cls = plugin.cls
    rows: list[dict[str, str]] = []

    def attempt(check: str, run: Any) -> None:
        try:
            detail = run()
        except testing.NotAdmissibleError as exc:
            rows.append(
                {
                    **base,
                    "check": check,
                    "outcome": "info",
                    "result": f"not admissible here (factor {exc.factor:.3g} > 1)",
                }
            )
        except testing.ContractError as exc:
            rows.append(
                {
                    **base,
                    "check": check,
                    "result": f"FAIL: {exc.check} ({exc.case}): {exc.detail}",
                    "outcome": "fail",
                }
            )
        except Exception as exc:  # foreign code: report it in the table, keep checking the rest
            rows.append(
                {
                    **base,
                    "check": check,
                    "result": f"FAIL: raised {type(exc).__name__}: {exc}",
                    "outcome": "fail",
                }
            )
        else:
            rows.append({**base, "check": check, "result": f"pass{detail}", "outcome": "pass"})

    examples = testing.example_params(cls)
    if not examples:
        return [
            {
                **base,
                "check": "contract",
                "outcome": "skipped",
                "result": "skipped: its parameters have no defaults and Params declares no "
                "examples (json_schema_extra={'examples': [...]})",
            }
        ]
    group = plugin.entry.group
    heuristic = cast(type[HeuristicPlugin], cls)
    hood = cast(type[NeighborhoodPlugin], cls)
    policy_cls = cast(type[StepPolicyPlugin], cls)
    for params in examples:
        if group == "caplan.heuristics":
            for robot, cost in HEURISTIC_CASES:

                def admissible(p: dict[str, Any] = params, r: str = robot, c: Cost = cost) -> str:
                    factor = testing.check_heuristic(heuristic, p, robot=r, cost=c)
                    return f" (factor {factor:.3g})"

                attempt(f"heuristic {robot}/{cost} {_short(params)}", admissible)
        elif group == "caplan.neighborhoods":

            def offsets(p: dict[str, Any] = params) -> str:
                return f" ({len(testing.check_neighborhood(hood, p))} offsets)"

            attempt(f"neighborhood {_short(params)}", offsets)
        elif group == "caplan.step_policies":

            def policy(p: dict[str, Any] = params) -> str:
                steps = testing.check_step_policy(policy_cls, p)
                return f" (Ts {min(steps)}..{max(steps)})"

            attempt(f"step_policy {_short(params)}", policy)
        else:  # a group this caplan has no check for yet
            rows.append(
                {
                    **base,
                    "check": "contract",
                    "outcome": "skipped",
                    "result": "skipped: no check for this group",
                }
            )
    return rows


def _check(args: argparse.Namespace) -> int:
    rows = [row for plugin in default_registry().plugins for row in _check_one(plugin)]
    failed = any(r["outcome"] in ("fail", "broken") for r in rows)
    if args.json:
        sys.stdout.write(json.dumps(rows, indent=2) + "\n")
        return 1 if failed else 0
    head = {"plugin": "plugin", "group": "group", "check": "check", "result": "result"}
    cols = ("plugin", "group", "check")
    width = {c: max(len(r[c]) for r in [head, *rows]) for c in cols}
    for row in [head, *rows]:
        print("  ".join(f"{row[c]:{width[c]}}" for c in cols) + "  " + row["result"])
    counts = {
        k: sum(r["outcome"] == k for r in rows)
        for k in ("pass", "fail", "broken", "info", "skipped", "disabled")
    }
    print(", ".join(f"{v} {k}" for k, v in counts.items() if v) or "no plugins")
    return 1 if failed else 0


def run(args: argparse.Namespace) -> int:
    return _check(args) if args.check else _list(args)

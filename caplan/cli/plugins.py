"""``caplan plugins [--json]``: every plugin, its group, parameters, source; broken ones too."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from caplan.registry import default_registry, short_group

NAME = "plugins"
HELP = "list every installed plugin with its parameters and source (broken ones with their error)"


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="machine-readable output")


def _params(schema: dict[str, Any] | None) -> str:
    if not schema:
        return "-"
    props = schema.get("properties", {})
    parts = []
    for key, spec in props.items():
        default = f"={spec['default']!r}" if "default" in spec else ""
        parts.append(f"{key}{default}")
    return ", ".join(parts) or "-"


def run(args: argparse.Namespace) -> int:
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

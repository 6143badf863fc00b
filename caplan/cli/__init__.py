"""The ``caplan`` command line. Each subcommand is a module of this package.

A command module defines ``NAME``, ``HELP``, ``register(parser)`` and ``run(args) -> int``; they
are found by listing this package, so adding a command touches no other file. Heavy imports
(uvicorn, matplotlib) belong inside ``run``, so that ``caplan --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
from collections.abc import Sequence
from types import ModuleType

from caplan.errors import CaplanError

__all__ = ["build_parser", "main"]


def _commands() -> list[ModuleType]:
    found = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(module, "NAME") and hasattr(module, "run"):
            found.append(module)
    return sorted(found, key=lambda m: str(m.NAME))


def build_parser() -> argparse.ArgumentParser:
    from caplan import __version__

    parser = argparse.ArgumentParser(
        prog="caplan",
        description="Plan safe, short robot paths among obstacles that spread over time.",
    )
    parser.add_argument("--version", action="version", version=f"caplan {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in _commands():
        cmd = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.register(cmd)
        cmd.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; errors are one line on stderr and exit status 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status: int = args._run(args)
        return status
    except CaplanError as exc:
        where = f" {exc.field}:" if exc.field else ""
        print(f"caplan: error [{exc.code}]{where} {exc.message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("caplan: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # a bug of ours: still one line, unless asked for the traceback
        if os.environ.get("CAPLAN_DEBUG"):
            raise
        print(
            f"caplan: internal error: {type(exc).__name__}: {exc} "
            "(set CAPLAN_DEBUG=1 for a traceback)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""``caplan compile [--check]``: compile the kernels ahead of time (``caplan.aot``)."""

from __future__ import annotations

import argparse
import sys

__all__ = ["HELP", "NAME", "register", "run"]

NAME = "compile"
HELP = (
    "compile the kernels ahead of time, so that later commands start without numba "
    "(about a second and a half sooner); --check says whether the build matches the code"
)


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--check",
        action="store_true",
        help="build nothing: exit 0 if the compiled kernels match the code, 1 if not",
    )


def run(args: argparse.Namespace) -> int:
    if args.check:
        return _check()
    from caplan import _jit, aot
    from caplan.core import warm_up

    if not _jit.JIT_ENABLED:
        print("caplan compile: numba is off (CAPLAN_NO_JIT), nothing to compile", file=sys.stderr)
        return 1
    _jit.prefer_numba()  # the signatures to build are the ones numba compiles now
    warm_up()
    _static_queries()
    # Only caplan's own: the build is checked against caplan's sources, not a plugin's.
    ours = [
        k for k in _jit.all_kernels() if k.dispatcher is not None and k.key.startswith("caplan.")
    ]
    built = aot.build(ours)
    print(
        f"compiled {built.signatures} signatures of {built.kernels} kernels into "
        f"{built.path} in {built.seconds:.1f} s"
        + (f" ({len(built.skipped)} signatures not exportable)" if built.skipped else "")
    )
    return 0


def _static_queries() -> None:
    """Every kernel of ``caplan.static.StaticMap`` (the service's warm-up plans none)."""
    import numpy as np

    from caplan.static import StaticMap

    walls = np.zeros((4, 5), dtype=np.bool_)
    walls[1, 1:4] = True
    for cutting in (False, True):
        for landmarks in (0, 2):
            grid = StaticMap(walls, corner_cutting=cutting, landmarks=landmarks)
            for method in ("auto", "astar", "jps"):
                grid.path((0, 0), (4, 3), method=method)


def _check() -> int:
    from caplan import aot

    manifest = aot.read_manifest()
    if manifest is None:
        print("not compiled: run `caplan compile`")
        return 1
    reason = aot.stale_reason(manifest)
    if reason is not None:
        print(f"out of date ({reason}): run `caplan compile` again")
        return 1
    print("compiled kernels match the code")
    return 0

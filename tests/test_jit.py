"""The kernels load numba lazily: importing caplan does not import numba, planning does."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from caplan._jit import JIT_ENABLED, njit


def _imports_after(code: str) -> set[str]:
    # Without the kernels of `caplan compile` (tests/test_aot.py): those run without numba.
    probe = f"import sys\n{code}\nprint(' '.join(sorted(sys.modules)))"
    env = {**os.environ, "CAPLAN_AOT": "0"}
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, env=env
    )
    return set(out.stdout.split())


def test_import_and_parse_do_not_load_numba() -> None:
    loaded = _imports_after("import caplan, caplan.cli\ncaplan.cli.build_parser()")
    assert "numba" not in loaded
    assert not {"fastapi", "uvicorn", "httpx", "matplotlib"} & loaded


def test_planning_loads_numba_when_jit_is_on() -> None:
    code = (
        "import caplan\n"
        "caplan.plan({'grid': {'walls': ['...', '...']}, 'start': [0, 0], 'goal': [2, 1]})"
    )
    assert ("numba" in _imports_after(code)) == JIT_ENABLED


def test_scipy_stays_importable_after_numba_is_set_up() -> None:
    # caplan hides scipy from numba while numba sets its target up (caplan._jit): only then.
    code = (
        "import caplan\n"
        "caplan.plan({'grid': {'walls': ['...', '...']}, 'start': [0, 0], 'goal': [2, 1]})\n"
        "from scipy import linalg, ndimage\n"
        "assert linalg.norm([3.0, 4.0]) == 5.0"
    )
    assert "scipy.linalg" in _imports_after(code)


@njit
def twice(a: np.ndarray) -> int:
    return int(a.sum()) * 2


@njit
def twice_plus_one(a: np.ndarray) -> int:
    return twice(a) + 1


def test_a_kernel_calls_a_kernel_of_its_module() -> None:
    # Module-level kernels (as all of caplan's are) are swapped for dispatchers in place, so
    # one that calls another compiles, whichever runs first.
    assert twice_plus_one(np.arange(4)) == 13
    assert twice(np.arange(3)) == 6

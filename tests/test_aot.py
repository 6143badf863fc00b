"""Kernels compiled ahead of time (``caplan compile``, ``caplan.aot``).

The compiled functions check no argument types, so the routing key must be exactly numba's
typing (held to ``numba.typeof`` by hypothesis), a call with any other types must go to numba,
a build that no longer matches the code must be ignored, and the compiled wrappers must release
the GIL as the JIT kernels do.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from caplan import _jit, aot

numba = pytest.importorskip("numba")

_DTYPES = [np.int64, np.int32, np.float64, np.float32, np.bool_, np.uint8, np.int8]


@st.composite
def _values(draw: st.DrawFn) -> object:
    kind = draw(st.sampled_from(["array", "int", "float", "bool", "scalar"]))
    if kind == "int":
        return draw(st.integers(-(2**62), 2**62))
    if kind == "float":
        return draw(st.floats(allow_nan=False))
    if kind == "bool":
        return draw(st.booleans())
    dtype = draw(st.sampled_from(_DTYPES))
    if kind == "scalar":
        return dtype(draw(st.integers(0, 1)))
    shape = tuple(draw(st.lists(st.integers(1, 4), min_size=1, max_size=3)))
    arr = np.zeros(shape, dtype=dtype)
    view = draw(st.sampled_from(["c", "f", "strided"]))
    if view == "f":
        arr = np.asfortranarray(arr)
    elif view == "strided":
        arr = np.zeros(tuple(2 * s for s in shape), dtype=dtype)[
            tuple(slice(None, None, 2) for _ in shape)
        ]
    if draw(st.booleans()):
        arr.flags.writeable = False
    return arr


@settings(max_examples=400, deadline=None)
@given(_values())
def test_call_key_is_numbas_typing(value: object) -> None:
    assert aot._arg_key(value) == aot._type_key(numba.typeof(value))


def _busy(n: int) -> float:
    total = 0.0
    for i in range(n):
        total += (i % 7) * 0.5
    return total


def _scale(a: np.ndarray, k: float) -> np.ndarray:
    out = np.empty_like(a)
    for i in range(a.shape[0]):
        out[i] = a[i] * k
    return out


def _kernel(func: Any) -> Any:
    """A caplan kernel of ``func`` that has run under numba (the state ``caplan compile`` sees)."""
    kernel = _jit._Deferred(func)
    kernel.dispatcher = numba.njit(nogil=True)(func)
    return kernel


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, list[Any]]]:
    busy, scale = _kernel(_busy), _kernel(_scale)
    busy.dispatcher(10)
    scale.dispatcher(np.arange(3.0), 2.0)  # float64 C arrays only
    directory = tmp_path_factory.mktemp("aot")
    result = aot.build([busy, scale], directory, name="_caplan_aot_test")
    assert result.kernels == 2 and result.signatures == 2 and not result.skipped
    yield directory, [busy, scale]


def test_a_matching_call_runs_the_compiled_kernel(built: tuple[Path, list[Any]]) -> None:
    directory, (busy, scale) = built
    table = aot.load_table(directory, "_caplan_aot_test")
    assert table is not None
    compiled = table.kernels[scale.key]
    (only,) = compiled.values()
    a = np.arange(5.0)
    assert np.array_equal(only(a, 3.0), _scale(a, 3.0))
    assert table.kernels[busy.key][aot.call_key((1000,))](1000) == _busy(1000)


def test_any_other_argument_types_go_to_numba(built: tuple[Path, list[Any]]) -> None:
    directory, (_, scale) = built
    table = aot.load_table(directory, "_caplan_aot_test")
    assert table is not None
    routed = _jit._Deferred(_scale)
    routed.compiled = table.kernels[scale.key]
    calls: list[tuple[Any, ...]] = []

    def numba_side(*args: Any) -> Any:
        calls.append(args)
        return scale.dispatcher(*args)

    routed.dispatcher = numba_side
    a = np.arange(6.0)
    others: list[tuple[Any, ...]] = [
        (a.astype(np.float32), 2.0),  # another dtype
        (a[::2], 2.0),  # not contiguous
        (a.reshape(2, 3)[:, 0], 2.0),
        (a, 2),  # an int where the build saw a float
    ]
    for args in others:
        assert np.array_equal(routed(*args), _scale(*args))
    assert len(calls) == len(others)
    assert np.array_equal(routed(a, 2.0), _scale(a, 2.0))
    assert len(calls) == len(others)  # the matching call did not reach numba


def test_compiled_kernels_release_the_gil(built: tuple[Path, list[Any]]) -> None:
    directory, (busy, _) = built
    table = aot.load_table(directory, "_caplan_aot_test")
    assert table is not None
    run = table.kernels[busy.key][aot.call_key((1,))]
    n = 1
    began = time.perf_counter()
    while time.perf_counter() - began < 0.2:  # about 0.2 s of work in one call
        n *= 2
        run(n)
        began = time.perf_counter() if n < 1024 else began
    ticks = 0
    worker = threading.Thread(target=run, args=(4 * n,))
    worker.start()
    while worker.is_alive():
        ticks += 1  # only runs while the kernel does not hold the GIL
    worker.join()
    assert ticks > 1000


def test_a_build_that_no_longer_matches_the_code_is_ignored(
    built: tuple[Path, list[Any]], tmp_path: Path
) -> None:
    directory, _ = built
    manifest = json.loads(aot.manifest_path(directory, "_caplan_aot_test").read_text())
    assert aot.stale_reason(manifest) is None
    edited = {**manifest, "sources": {**manifest["sources"], "core.py": "0" * 64}}
    reason = aot.stale_reason(edited)
    assert reason is not None and "core.py" in reason
    added = {
        **manifest,
        "sources": {k: v for k, v in manifest["sources"].items() if k != "grid.py"},
    }
    assert "grid.py" in str(aot.stale_reason(added))
    other = {**manifest, "versions": {**manifest["versions"], "numpy": "0.0"}}
    assert "numpy" in str(aot.stale_reason(other))
    for lib in directory.iterdir():
        (tmp_path / lib.name).write_bytes(lib.read_bytes())
    aot.manifest_path(tmp_path, "_caplan_aot_test").write_text(json.dumps(edited))
    assert aot.load_table(tmp_path, "_caplan_aot_test") is None
    assert aot.load_table(tmp_path, "_no_such_build") is None


def _run(code: str, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, **env},
    )


_PLAN = (
    "import sys, caplan\n"
    "r = caplan.plan({'grid': {'walls': ['...', '...']}, 'start': [0, 0], 'goal': [2, 1]})\n"
    "print(r.status, 'numba' in sys.modules)"
)


def test_a_plan_needs_numba_only_without_a_current_build() -> None:
    check = subprocess.run(
        [sys.executable, "-m", "caplan", "compile", "--check"], capture_output=True, text=True
    )
    current = check.returncode == 0
    assert ("match the code" in check.stdout) == current
    assert _run(_PLAN).stdout.split() == ["reached", str(not current)]
    assert _run(_PLAN, CAPLAN_AOT="0").stdout.split() == ["reached", "True"]

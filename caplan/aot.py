"""Kernels compiled ahead of time: ``caplan compile`` builds them, ``caplan._jit`` uses them.

A process that plans pays about a second and a half for numba before its first kernel runs
(importing it, setting its CPU target up, loading the cached machine code), which is most of a
short ``caplan plan``. ``caplan compile`` runs every kernel once under numba, then compiles each
kernel for each argument-type signature numba saw into one extension module beside this file
(``caplan/_kernels_aot*.so``) with ``numba.pycc``, and writes a manifest (``_kernels_aot.json``).
A later process calls those functions without importing numba at all.

The compiled functions check no argument types (a wrong one crashes or answers wrongly), so a
call is routed to one only when the types of all its arguments are exactly those it was built
for (``call_key``); any other call goes to numba as before. The module is used only while it
matches the code: the manifest holds a hash of every source file of the package and the numpy
and Python versions, and any difference makes caplan ignore it (and plan with numba).
``CAPLAN_AOT=0`` ignores it too.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import json
import os
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

__all__ = [
    "MODULE",
    "AotBuild",
    "AotTable",
    "build",
    "call_key",
    "load_table",
    "manifest_path",
    "read_manifest",
    "source_hashes",
    "stale_reason",
]

MODULE = "_kernels_aot"  # the extension module's name, inside the caplan package
_PACKAGE_DIR = Path(__file__).resolve().parent
_FORMAT = 1

ArgKey = tuple[Any, ...] | np.dtype[Any] | None
CallKey = tuple[ArgKey, ...]


def call_key(args: Iterable[object]) -> CallKey:
    """The argument types of a call, as numba would type them (None: a type it cannot export)."""
    return tuple([_arg_key(a) for a in args])


def _arg_key(value: object) -> ArgKey:
    kind = type(value)
    if kind is np.ndarray:
        flags = value.flags  # type: ignore[attr-defined]
        layout = "C" if flags.c_contiguous else "F" if flags.f_contiguous else "A"
        # The dtype itself, not its .str: building that string is most of a key's cost.
        return (value.dtype, value.ndim, layout, flags.writeable)  # type: ignore[attr-defined]
    if kind is int:
        return _INT64  # numba types a Python int as int64
    if kind is float:
        return _FLOAT64
    if kind is bool or kind is np.bool_:
        return _BOOL
    if isinstance(value, np.generic):
        return value.dtype
    return None


_INT64, _FLOAT64, _BOOL = np.dtype(np.int64), np.dtype(np.float64), np.dtype(np.bool_)


def manifest_path(directory: Path = _PACKAGE_DIR, name: str = MODULE) -> Path:
    return directory / f"{name}.json"


def source_hashes(root: Path = _PACKAGE_DIR) -> dict[str, str]:
    """SHA-256 of every ``.py`` file of the package, by path relative to it."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        out[path.relative_to(root).as_posix()] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def _versions() -> dict[str, str]:
    return {"python": sys.version.split()[0], "numpy": np.__version__, "format": str(_FORMAT)}


def stale_reason(manifest: dict[str, Any]) -> str | None:
    """Why the compiled kernels do not match the code now (None: they do)."""
    if manifest.get("versions") != _versions():
        return f"built for {manifest.get('versions')}, running {_versions()}"
    built = manifest.get("sources", {})
    now = source_hashes()
    changed = sorted(set(built) ^ set(now) | {p for p in now if built.get(p) != now[p]})
    if changed:
        return f"{len(changed)} source file(s) changed since `caplan compile`: {changed[:3]}"
    return None


@dataclass(frozen=True)
class AotTable:
    """Per kernel (``module.qualname``): call key -> the compiled function for it."""

    kernels: dict[str, dict[CallKey, Callable[..., Any]]]


def read_manifest(directory: Path = _PACKAGE_DIR, name: str = MODULE) -> dict[str, Any] | None:
    """The build's manifest; None when there is no build (or it cannot be read)."""
    try:
        manifest: dict[str, Any] = json.loads(manifest_path(directory, name).read_text())
    except (OSError, ValueError):
        return None
    return manifest


def load_table(directory: Path = _PACKAGE_DIR, name: str = MODULE) -> AotTable | None:
    """The compiled kernels if they are built and match the code, else None."""
    if os.environ.get("CAPLAN_AOT", "").strip() in {"0", "false", "no"}:
        return None
    manifest = read_manifest(directory, name)
    if manifest is None or stale_reason(manifest) is not None:
        return None
    module = _import_built(directory, name)
    if module is None:
        return None
    kernels: dict[str, dict[CallKey, Callable[..., Any]]] = {}
    for kernel, variants in manifest["kernels"].items():
        table = kernels.setdefault(kernel, {})
        for export, key in variants:
            table[_loaded(key)] = getattr(module, export)
    return AotTable(kernels)


def _import_built(directory: Path, name: str) -> ModuleType | None:
    found = sorted(p for p in directory.glob(f"{name}.*") if p.suffix in {".so", ".pyd"})
    if not found:
        return None
    spec = importlib.util.spec_from_file_location(name, found[0])
    if spec is None or spec.loader is None:
        return None
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except ImportError:
        return None
    return module


def _stored(key: CallKey) -> list[Any]:
    """A call key as JSON: dtypes by their ``str``, an array's key as a list."""
    return [[k[0].str, *k[1:]] if isinstance(k, tuple) else k.str for k in key]  # type: ignore[union-attr]


def _loaded(key: list[Any]) -> CallKey:
    return tuple((np.dtype(k[0]), *k[1:]) if isinstance(k, list) else np.dtype(k) for k in key)


# -- building (numba is needed here, and only here) ------------------------------------------


@dataclass(frozen=True)
class AotBuild:
    path: Path
    kernels: int
    signatures: int
    skipped: list[str]
    seconds: float


def _type_key(numba_type: Any) -> ArgKey:
    """``_arg_key`` of a value numba types as ``numba_type`` (None: not exportable)."""
    from numba.core import types
    from numba.np.numpy_support import as_dtype

    if isinstance(numba_type, types.Array):
        layout = numba_type.layout
        return (as_dtype(numba_type.dtype), numba_type.ndim, layout, numba_type.mutable)
    if isinstance(numba_type, types.Boolean | types.Integer | types.Float):
        return as_dtype(numba_type)
    return None


def _release_gil_in_wrappers() -> None:
    """Make pycc's Python wrappers release the GIL, as the JIT kernels do (``nogil=True``)."""
    compiler: Any = importlib.import_module("numba.pycc.compiler")
    flags: Any = compiler.Flags

    class _NoGilFlags(flags):  # type: ignore[misc]
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.release_gil = True

    compiler.Flags = _NoGilFlags


def build(kernels: Iterable[Any], directory: Path = _PACKAGE_DIR, name: str = MODULE) -> AotBuild:
    """Compile every signature the given kernels' dispatchers have into ``directory``.

    ``kernels`` are ``caplan._jit`` kernels that have run under numba (``dispatcher`` set).
    The module is written to a temporary directory first and moved in place with its manifest
    last, so a process starting meanwhile sees the old build or none, never half of one.
    """
    import shutil
    import tempfile
    import warnings

    began = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numba.pycc says it is deprecated; it is what there is
        pycc: Any = importlib.import_module("numba.pycc")
    _release_gil_in_wrappers()
    cc = pycc.CC(name)
    cc.verbose = False
    variants: dict[str, list[tuple[str, CallKey]]] = {}
    skipped: list[str] = []
    count = 0
    for kernel in kernels:
        dispatcher = kernel.dispatcher
        for signature in getattr(dispatcher, "signatures", []):
            key = tuple(_type_key(t) for t in signature)
            if any(k is None for k in key):
                skipped.append(f"{kernel.key}{signature}")
                continue
            result = dispatcher.overloads[signature].signature.return_type
            export = f"k{count}"
            count += 1
            cc.export(export, result(*signature))(kernel.func)
            variants.setdefault(kernel.key, []).append((export, key))
    with tempfile.TemporaryDirectory() as tmp:
        cc.output_dir = tmp
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cc.compile()
        (built,) = Path(tmp).glob(f"{name}.*")
        target = directory / built.name
        manifest_path(directory, name).unlink(missing_ok=True)  # no manifest: not used
        for old in directory.glob(f"{name}.*"):
            old.unlink()
        shutil.move(str(built), target)
    stored = {k: [(export, _stored(key)) for export, key in v] for k, v in variants.items()}
    manifest = {"versions": _versions(), "sources": source_hashes(), "kernels": stored}
    manifest_path(directory, name).write_text(json.dumps(manifest, indent=1))
    return AotBuild(target, len(variants), count, skipped, time.perf_counter() - began)

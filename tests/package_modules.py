"""Every module of the installed caplan package, found by walking it (not by a list).

``caplan.api`` and ``caplan.plugins`` live in their own folders (``api/``, ``plugins/``) and an
editable install maps them in, so they are walked as roots of their own; walking ``caplan``
alone would miss them. ``__main__`` modules are left out: importing one runs the command line.
Deprecation warnings raised by importing a module (a moved module's re-export shim) are not what
these walks check, so they are silenced while importing.
"""

from __future__ import annotations

import importlib
import pkgutil
import warnings
from collections.abc import Iterator
from types import ModuleType

__all__ = ["ROOTS", "import_quietly", "is_public", "module_names"]

ROOTS = ("caplan", "caplan.api", "caplan.plugins")


def import_quietly(name: str) -> ModuleType:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return importlib.import_module(name)


def _walk(root: str) -> Iterator[str]:
    package = import_quietly(root)
    yield root
    for info in pkgutil.walk_packages(package.__path__, prefix=f"{root}.", onerror=_reraise):
        if info.name.rsplit(".", 1)[-1] != "__main__":
            yield info.name


def _reraise(name: str) -> None:
    raise ImportError(f"walking the package, {name} failed to import")


def module_names() -> list[str]:
    """The dotted names of every caplan module, sorted, each once."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return sorted({name for root in ROOTS for name in _walk(root)})


def is_public(name: str) -> bool:
    """A module is public when no part of its dotted name starts with an underscore."""
    return not any(part.startswith("_") for part in name.split("."))

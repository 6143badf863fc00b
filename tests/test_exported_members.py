"""Each public caplan module's ``__all__`` names exactly its public objects (httpx has such a test).

How a name counts, read from the module's source (its top-level statements, including those
inside ``if``/``try`` blocks; ``if TYPE_CHECKING:`` bodies bind nothing at run time and are passed
over):

- **defined here**: bound by ``def``, ``class`` or an assignment. Every such name that does not
  start with ``_`` must be in ``__all__`` (rename it ``_x`` if it is not for users). A type alias
  (a subscripted generic such as ``npt.NDArray[np.float64]`` or ``Literal[...]``, a union of
  types, a ``TypeVar``) is a name for annotations: it may be listed, it need not be.
- **re-exported**: in a package's ``__init__``, a name imported from inside that package
  (``from .scene import Progress``, ``from caplan.core import plan`` in ``caplan``) is the
  package's interface, so it must be listed; submodules themselves are not. What a module or
  package imports from anywhere else (the standard library, another caplan package) is a tool
  and need not be listed; listing one is allowed (a deliberate re-export, e.g. a moved module's
  compatibility shim).
- Nothing else may be listed: every name in ``__all__`` resolves on the module (a module-level
  ``__getattr__`` may supply it lazily), is listed once, and does not start with ``_`` unless it
  is a dunder such as ``__version__``.

Private modules (a dotted part starting with ``_``) may omit ``__all__``; when they declare one,
the same rules hold. The modules are discovered by walking the package (tests/package_modules.py).
"""

from __future__ import annotations

import ast
import inspect
import types
import typing
import warnings
from types import ModuleType

import pytest
from package_modules import import_quietly, is_public, module_names

MODULES = module_names()

# Core modules that break the rule today and that the core redesign (not this test's author) is
# rewriting: the lead lists or renames the names and deletes the entry. Strict: a module that
# comes right, or is moved away, fails here until its entry goes.
KNOWN_CORE_GAPS = {
    "caplan.registry": "check_plugin_class, find_entries, load_entry are public but unlisted",
    "caplan.testing": "LOCAL_DISTRIBUTION is public but unlisted",
}


def _marks(name: str) -> pytest.MarkDecorator | tuple[()]:
    reason = KNOWN_CORE_GAPS.get(name)
    return pytest.mark.xfail(reason=reason, strict=True) if reason else ()


def _top_level(tree: ast.Module) -> list[ast.stmt]:
    """Top-level statements, with the bodies of ``if``/``try`` blocks flattened in."""
    out: list[ast.stmt] = []
    pending: list[ast.stmt] = list(tree.body)
    while pending:
        node = pending.pop(0)
        if isinstance(node, ast.If):
            body = [] if _is_type_checking(node.test) else node.body
            pending[:0] = [*body, *node.orelse]
        elif isinstance(node, ast.Try):
            handlers = [stmt for h in node.handlers for stmt in h.body]
            pending[:0] = [*node.body, *handlers, *node.orelse, *node.finalbody]
        else:
            out.append(node)
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _targets(node: ast.expr) -> set[str]:
    if isinstance(node, ast.Name):
        return {node.id}
    if isinstance(node, ast.Tuple | ast.List):
        return {name for element in node.elts for name in _targets(element)}
    return set()


def defined_names(tree: ast.Module) -> set[str]:
    names: set[str] = set()
    for node in _top_level(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names |= {name for target in node.targets for name in _targets(target)}
        elif isinstance(node, ast.AnnAssign | ast.AugAssign):
            names |= _targets(node.target)
    return names


def _from_inside(node: ast.ImportFrom, package: str) -> bool:
    module = node.module or ""
    return node.level > 0 or module == package or module.startswith(f"{package}.")


def reexported_names(tree: ast.Module, package: str) -> set[str]:
    """Names a package's ``__init__`` imports from inside itself (``from .x import y``)."""
    names: set[str] = set()
    for node in _top_level(tree):
        if isinstance(node, ast.ImportFrom) and _from_inside(node, package):
            names |= {alias.asname or alias.name for alias in node.names}
    return names


def is_type_alias(value: object) -> bool:
    if isinstance(value, typing.TypeVar | types.GenericAlias | types.UnionType):
        return True
    return typing.get_origin(value) is not None


def _public(names: set[str]) -> set[str]:
    return {name for name in names if not name.startswith("_")}


def expected_exports(module: ModuleType) -> set[str]:
    """The public names the module's source binds that ``__all__`` must list."""
    tree = ast.parse(inspect.getsource(module))
    expected = _public(defined_names(tree))
    if hasattr(module, "__path__"):  # a package: what it imports from itself is its interface
        expected |= _public(reexported_names(tree, module.__name__))
    values = {name: getattr(module, name, None) for name in expected}
    return {n for n, v in values.items() if not inspect.ismodule(v) and not is_type_alias(v)}


def _declared(module: ModuleType) -> list[str]:
    declared = module.__dict__.get("__all__")
    assert isinstance(declared, list | tuple), f"{module.__name__} declares no __all__ list"
    assert all(isinstance(name, str) for name in declared), f"{module.__name__}.__all__"
    return list(declared)


def _resolves(module: ModuleType, name: str) -> bool:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return hasattr(module, name)


def _check(name: str) -> None:
    module = import_quietly(name)
    declared = _declared(module)
    assert len(declared) == len(set(declared)), f"{name}.__all__ lists a name twice"
    missing = sorted(expected_exports(module) - set(declared))
    assert not missing, f"{name} defines public {missing} but __all__ does not list them"
    unknown = sorted(n for n in declared if not _resolves(module, n))
    assert not unknown, f"{name}.__all__ lists {unknown}, which the module does not have"
    private = sorted(n for n in declared if n.startswith("_") and not n.endswith("__"))
    assert not private, f"{name}.__all__ lists private names {private}"


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=_marks(n)) for n in MODULES if is_public(n)]
)
def test_public_module_exports_exactly_its_public_objects(name: str) -> None:
    _check(name)


def test_known_gaps_name_modules_that_exist() -> None:
    assert set(KNOWN_CORE_GAPS) <= set(MODULES)


@pytest.mark.parametrize(
    "name", [n for n in MODULES if not is_public(n) and "__all__" in vars(import_quietly(n))]
)
def test_private_module_with_all_keeps_the_same_rules(name: str) -> None:
    _check(name)


def test_the_walk_finds_every_layer() -> None:
    """The walk is not vacuous: it reaches the core, the command line, the service, the plugins."""
    for expected in ("caplan", "caplan.cli", "caplan.api.app", "caplan.plugins.heuristics"):
        assert expected in MODULES


def test_the_rules_catch_what_they_should() -> None:
    """The source reading itself: a definition, an import in a package, a flattened ``if``."""
    tree = ast.parse(
        "import os\nfrom x import y as z\nfrom .s import v\nfrom p.q import w\nA = 1\n"
        "if True:\n    def f(): pass\nif TYPE_CHECKING:\n    G = 1\n"
        "try:\n    class C: pass\nexcept ImportError:\n    B: int = 2\n_p = 3\n"
    )
    assert defined_names(tree) == {"A", "f", "C", "B", "_p"}
    assert reexported_names(tree, "p") == {"v", "w"}
    assert is_type_alias(typing.Literal["a"]) and is_type_alias(list[int] | None)
    assert not is_type_alias("<local>") and not is_type_alias(int)

"""The examples in the package's docstrings run and give what they show.

Every module is found by walking the package (tests/package_modules.py), so a module added or
moved is covered without editing this file. Each module that has examples is one test case; the
runner reports every failing example with what it got.
"""

from __future__ import annotations

import doctest

import pytest
from package_modules import import_quietly, module_names

FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _tests(name: str) -> list[doctest.DocTest]:
    # DocTestFinder only looks at objects defined in the module, so a re-export runs once.
    found = doctest.DocTestFinder(exclude_empty=True).find(import_quietly(name))
    return [test for test in found if test.examples]


WITH_EXAMPLES = [name for name in module_names() if _tests(name)]


@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_docstring_examples_pass(name: str) -> None:
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    for test in _tests(name):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


def test_the_package_example_is_collected() -> None:
    """``caplan/__init__.py`` shows the first plan in its docstring: it must be among them."""
    assert "caplan" in WITH_EXAMPLES

"""The registry imports a plugin only when it is asked for, and chooses exactly as the eager one.

Start-up matters for ``caplan plan``: the lazy registry must not change which plugin a name
gives, which are listed as duplicates or broken, whatever order the lookups come in.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from caplan.errors import CaplanError
from caplan.registry import (
    LoadedPlugin,
    PluginEntry,
    Registry,
    RegistryOptions,
    discover,
    load_entry,
)

ROOT = Path(__file__).resolve().parents[1]
GROUP = "caplan.neighborhoods"
NAMES = ("a", "b", "c")

FAKES = """
from caplan.plugin import NeighborhoodPlugin
import numpy as np

class Fine(NeighborhoodPlugin):
    description = "a fake neighbourhood"
    def offsets(self):
        return np.array([[1, 0]])

class Other(Fine):
    description = "another fake neighbourhood"
"""


def _imports_after(code: str) -> set[str]:
    probe = f"import sys\n{code}\nprint(' '.join(sorted(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, cwd=ROOT
    )
    return set(out.stdout.split())


def test_planning_from_the_command_line_imports_neither_the_service_nor_ndimage() -> None:
    loaded = _imports_after(
        "import contextlib, io\n"
        "import caplan.cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    status = caplan.cli.main(['plan', 'examples/paper-fig3-six-obstacles.json'])\n"
        "assert status == 0, status"
    )
    assert (
        not {"fastapi", "uvicorn", "httpx", "matplotlib", "scipy.ndimage", "scipy.linalg"} & loaded
    )
    # One robot's plan neither imports the fleet searches nor loads their compiled kernels.
    assert not {m for m in loaded if m.startswith("caplan.multi")}
    assert "caplan.plugins.planners" in loaded  # it did plan


def test_a_lookup_imports_only_the_module_it_names() -> None:
    loaded = _imports_after(
        "from caplan.registry import discover\ndiscover().get('caplan.heuristics', 'octile')"
    )
    assert "caplan.plugins.heuristics" in loaded
    assert not {"caplan.plugins.planners", "caplan.plugins.step_policies"} & loaded


def _rows(registry: Registry) -> list[tuple[str, str, str, str | None]]:
    return [(p.entry.name, p.entry.distribution, p.status, p.error) for p in registry.plugins]


def test_the_installed_plugins_are_listed_the_same_lazily_or_not() -> None:
    options = RegistryOptions()
    assert discover(options).describe() == discover(options, lazy=False).describe()


@pytest.fixture(scope="module")
def fakes(tmp_path_factory: pytest.TempPathFactory) -> str:
    folder = tmp_path_factory.mktemp("lazy_fakes")
    (folder / "caplan_lazy_fakes.py").write_text(FAKES)
    sys.path.insert(0, str(folder))
    return "caplan_lazy_fakes"


def _entry(module: str, name: str, kind: str, i: int) -> PluginEntry:
    value = {"ok": f"{module}:Fine", "other": f"{module}:Other", "broken": f"{module}:Missing"}
    return PluginEntry(GROUP, name, value[kind], f"dist-{i}", "1.0")


def _reference(loaded: list[LoadedPlugin]) -> list[tuple[str, str, str, str | None]]:
    """The rule written plainly: per name, the first usable entry wins; later usable ones are
    duplicates; an unusable first entry gives way to the first usable one."""
    rows = list(loaded)
    winners: dict[str, LoadedPlugin] = {}
    for i, plugin in enumerate(rows):
        winner = winners.get(plugin.entry.name)
        if winner is None or (winner.status != "ok" and plugin.status == "ok"):
            winners[plugin.entry.name] = plugin
        elif plugin.status == "ok":
            why = f"duplicate name: {winner.entry.display_name} already provides it"
            rows[i] = plugin._replace(cls=None, status="broken", error=why)
    return [(p.entry.name, p.entry.distribution, p.status, p.error) for p in rows]


def _outcome(registry: Registry, name: str) -> str:
    try:
        return f"{registry.get(GROUP, name).__name__} from {registry.distribution_of(GROUP, name)}"
    except CaplanError as exc:
        return f"{exc.code}: {exc.message}"


@settings(max_examples=60, deadline=None)
@given(
    spec=st.lists(
        st.tuples(st.sampled_from(NAMES), st.sampled_from(("ok", "other", "broken"))), max_size=7
    ),
    order=st.permutations(NAMES),
)
def test_lazy_choices_equal_the_eager_ones(
    fakes: str, spec: list[tuple[str, str]], order: list[str]
) -> None:
    entries = sorted(
        (_entry(fakes, name, kind, i) for i, (name, kind) in enumerate(spec)),
        key=lambda e: (e.group, e.name, e.distribution),
    )
    options = RegistryOptions()
    loaded_now = [load_entry(e, options) for e in entries]
    eager = Registry(loaded_now)
    lazy = Registry.lazy(entries, options)
    for name in order:  # lookups one by one, in any order, import only what they name
        assert _outcome(lazy, name) == _outcome(eager, name)
    assert lazy.names(GROUP) == eager.names(GROUP)
    assert _rows(lazy) == _rows(eager) == _reference(loaded_now)
    loaded: list[LoadedPlugin] = lazy.group(GROUP)
    assert [p.entry for p in loaded] == entries

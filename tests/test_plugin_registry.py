"""Registry edges that no installed fixture reaches cheaply: foreign code that exits at import,
odd class attributes, a Params model pydantic cannot describe. None of them may crash a listing."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from pydantic import BaseModel

from caplan.plugin import NeighborhoodPlugin
from caplan.registry import PluginEntry, RegistryOptions, load_entry
from caplan.testing import registry_with


def entry(value: str, group: str = "caplan.neighborhoods", name: str = "odd") -> PluginEntry:
    return PluginEntry(group, name, value, "caplan-odd", "1.0")


@pytest.fixture
def modules(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def test_a_module_that_exits_at_import_is_reported(modules: Path) -> None:
    (modules / "caplan_odd_exit.py").write_text("import sys\nsys.exit(3)\n")
    loaded = load_entry(entry("caplan_odd_exit:Anything"), RegistryOptions())
    assert loaded.status == "broken"
    assert loaded.error == "failed to import: SystemExit: 3"


def test_a_description_that_is_not_text_is_reported(modules: Path) -> None:
    (modules / "caplan_odd_attrs.py").write_text(
        "from caplan.plugin import NeighborhoodPlugin\n"
        "class Odd(NeighborhoodPlugin):\n"
        "    name = 'odd'\n"
        "    description = 42\n"
    )
    loaded = load_entry(entry("caplan_odd_attrs:Odd"), RegistryOptions())
    assert loaded.status == "broken"
    assert loaded.error is not None and loaded.error.startswith("failed validation: ")


def test_a_params_model_without_json_schema_is_listed_not_raised() -> None:
    class CallbackParams(BaseModel):
        callback: Callable[[int], int] = abs

    class Odd(NeighborhoodPlugin):
        name = "odd_schema"
        description = "Params pydantic validates but cannot describe in JSON schema."
        Params = CallbackParams

        def offsets(self) -> np.ndarray:
            return np.array([[1, 0]], dtype=np.int64)

    rows = registry_with(Odd).describe()
    row = next(r for r in rows if r["name"] == "odd_schema")
    assert row["status"] == "ok"
    assert row["parameters"]["error"].startswith("no JSON schema: ")


def test_what_an_entry_point_gave_is_described_without_addresses(modules: Path) -> None:
    (modules / "caplan_odd_values.py").write_text("THING = object()\nNUMBER = 7\n")
    for attr, words in (("THING", "a value of type object"), ("NUMBER", "a value of type int")):
        loaded = load_entry(entry(f"caplan_odd_values:{attr}"), RegistryOptions())
        assert loaded.status == "broken"
        assert loaded.error is not None and loaded.error.endswith(words)
        assert "0x" not in loaded.error

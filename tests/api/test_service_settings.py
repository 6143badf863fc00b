"""Settings from CAPLAN_* variables, mapped onto the library's limits and plugin options."""

from __future__ import annotations

import dataclasses

import pytest
from caplan.api.settings import Settings, get_settings

from caplan.limits import InputLimits


def test_defaults_match_the_issue() -> None:
    s = Settings()
    assert s.max_cells == 4_000_000
    assert s.plan_timeout_s == 10
    assert s.cors_origin_list() == []
    assert s.limits() == InputLimits()


def test_every_library_limit_is_a_setting_with_the_library_default() -> None:
    """One source of the defaults: the settings take InputLimits' own, field by field."""
    for field in dataclasses.fields(InputLimits):
        assert Settings.model_fields[field.name].default == field.default, field.name


def test_environment_is_read(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CAPLAN_MAX_CELLS", "1234")
    monkeypatch.setenv("CAPLAN_MAX_OBSTACLES", "5")
    monkeypatch.setenv("CAPLAN_MAX_EVENTS", "6")
    monkeypatch.setenv("CAPLAN_MAX_BODY_BYTES", "777")
    monkeypatch.setenv("CAPLAN_PLAN_TIMEOUT_S", "2.5")
    monkeypatch.setenv("CAPLAN_PLUGINS_ALLOW", "caplan-wind, neighborhoods:hex")
    monkeypatch.setenv("CAPLAN_PLUGINS_DENY", "caplan-bad")
    monkeypatch.setenv("CAPLAN_CORS_ORIGINS", "https://a.example,https://b.example")
    get_settings.cache_clear()
    try:
        s = get_settings()
        assert get_settings() is s  # read once
    finally:
        get_settings.cache_clear()
    assert s.limits() == InputLimits(max_cells=1234, max_obstacles=5, max_events=6)
    assert s.max_body_bytes == 777 and s.plan_timeout_s == 2.5
    options = s.registry_options()
    assert options.allow == frozenset({"caplan-wind", "neighborhoods:hex"})
    assert options.deny == frozenset({"caplan-bad"})
    assert options.autoload
    assert s.cors_origin_list() == ["https://a.example", "https://b.example"]


def test_autoload_off(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CAPLAN_DISABLE_PLUGIN_AUTOLOAD", "1")
    assert not Settings().registry_options().autoload


def test_bad_values_are_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CAPLAN_PLAN_TIMEOUT_S", "-1")
    with pytest.raises(ValueError, match="plan_timeout_s"):
        Settings()

"""The wrk load script: every body goes in as a Lua long string that its text cannot end."""

from __future__ import annotations

from benchmarks.load import _lua_string, paper_scenarios, wrk_script


def test_lua_long_string_level_avoids_the_text() -> None:
    assert _lua_string("abc") == "[[abc]]"
    assert _lua_string("a]]b") == "[=[a]]b]=]"
    assert _lua_string("a]]b]=]c") == "[==[a]]b]=]c]==]"


def test_script_holds_every_scenario_body() -> None:
    bodies = paper_scenarios()
    script = wrk_script(bodies)
    for body in bodies.values():
        assert body.decode() in script
    assert 'wrk.format("POST", "/v1/plan"' in script

"""Plugin discovery: entry points found, then loaded, then checked - one small step each.

Built-in plugins come through the same entry points as anyone else's, so this path runs on every
call. A plugin that fails to import or to validate never takes the program down: it is kept with
its error, listed by ``caplan plugins`` and ``GET /v1/plugins``, and choosing it raises
``BrokenPluginError`` naming the package and the reason.

Operators choose what loads with three environment variables (or the same ``RegistryOptions``):
``CAPLAN_PLUGINS_ALLOW`` and ``CAPLAN_PLUGINS_DENY`` - comma-separated distribution names
(``caplan-wind``) or ``group:name`` pairs (``neighborhoods:wind``) - and
``CAPLAN_DISABLE_PLUGIN_AUTOLOAD=1``, which loads caplan's own built-ins alone.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Iterable
from dataclasses import dataclass
from importlib import metadata
from typing import Any, NamedTuple

from pydantic import BaseModel, ValidationError

from caplan.errors import BrokenPluginError, ScenarioError, UnknownPluginError, format_loc
from caplan.plugin import API_VERSION, GROUPS, MultiPlannerPlugin, Plugin

__all__ = [
    "BUILTIN_DISTRIBUTION",
    "LoadedPlugin",
    "PluginEntry",
    "Registry",
    "RegistryOptions",
    "check_plugin_class",
    "default_registry",
    "discover",
    "find_entries",
    "load_entry",
    "short_group",
]

BUILTIN_DISTRIBUTION = "caplan"


class PluginEntry(NamedTuple):
    """An entry point as found, before anything is imported."""

    group: str
    name: str
    value: str  # "module:attr"
    distribution: str
    version: str

    @property
    def display_name(self) -> str:
        return f"{self.distribution}[{short_group(self.group)}:{self.name}]"


class LoadedPlugin(NamedTuple):
    entry: PluginEntry
    cls: type[Plugin] | None
    error: str | None  # None when usable
    status: str  # "ok", "broken", "disabled"

    def describe(self) -> dict[str, Any]:
        """A JSON-ready listing row: group, name, description, parameters, source, status."""
        parameters: dict[str, Any] | None = None
        if self.cls is not None:
            try:
                parameters = self.cls.Params.model_json_schema()
            except Exception as exc:  # a Params model pydantic cannot describe: say so, go on
                parameters = {"error": f"no JSON schema: {type(exc).__name__}: {exc}"}
        row: dict[str, Any] = {
            "group": self.entry.group,
            "name": self.entry.name,
            "description": self.cls.description if self.cls else None,
            "parameters": parameters,
            "source": f"{self.entry.distribution} {self.entry.version} ({self.entry.value})",
            "distribution": self.entry.distribution,
            "status": self.status,
            "error": self.error,
            "agents": self.plans_agents(),
        }
        return row

    def plans_agents(self) -> bool | None:
        """For a usable planner: whether it plans a fleet (``agents``) rather than one robot,
        so a client can offer each kind where it fits; None for anything else."""
        if self.cls is None or self.entry.group != "caplan.planners":
            return None
        return issubclass(self.cls, MultiPlannerPlugin)


def short_group(group: str) -> str:
    return group.removeprefix("caplan.")


@dataclass(frozen=True)
class RegistryOptions:
    allow: frozenset[str] | None = None  # None: everything installed
    deny: frozenset[str] = frozenset()
    autoload: bool = True  # False: caplan's built-ins only

    @classmethod
    def from_env(cls, environ: dict[str, str] | None = None) -> RegistryOptions:
        env = os.environ if environ is None else environ

        def names(key: str) -> frozenset[str] | None:
            raw = env.get(key, "").strip()
            return frozenset(p.strip() for p in raw.split(",") if p.strip()) if raw else None

        disable = env.get("CAPLAN_DISABLE_PLUGIN_AUTOLOAD", "").strip().lower()
        return cls(
            allow=names("CAPLAN_PLUGINS_ALLOW"),
            deny=names("CAPLAN_PLUGINS_DENY") or frozenset(),
            autoload=disable not in {"1", "true", "yes", "on"},
        )

    def refusal(self, entry: PluginEntry) -> str | None:
        """Why this entry is not loaded, or None when it is."""
        if entry.distribution == BUILTIN_DISTRIBUTION:
            return None
        keys = {entry.distribution, f"{short_group(entry.group)}:{entry.name}"}
        if not self.autoload:
            return "not loaded: CAPLAN_DISABLE_PLUGIN_AUTOLOAD is set (built-ins only)"
        if keys & self.deny:
            return "not loaded: denied by CAPLAN_PLUGINS_DENY"
        if self.allow is not None and not keys & self.allow:
            return "not loaded: not in CAPLAN_PLUGINS_ALLOW"
        return None


def find_entries(groups: Iterable[str] = GROUPS) -> list[PluginEntry]:
    """Every entry point in caplan's groups, sorted, nothing imported."""
    # One scan of the installed distributions for all groups: each scan reads every
    # distribution's entry_points.txt (~20 ms per group on a full environment).
    everything = metadata.entry_points()
    names: dict[int, tuple[str, str]] = {}  # per distribution object: (name, version)
    found: list[PluginEntry] = []
    for group in groups:
        for ep in everything.select(group=group):
            dist_name, version = _distribution_of(ep, names)
            found.append(PluginEntry(group, ep.name, ep.value, dist_name, version))
    # Built-ins first, so a third party cannot shadow them; then by distribution for determinism.
    found.sort(
        key=lambda e: (e.group, e.name, e.distribution != BUILTIN_DISTRIBUTION, e.distribution)
    )
    return found


def _distribution_of(ep: metadata.EntryPoint, seen: dict[int, tuple[str, str]]) -> tuple[str, str]:
    """The name and version of the distribution that declares ``ep`` (its METADATA read once)."""
    dist = getattr(ep, "dist", None)
    if dist is None:
        return "unknown", "?"
    key = id(dist)
    if key not in seen:
        seen[key] = (dist.metadata["Name"], dist.version)
    return seen[key]


def _import(entry: PluginEntry) -> Any:
    ep = metadata.EntryPoint(name=entry.name, value=entry.value, group=entry.group)
    return ep.load()


def _what(obj: Any) -> str:
    """A stable description of what an entry point gave (no memory addresses)."""
    where = f"{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', '?')}"
    if isinstance(obj, type):
        kinds = [b.__name__ for b in GROUPS.values() if issubclass(obj, b)]
        return f"class {where}" + (f" (a {kinds[0]})" if kinds else "")
    if callable(obj):
        return f"{type(obj).__name__} {where}"
    return f"a value of type {type(obj).__name__}"


def check_plugin_class(obj: Any, group: str, name: str) -> str | None:
    """Why ``obj`` is not a valid plugin of ``group`` registered as ``name``, or None if it is."""
    base = GROUPS[group]
    if not (isinstance(obj, type) and issubclass(obj, base)):
        return f"expected a subclass of caplan.plugin.{base.__name__}, got {_what(obj)}"
    if obj.name and obj.name != name:
        return f"class declares name {obj.name!r} but is registered as {name!r}"
    if not obj.description.strip():
        return "has no description (a one-line `description` class attribute is required)"
    if not (isinstance(obj.Params, type) and issubclass(obj.Params, BaseModel)):
        return "Params must be a pydantic BaseModel subclass"
    if obj.api_version != API_VERSION:
        return (
            f"written for caplan plugin API {obj.api_version!r}, this caplan speaks {API_VERSION} "
            "(update the plugin, or use a caplan that speaks its API)"
        )
    return None


def load_entry(entry: PluginEntry, options: RegistryOptions) -> LoadedPlugin:
    refusal = options.refusal(entry)
    if refusal is not None:
        return LoadedPlugin(entry, None, refusal, "disabled")
    try:
        obj = _import(entry)
    except (Exception, SystemExit) as exc:  # foreign import-time failures are reported, not raised
        return LoadedPlugin(entry, None, f"failed to import: {type(exc).__name__}: {exc}", "broken")
    try:
        problem = check_plugin_class(obj, entry.group, entry.name)
    except Exception as exc:  # e.g. a `description` that is not a string
        problem = f"failed validation: {type(exc).__name__}: {exc}"
    if problem is not None:
        return LoadedPlugin(entry, None, problem, "broken")
    return LoadedPlugin(entry, obj, None, "ok")


class Registry:
    """The plugins this process can use, found once and imported when first asked for.

    ``Registry(plugins)`` takes plugins already loaded; ``Registry.lazy(entries, options)``
    takes entry points and imports one only when a lookup names it (``get``, ``build``,
    ``distribution_of``), a group when ``names`` or ``group`` lists it, and all of them when
    ``plugins`` or ``describe`` is read. Either way the same choice is made for every
    (group, name): the first usable one in entry order, later usable ones marked duplicates.
    """

    def __init__(self, plugins: Iterable[LoadedPlugin] = ()) -> None:
        rows = list(plugins)
        self._entries: list[PluginEntry] = [p.entry for p in rows]
        self._rows: list[LoadedPlugin | None] = list(rows)
        self._options = RegistryOptions()
        self._index()

    @classmethod
    def lazy(cls, entries: Iterable[PluginEntry], options: RegistryOptions) -> Registry:
        """A registry over ``entries`` that imports nothing until a plugin is asked for."""
        registry = cls()
        registry._entries = list(entries)
        registry._rows = [None] * len(registry._entries)
        registry._options = options
        registry._index()
        return registry

    def _index(self) -> None:
        self._by_key: dict[tuple[str, str], list[int]] = {}
        for i, entry in enumerate(self._entries):
            self._by_key.setdefault((entry.group, entry.name), []).append(i)
        self._chosen: dict[tuple[str, str], LoadedPlugin] = {}

    def _resolve(self, key: tuple[str, str]) -> LoadedPlugin | None:
        """The plugin chosen for ``key``, importing its candidates (None: no entry has it)."""
        if key in self._chosen:
            return self._chosen[key]
        winner: LoadedPlugin | None = None
        for i in self._by_key.get(key, ()):
            plugin = self._rows[i]
            if plugin is None:
                plugin = load_entry(self._entries[i], self._options)
            if winner is None:
                winner = plugin
            elif plugin.status == "ok" and winner.status == "ok":
                plugin = plugin._replace(
                    cls=None,
                    status="broken",
                    error=f"duplicate name: {winner.entry.display_name} already provides it",
                )
            elif winner.status != "ok" and plugin.status == "ok":
                winner = plugin
            self._rows[i] = plugin
        if winner is not None:
            self._chosen[key] = winner
        return winner

    def _resolve_group(self, group: str) -> None:
        for key in self._by_key:
            if key[0] == group:
                self._resolve(key)

    @property
    def plugins(self) -> list[LoadedPlugin]:
        """Every plugin found, in entry order, all of them imported."""
        for key in self._by_key:
            self._resolve(key)
        return [p for p in self._rows if p is not None]

    def group(self, group: str) -> list[LoadedPlugin]:
        """The plugins of one group, in entry order, only that group imported."""
        self._resolve_group(group)
        rows = zip(self._entries, self._rows, strict=True)
        return [p for e, p in rows if e.group == group and p is not None]

    def names(self, group: str) -> list[str]:
        self._resolve_group(group)
        return sorted(n for (g, n), p in self._chosen.items() if g == group and p.status == "ok")

    def distribution_of(self, group: str, name: str) -> str | None:
        """The distribution that provides plugin ``name`` of ``group`` (None: no such plugin)."""
        plugin = self._resolve((group, name))
        return None if plugin is None else plugin.entry.distribution

    def get(self, group: str, name: str, *, field: str | None = None) -> type[Plugin]:
        plugin = self._resolve((group, name))
        if plugin is None:
            known = ", ".join(self.names(group)) or "none"
            raise UnknownPluginError(
                f"no {short_group(group)} plugin named {name!r} is installed (known: {known})",
                field=field,
            )
        if plugin.cls is None:
            cls = BrokenPluginError if plugin.status == "broken" else UnknownPluginError
            raise cls(
                f"{short_group(group)} plugin {name!r} from {plugin.entry.distribution} "
                f"cannot be used: {plugin.error}",
                field=field,
            )
        return plugin.cls

    def build(self, group: str, name: str, params: dict[str, Any], *, field: str) -> Plugin:
        """The plugin ``name`` of ``group`` built with ``params`` validated into its Params."""
        cls = self.get(group, name, field=f"{field}.name")
        try:
            validated = cls.Params.model_validate(params)
        except ValidationError as exc:
            err = exc.errors(include_url=False)[0]
            where = format_loc((field, *err["loc"]))
            raise ScenarioError(
                f"{err['msg']} (plugin {name!r}, got {err.get('input')!r})", field=where
            ) from None
        try:
            return cls(validated)
        except Exception as exc:  # foreign constructor failures become input errors
            raise ScenarioError(
                f"plugin {name!r} rejected its parameters: {exc}", field=field
            ) from None

    def describe(self) -> list[dict[str, Any]]:
        return [p.describe() for p in self.plugins]


def discover(options: RegistryOptions | None = None, *, lazy: bool = True) -> Registry:
    """Find every plugin (entries -> load -> check); by default each is imported when first used.

    ``lazy=False`` imports and checks all of them now (a service lists them all anyway).
    """
    options = options or RegistryOptions.from_env()
    if lazy:
        return Registry.lazy(find_entries(), options)
    return Registry([load_entry(entry, options) for entry in find_entries()])


@functools.cache
def _cached(options: RegistryOptions) -> Registry:
    return discover(options)


def default_registry() -> Registry:
    """The registry for the current environment, loaded once per process and options."""
    return _cached(RegistryOptions.from_env())

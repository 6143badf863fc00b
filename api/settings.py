"""Service settings, read from ``CAPLAN_*`` environment variables (pydantic-settings).

Every limit a client could push against is a setting here; ``limits()`` and ``registry_options()``
turn them into the library's own ``InputLimits`` and ``RegistryOptions``, so the library and the
service enforce the same rules.
"""

from __future__ import annotations

import dataclasses
import functools
import os

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from caplan.limits import InputLimits
from caplan.registry import RegistryOptions

__all__ = ["Settings", "get_settings"]


# The library's InputLimits holds the defaults; the settings only make them settable.
_LIMITS = InputLimits()


def _cpus() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class Settings(BaseSettings):
    """What an operator can set; each field is ``CAPLAN_<NAME>`` in the environment."""

    model_config = SettingsConfigDict(env_prefix="CAPLAN_", extra="ignore", frozen=True)

    max_cells: int = Field(
        default=_LIMITS.max_cells, ge=1, description="largest grid, width x height"
    )
    max_obstacles: int = Field(
        default=_LIMITS.max_obstacles, ge=0, description="most obstacles in a scenario"
    )
    max_events: int = Field(
        default=_LIMITS.max_events, ge=0, description="most events in a scenario"
    )
    max_hazards: int = Field(
        default=_LIMITS.max_hazards, ge=0, description="most hazard rasters in a scenario"
    )
    max_time: int = Field(
        default=_LIMITS.max_time, ge=1, description="largest limits.max_time accepted"
    )
    max_members: int = Field(
        default=_LIMITS.max_members, ge=1, description="most ensemble members (K) accepted"
    )
    max_agents: int = Field(
        default=_LIMITS.max_agents, ge=1, description="most agents in a scenario (SPEC 11)"
    )
    max_body_bytes: int = Field(default=8 * 1024 * 1024, ge=1, description="largest request body")
    max_json_depth: int = Field(default=32, ge=2, description="deepest JSON nesting accepted")
    plan_timeout_s: float = Field(default=10.0, gt=0, description="deadline of one request, s")
    plan_concurrency: int = Field(
        default_factory=_cpus, ge=1, description="plans run at once per worker process"
    )
    plugins_allow: str = Field(default="", description="comma-separated; empty: all installed")
    plugins_deny: str = Field(default="", description="comma-separated plugins never loaded")
    disable_plugin_autoload: bool = Field(default=False, description="built-in plugins only")
    warm_up: bool = Field(default=True, description="compile the kernels at start")
    cors_origins: str = Field(default="", description="comma-separated origins; empty: CORS off")
    host: str = Field(default="127.0.0.1", description="default of caplan serve --host")
    port: int = Field(default=8000, ge=0, le=65535, description="default of caplan serve --port")
    workers: int = Field(default=1, ge=1, description="default of caplan serve --workers")
    keep_alive_s: float = Field(
        default=75.0,
        gt=0,
        description="how long an idle keep-alive connection stays open, s; longer than clients' "
        "pool expiry, so a client never reuses a connection the server is closing",
    )

    def limits(self) -> InputLimits:
        """The library's limits with every field taken from the setting of the same name."""
        fields = dataclasses.fields(InputLimits)
        return InputLimits(**{field.name: getattr(self, field.name) for field in fields})

    def registry_options(self) -> RegistryOptions:
        # Reuse the library's own parsing of the three plugin variables.
        return RegistryOptions.from_env(
            {
                "CAPLAN_PLUGINS_ALLOW": self.plugins_allow,
                "CAPLAN_PLUGINS_DENY": self.plugins_deny,
                "CAPLAN_DISABLE_PLUGIN_AUTOLOAD": "1" if self.disable_plugin_autoload else "",
            }
        )

    def cors_origin_list(self) -> list[str]:
        return [o.strip() for o in self.cors_origins.split(",") if o.strip()]


@functools.cache
def get_settings() -> Settings:
    """The settings of this process, read once (tests call ``get_settings.cache_clear()``)."""
    return Settings()

"""The exceptions caplan raises.

    CaplanError                      every error caplan raises on purpose
     ├── ScenarioError               the input is wrong (code INVALID_SCENARIO, START_OCCUPIED, ...)
     │    └── LimitExceeded          the input is bigger than a configured limit (TOO_LARGE)
     ├── PluginError                 a plugin cannot be used
     │    ├── UnknownPluginError     no plugin of that name is installed or allowed (UNKNOWN_PLUGIN)
     │    └── BrokenPluginError      it is installed but failed to load or validate (PLUGIN_BROKEN)
     └── PlanningTimeout            the deadline passed before the plan was done (TIMEOUT)

Every error carries a stable ``code``, the ``field`` it is about as a dotted path such as
``obstacles[2].rate`` (``None`` when it is about no single field) and a message meant for a person.
"""

from __future__ import annotations

import time
from typing import Any

__all__ = [
    "BrokenPluginError",
    "CaplanError",
    "LimitExceeded",
    "PlanningTimeout",
    "PluginError",
    "ScenarioError",
    "UnknownPluginError",
    "format_loc",
]


class CaplanError(Exception):
    """Base of every error caplan raises on purpose."""

    code: str = "ERROR"

    def __init__(
        self,
        message: str,
        *,
        field: str | None = None,
        code: str | None = None,
        details: list[dict[str, Any]] | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.field = field
        if code is not None:
            self.code = code
        self.details = details or []

    def __str__(self) -> str:
        return f"{self.field}: {self.message}" if self.field else self.message

    def to_dict(self) -> dict[str, Any]:
        """The JSON error body used by the CLI and the service."""
        body: dict[str, Any] = {"code": self.code, "message": self.message, "field": self.field}
        if self.details:
            body["details"] = self.details
        return body


class ScenarioError(CaplanError):
    """The scenario (or another input) does not follow the contract."""

    code = "INVALID_SCENARIO"


class LimitExceeded(ScenarioError):
    """The input is larger than a configured limit."""

    code = "TOO_LARGE"


class PluginError(CaplanError):
    """A plugin cannot be used."""

    code = "PLUGIN_ERROR"


class UnknownPluginError(PluginError):
    code = "UNKNOWN_PLUGIN"


class BrokenPluginError(PluginError):
    code = "PLUGIN_BROKEN"


class PlanningTimeout(CaplanError):
    code = "TIMEOUT"

    def __init__(
        self, message: str = "planning did not finish within the deadline", **context: Any
    ) -> None:
        super().__init__(message, **context)

    @classmethod
    def check(cls, deadline: float | None) -> None:
        """Raise if ``deadline`` (a ``time.monotonic()`` value, None = none) has passed."""
        if deadline is not None and time.monotonic() > deadline:
            raise cls()


def format_loc(loc: tuple[int | str, ...] | list[int | str]) -> str:
    """Turn a pydantic location such as ``("obstacles", 2, "rate")`` into ``obstacles[2].rate``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out

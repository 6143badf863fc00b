"""Request and response models of the service that are not part of the library's contract."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from caplan.result import Interval, Result
from caplan.scenario import MAX_STEPS, Scenario

from .errors import ErrorDetail

__all__ = [
    "Health",
    "IntervalLine",
    "PluginRow",
    "PredictAnswer",
    "PredictRequest",
    "ResultLine",
    "StreamErrorLine",
]


class PredictRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")

    scenario: Scenario
    # The one declaration of what ``at`` may be: api/jobs.py validates the body against it.
    at: int = Field(
        ge=0, le=MAX_STEPS, strict=True, description="the time step to predict, 0 to 10^12"
    )
    probability: bool = Field(
        default=False,
        description="answer P(occupied at T) per cell: the fraction of ensemble members (SPEC 10)",
    )


class PredictAnswer(BaseModel):
    time: int
    occupied: list[str] | None = Field(
        default=None, description="one string per row: '@' occupied, '.' free"
    )
    probability: list[list[float]] | None = Field(
        default=None, description="with probability: true, the fraction of members per cell"
    )


class PluginRow(BaseModel):
    group: str
    name: str
    description: str | None
    parameters: dict[str, Any] | None = Field(description="JSON schema of the parameters")
    source: str
    distribution: str
    status: Literal["ok", "broken", "disabled"]
    error: str | None
    agents: bool | None = Field(
        default=None,
        description="planners: true if it plans many agents (a scenario with agents), false if "
        "one robot; null for other plugins and broken ones",
    )


class Health(BaseModel):
    status: Literal["ok"]
    version: str
    plugins: dict[str, int] = Field(description="count of plugins by status")
    warm_up_s: float = Field(description="seconds spent compiling kernels at start")
    uptime_s: float
    pid: int = Field(description="the worker process that answered (several with --workers)")


class IntervalLine(BaseModel):
    """A line of ``/v1/plan/stream``: one interval, sent as soon as it is planned."""

    type: Literal["interval"]
    index: int = Field(description="0, 1, 2, ... in planning order")
    interval: Interval


class ResultLine(BaseModel):
    """The last line of a stream that finished: the whole result, as ``/v1/plan`` answers it."""

    type: Literal["result"]
    result: Result


class StreamErrorLine(BaseModel):
    """The last line of a stream that failed after it started (e.g. TIMEOUT)."""

    type: Literal["error"]
    error: ErrorDetail

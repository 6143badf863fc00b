"""The scenario: the input contract of SPEC sections 1-5, as pydantic models.

The models check what one field can check on its own (types, signs, row shapes, characters).
Checks that need several fields at once - a start inside the grid, a seed on the grid, a plugin
that exists - are made when the scenario is compiled into a world (``caplan.world``), where the
grid is known; they raise ``ScenarioError`` naming the field the same way.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from fractions import Fraction
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from caplan.errors import ScenarioError, format_loc

__all__ = [
    "BLOCKED_CHARS",
    "DEFAULT_MULTI_PLANNER",
    "MAX_RATE",
    "MAX_STEPS",
    "PASSABLE_CHARS",
    "AddObstacleEvent",
    "Agent",
    "Cell",
    "Event",
    "Grid",
    "Hazard",
    "Limits",
    "MoveGoalEvent",
    "Multi",
    "Obstacle",
    "PlannerSpec",
    "PluginSpec",
    "Robot",
    "Scenario",
    "check_own_goals",
    "check_time",
    "load_scenario",
    "rate_fraction",
]

PASSABLE_CHARS = frozenset(".GS")
BLOCKED_CHARS = frozenset("@OTW")
_GRID_BYTES = "".join(sorted(PASSABLE_CHARS | BLOCKED_CHARS)).encode("ascii")


def _all_grid_chars(rows: list[str]) -> bool:
    """Whether every character of ``rows`` is a grid character (one pass in C over all rows)."""
    joined = "".join(rows)
    return joined.isascii() and not joined.encode("ascii").translate(None, _GRID_BYTES)


def _raise_first_bad_row(rows: list[str], width: int) -> None:
    """Raise the error naming the first row of the wrong length or with a foreign character."""
    allowed = PASSABLE_CHARS | BLOCKED_CHARS
    for y, row in enumerate(rows):
        if len(row) != width:
            raise PydanticCustomError(
                "invalid_grid",
                "row {row} has {got} characters, expected {want} like row 0",
                {"row": y, "got": len(row), "want": width},
            )
        bad = set(row) - allowed
        if bad:
            x = next(i for i, ch in enumerate(row) if ch in bad)
            raise PydanticCustomError(
                "invalid_grid",
                "row {row}, column {col}: character '{char}' is not one of . G S (passable) "
                "or @ O T W (wall)",
                {"row": y, "col": x, "char": row[x]},
            )


Cell = tuple[int, int]
"""A cell ``[x, y]``: x is the column, y the row (row 0 first)."""

# Bounds that keep every occupancy time inside int64 (NEVER is 2**62); no real scenario nears them.
MAX_RATE = 1_000_000  # one step of it already covers any grid within the cell limits
MAX_STEPS = 10**12  # appears_at, max_extent, and a hazard's arrival / per_step
DEFAULT_MULTI_PLANNER = "prioritized"  # planner.name when agents are given and none is named


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=False)


class PluginSpec(BaseModel):
    """A plugin chosen by name, with its parameters inline: ``{"name": "moore", "range": 2}``.

    A bare string ``"moore"`` means the same as ``{"name": "moore"}``.
    """

    model_config = ConfigDict(extra="allow")

    name: str = Field(min_length=1, max_length=200)

    @model_validator(mode="before")
    @classmethod
    def _from_name(cls, value: Any) -> Any:
        if isinstance(value, str):
            return {"name": value}
        return value

    @property
    def params(self) -> dict[str, Any]:
        return dict(self.model_extra or {})


def _spec(name: str) -> PluginSpec:
    return PluginSpec(name=name)


class Grid(_Model):
    """Static walls: ``walls`` rows in MovingAI characters, or ``width``/``height``/``blocked``."""

    walls: list[str] | None = Field(
        default=None, description="height rows of width characters; . G S passable, @ O T W walls"
    )
    width: int | None = Field(default=None, ge=1)
    height: int | None = Field(default=None, ge=1)
    blocked: list[Cell] | None = None
    resolution: float | None = Field(
        default=None,
        gt=0,
        allow_inf_nan=False,
        description="optional: metres (or map units) per cell, as in a ROS map YAML",
    )
    origin: tuple[float, float] | tuple[float, float, float] | None = Field(
        default=None,
        description="optional: world [x, y] or [x, y, yaw] of the lower-left corner of the "
        "last row's first cell (ROS map_server convention); needs resolution",
    )

    @field_validator("origin")
    @classmethod
    def _origin_finite(cls, value: tuple[float, ...] | None) -> tuple[float, ...] | None:
        if value is not None and not all(math.isfinite(v) for v in value):
            raise PydanticCustomError("invalid_grid", "origin values must be finite numbers")
        return value

    @field_validator("walls")
    @classmethod
    def _rows_well_formed(cls, rows: list[str] | None) -> list[str] | None:
        if rows is None:
            return rows
        if not rows:
            raise PydanticCustomError("invalid_grid", "walls must have at least one row")
        width = len(rows[0])
        if width == 0:
            raise PydanticCustomError("invalid_grid", "row 0 is empty; rows need width >= 1")
        lengths = set(map(len, rows))
        if lengths != {width} or not _all_grid_chars(rows):
            _raise_first_bad_row(rows, width)  # the slow scan, only to name the bad place
        return rows

    @model_validator(mode="after")
    def _one_form(self) -> Grid:
        if self.walls is not None:
            if self.blocked is not None:
                raise PydanticCustomError(
                    "invalid_grid", "give either walls or width/height/blocked, not both"
                )
            h, w = len(self.walls), len(self.walls[0])
            if (self.width is not None and self.width != w) or (
                self.height is not None and self.height != h
            ):
                raise PydanticCustomError(
                    "invalid_grid",
                    "width/height ({width}x{height}) disagree with walls ({w}x{h})",
                    {"width": self.width, "height": self.height, "w": w, "h": h},
                )
            self.width, self.height = w, h
        elif self.width is None or self.height is None:
            raise PydanticCustomError(
                "invalid_grid", "give walls, or width and height (with optional blocked)"
            )
        if self.origin is not None and self.resolution is None:
            raise PydanticCustomError(
                "invalid_grid", "origin needs resolution (the size of a cell in world units)"
            )
        return self

    @property
    def shape(self) -> tuple[int, int]:
        assert self.width is not None and self.height is not None
        return self.height, self.width


Rate = Annotated[float, Field(gt=0, le=MAX_RATE, allow_inf_nan=False)]
Step = Annotated[int, Field(ge=0, le=MAX_STEPS)]
Raster = list[list[float | None]]


class Obstacle(_Model):
    """An obstacle that spreads like a cellular automaton from its seed cells.

    In an ensemble (SPEC section 10) ``rate`` and ``appears_at`` may each be a list with one
    value per member.
    """

    id: str | None = Field(default=None, description="defaults to the obstacle's list position")
    cells: list[Cell] = Field(min_length=1, description="the seed, any shape")
    rate: Rate | list[Rate] = Field(
        union_mode="left_to_right",
        description="neighbourhood steps per time step, taken as the exact decimal written; "
        "in an ensemble, a list of one rate per member",
    )
    neighborhood: PluginSpec = Field(default_factory=lambda: _spec("moore"))
    appears_at: Step | list[Step] = Field(
        default=0,
        union_mode="left_to_right",
        description="first time step of the seed; in an ensemble, a list of one per member",
    )
    max_extent: int | None = Field(default=None, ge=0, le=MAX_STEPS)
    through_walls: bool = True

    @field_validator("id", mode="before")
    @classmethod
    def _id_as_text(cls, value: Any) -> Any:
        if isinstance(value, int) and not isinstance(value, bool):
            return str(value)
        return value


def check_own_goals(goals: Sequence[Sequence[Cell]]) -> None:
    """With ``multi.at_goal`` ``stay`` no two agents may have the same single goal (SPEC 11):
    one of them could never arrive. ``goals[i]`` is agent i's list of goals."""
    owner: dict[tuple[int, int], int] = {}
    for i, own in enumerate(goals):
        if len(own) != 1:
            continue
        cell = (int(own[0][0]), int(own[0][1]))
        if cell in owner:
            raise ScenarioError(
                f"goal {list(cell)} is also agents[{owner[cell]}]'s only goal; with "
                "multi.at_goal 'stay' each agent needs a goal of its own",
                field=f"agents[{i}].goal",
            )
        owner[cell] = i


def check_time(at: object, field: str = "at") -> int:
    """A time step given outside a scenario (``predict --at``, ``?at=``): an int 0..MAX_STEPS."""
    if isinstance(at, bool) or not isinstance(at, int) or not 0 <= at <= MAX_STEPS:
        raise ScenarioError(
            f"{field} must be an integer time step from 0 to {MAX_STEPS}, got {at!r}", field=field
        )
    return at


@functools.lru_cache(maxsize=4096)  # Fraction from text is ~10 us; a plan has many obstacles
def rate_fraction(rate: float) -> Fraction:
    """The rate as the exact decimal it was written as (``0.1`` is 1/10, not a binary float)."""
    if not math.isfinite(rate) or rate <= 0:
        raise ValueError(f"rate must be a finite number > 0, got {rate!r}")
    return Fraction(repr(float(rate)))


def _check_raster(rows: Raster, what: str) -> Raster:
    """A rectangular raster of arrival times >= 0 (None = never reached)."""
    if not rows:
        raise PydanticCustomError(
            "invalid_hazard", "{what} must have at least one row", {"what": what}
        )
    width = len(rows[0])
    for y, row in enumerate(rows):
        if len(row) != width:
            raise PydanticCustomError(
                "invalid_hazard",
                "{what} row {row} has {got} values, expected {want} like row 0",
                {"what": what, "row": y, "got": len(row), "want": width},
            )
        for x, v in enumerate(row):
            if v is not None and not (math.isfinite(v) and v >= 0):
                raise PydanticCustomError(
                    "invalid_hazard",
                    "{what} row {row}, column {col} is {value}; arrival times are >= 0 "
                    "(use null for never reached)",
                    {"what": what, "row": y, "col": x, "value": v},
                )
    return rows


def _check_raster_steps(rows: Raster, per_step: float, what: str) -> None:
    # arrival / per_step becomes an int64 step; a huge quotient would wrap around.
    cap = MAX_STEPS * per_step
    if max((abs(v) for row in rows for v in row if v is not None), default=0) <= cap:
        return
    for y, row in enumerate(rows):
        for x, v in enumerate(row):
            if v is not None and abs(v) > cap:
                raise PydanticCustomError(
                    "invalid_hazard",
                    "{what} row {row}, column {col} is {value}, which at per_step "
                    "{per_step} is more than {cap} steps away; use null for never",
                    {
                        "what": what,
                        "row": y,
                        "col": x,
                        "value": v,
                        "per_step": per_step,
                        "cap": MAX_STEPS,
                    },
                )


class Hazard(_Model):
    """An occupancy time given directly (fire arrival, flood inundation), in the model's unit.

    ``arrival`` is one raster; in an ensemble ``members`` gives one raster per member instead.
    """

    id: str | None = None
    arrival: Raster | None = Field(default=None, min_length=1)
    members: list[Raster] | None = Field(
        default=None, min_length=1, description="in an ensemble: one arrival raster per member"
    )
    per_step: float = Field(gt=0, allow_inf_nan=False, description="model units per time step")

    @model_validator(mode="before")
    @classmethod
    def _one_form_given(cls, value: Any) -> Any:
        if isinstance(value, dict) and "arrival" not in value and "members" not in value:
            raise PydanticCustomError(
                "missing",
                "Field required: give arrival (one raster) or members (one per member)",
                {"suffix": "arrival"},
            )
        return value

    @field_validator("arrival")
    @classmethod
    def _rectangular(cls, rows: Raster | None) -> Raster | None:
        return None if rows is None else _check_raster(rows, "arrival")

    @field_validator("members")
    @classmethod
    def _members_rectangular(cls, members: list[Raster] | None) -> list[Raster] | None:
        if members is None:
            return None
        for i, rows in enumerate(members):
            _check_raster(rows, f"member {i}")
        return members

    @model_validator(mode="after")
    def _steps_in_range(self) -> Hazard:
        if (self.arrival is None) == (self.members is None):
            raise PydanticCustomError(
                "invalid_hazard", "give either arrival (one raster) or members (one per member)"
            )
        for what, rows in self.rasters_named():
            _check_raster_steps(rows, self.per_step, what)
        return self

    def rasters_named(self) -> list[tuple[str, Raster]]:
        """Each raster with its name in messages: ``arrival``, or ``member i``."""
        if self.arrival is not None:
            return [("arrival", self.arrival)]
        return [(f"member {i}", rows) for i, rows in enumerate(self.members or [])]


class Robot(_Model):
    neighborhood: PluginSpec = Field(default_factory=lambda: _spec("moore"))
    corner_cutting: bool = False
    margin: int = Field(
        default=0,
        ge=0,
        le=MAX_STEPS,
        description="time steps the robot keeps ahead of everything that spreads (SPEC 9)",
    )


class AddObstacleEvent(_Model):
    at: int = Field(ge=0)
    type: Literal["add_obstacle"]
    obstacle: Obstacle


class MoveGoalEvent(_Model):
    at: int = Field(ge=0)
    type: Literal["move_goal"]
    goal: Cell


Event = Annotated[AddObstacleEvent | MoveGoalEvent, Field(discriminator="type")]


class PlannerSpec(_Model):
    model_config = ConfigDict(extra="allow")

    name: str = Field(
        default="adaptive",
        min_length=1,
        max_length=200,
        description="a planner plugin (caplan.planners): adaptive, exact_time, exact_length, ...",
    )
    heuristic: PluginSpec | None = Field(
        default=None, description="default: the tightest admissible built-in"
    )
    step_policy: PluginSpec = Field(default_factory=lambda: _spec("paper"))
    allow_inadmissible: bool = False
    confidence: float = Field(
        default=1.0,
        gt=0,
        le=1,
        allow_inf_nan=False,
        description="q: plan on T_q, safe cell by cell in at least ceil(q K) members (SPEC 10)",
    )

    @property
    def params(self) -> dict[str, Any]:
        """The planner plugin's own parameters: every key not declared above."""
        return dict(self.model_extra or {})


class Limits(_Model):
    max_time: int = Field(default=10_000, ge=1, description="bound on simulated time")
    max_expansions: int | None = Field(
        default=None,
        ge=1,
        description="optional bound on a planner's search work: the states the agents' "
        "safe-interval searches expand, all together; past it the result is time_limit (SPEC 11)",
    )


def _goal_form(value: Any) -> str:
    """Which form a goal is written in: a list of cells (empty, or its first item a pair) or
    one cell. Choosing the form first keeps the errors about the form the user meant."""
    if isinstance(value, list | tuple) and (not value or isinstance(value[0], list | tuple)):
        return _GOAL_LIST
    return _GOAL_ONE


_GOAL_ONE, _GOAL_LIST = "one-goal", "goal-list"
AgentGoal = Annotated[
    Annotated[Cell, Tag(_GOAL_ONE)] | Annotated[list[Cell], Tag(_GOAL_LIST)],
    Discriminator(_goal_form),
]


class Agent(_Model):
    """One agent of a fleet (SPEC section 11): where it starts and where it may end."""

    id: str | None = Field(
        default=None, max_length=200, description="unique; defaults to the agent's list position"
    )
    start: Cell
    goal: AgentGoal = Field(
        description="one goal [x, y], or a list of goals [[x, y], ...] of which any one will do "
        "(exits)",
    )

    @field_validator("id", mode="before")
    @classmethod
    def _id_as_text(cls, value: Any) -> Any:
        if isinstance(value, int) and not isinstance(value, bool):
            return str(value)
        return value

    @field_validator("goal")
    @classmethod
    def _some_goal(cls, value: Cell | list[Cell]) -> Cell | list[Cell]:
        if isinstance(value, list) and not value:
            raise PydanticCustomError("invalid_agent", "a list of goals needs at least one goal")
        return value

    @property
    def goals(self) -> list[Cell]:
        """The goals as a list, one element for a single goal."""
        return list(self.goal) if isinstance(self.goal, list) else [self.goal]

    def goal_field(self, i: int, j: int) -> str:
        """The field naming goal ``j`` of agent ``i`` as the user wrote it."""
        return f"agents[{i}].goal[{j}]" if isinstance(self.goal, list) else f"agents[{i}].goal"


class Multi(_Model):
    """How a fleet behaves (SPEC section 11); read only when ``agents`` is given."""

    at_goal: Literal["leave", "stay"] = Field(
        default="leave",
        description="leave: an agent occupies its goal at its arrival step and is gone from the "
        "next one (an exit); stay: it stays on its goal for ever (the MAPF benchmarks' rule)",
    )
    order: Literal["given", "far_first"] = Field(
        default="given",
        description="the order prioritized plans the agents in: as listed, or the agent "
        "farthest from its goal first",
    )


class Scenario(_Model):
    """A whole planning problem (SPEC sections 1-5)."""

    name: str | None = None
    description: str | None = None
    ensemble: int = Field(
        default=1, ge=1, description="K: the number of member worlds (SPEC section 10)"
    )
    grid: Grid
    start: Cell | None = Field(default=None, description="the robot's start; not with agents")
    goal: Cell | None = Field(default=None, description="the robot's goal; not with agents")
    agents: list[Agent] | None = Field(
        default=None,
        min_length=1,
        description="many agents instead of start/goal (SPEC section 11)",
    )
    multi: Multi = Field(default_factory=Multi)
    obstacles: list[Obstacle] = Field(default_factory=list)
    hazards: list[Hazard] = Field(default_factory=list)
    robot: Robot = Field(default_factory=Robot)
    events: list[Event] = Field(default_factory=list)
    planner: PlannerSpec = Field(default_factory=PlannerSpec)
    limits: Limits = Field(default_factory=Limits)

    @model_validator(mode="after")
    def _one_robot_or_agents(self) -> Scenario:
        if self.agents is not None:
            if self.start is not None or self.goal is not None:
                raise PydanticCustomError(
                    "invalid_scenario",
                    "give either agents or start and goal, not both",
                    {"field": "agents"},
                )
            return self
        for name in ("start", "goal"):
            if getattr(self, name) is None:
                raise PydanticCustomError(
                    "missing",
                    "Field required: give start and goal (one robot) or agents (many)",
                    {"field": name},
                )
        return self

    @model_validator(mode="after")
    def _agent_ids(self) -> Scenario:
        seen: dict[str, int] = {}
        for i, agent in enumerate(self.agents or []):
            if agent.id is None:
                agent.id = str(i)
            if agent.id in seen:
                raise PydanticCustomError(
                    "invalid_agent",
                    "agent id '{id}' is also agents[{other}]'s; agent ids are unique",
                    {"id": agent.id, "other": seen[agent.id], "field": f"agents[{i}].id"},
                )
            seen[agent.id] = i
        return self

    @model_validator(mode="after")
    def _multi_planner_default(self) -> Scenario:
        # With agents and no planner named, the default is the multi-agent one (SPEC 11).
        if self.agents is not None and "name" not in self.planner.model_fields_set:
            self.planner.name = DEFAULT_MULTI_PLANNER
        return self

    @property
    def robot_start(self) -> Cell:
        """The one robot's start (a scenario without agents has one)."""
        assert self.start is not None, "a scenario with agents has no single start"
        return self.start

    @property
    def robot_goal(self) -> Cell:
        """The one robot's goal (a scenario without agents has one)."""
        assert self.goal is not None, "a scenario with agents has no single goal"
        return self.goal

    @model_validator(mode="after")
    def _fill_ids(self) -> Scenario:
        for i, obstacle in enumerate(self.obstacles):
            if obstacle.id is None:
                obstacle.id = str(i)
        for i, hazard in enumerate(self.hazards):
            if hazard.id is None:
                hazard.id = f"hazard{i}"
        for i, event in enumerate(self.events):
            if isinstance(event, AddObstacleEvent) and event.obstacle.id is None:
                event.obstacle.id = f"event{i}"
        return self

    @model_validator(mode="after")
    def _members_match(self) -> Scenario:
        for where, count in self.member_lists():
            if count != self.ensemble:
                raise PydanticCustomError(
                    "ensemble_length",
                    "{field} has {got} values but ensemble is {k}: give one per member",
                    {"field": where, "got": count, "k": self.ensemble},
                )
        return self

    def member_lists(self) -> list[tuple[str, int]]:
        """Every per-member list in the scenario: its field and its length."""
        found: list[tuple[str, int]] = []
        obstacles = [(f"obstacles[{i}]", o) for i, o in enumerate(self.obstacles)]
        obstacles += [
            (f"events[{i}].obstacle", e.obstacle)
            for i, e in enumerate(self.events)
            if isinstance(e, AddObstacleEvent)
        ]
        for where, ob in obstacles:
            for name in ("rate", "appears_at"):
                value = getattr(ob, name)
                if isinstance(value, list):
                    found.append((f"{where}.{name}", len(value)))
        for i, hz in enumerate(self.hazards):
            if hz.members is not None:
                found.append((f"hazards[{i}].members", len(hz.members)))
        return found


_EVENT_TAGS = frozenset({"add_obstacle", "move_goal"})
# The branches of "one value or one per member" (rate, appears_at), as pydantic tags them.
_SCALAR_TAGS = frozenset({"constrained-float", "constrained-int"})
_LIST_TAGS = frozenset({f"list[{tag}]" for tag in _SCALAR_TAGS})


def _user_loc(loc: tuple[int | str, ...]) -> tuple[int | str, ...]:
    """The path as the user wrote it: a union adds its tag to the path
    (``events[0].move_goal.at``, ``obstacles[0].rate.constrained-float``), which is not a key
    of the input."""
    return tuple(
        part
        for i, part in enumerate(loc)
        if part not in _SCALAR_TAGS | _LIST_TAGS | {_GOAL_ONE, _GOAL_LIST}
        and not (
            i >= 2
            and loc[i - 2] == "events"
            and isinstance(loc[i - 1], int)
            and part in _EVENT_TAGS
        )
    )


def _wrong_branch(err: Any) -> bool:
    """An error of the union branch the input's shape did not choose: a scalar tried as a
    list, or a list tried as one value. The other branch's error is the one that helps."""
    tags = [part for part in err["loc"] if isinstance(part, str)]
    if any(tag in _LIST_TAGS for tag in tags):
        return bool(err["type"] == "list_type")
    if any(tag in _SCALAR_TAGS for tag in tags):
        return isinstance(err.get("input"), list)
    return False


def _describe(err: Any) -> dict[str, Any]:
    ctx = err.get("ctx") or {}
    named = ctx.get("field")  # a cross-field check names its field itself
    field = named or format_loc(_user_loc(tuple(err["loc"])))
    if ctx.get("suffix"):  # a model's check about one of its fields
        field = f"{field}.{ctx['suffix']}" if field else str(ctx["suffix"])
    detail: dict[str, Any] = {"field": field or None, "message": err["msg"], "type": err["type"]}
    if "input" in err and not isinstance(err["input"], dict | list):
        detail["value"] = err["input"]
    return detail


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def load_scenario(data: Scenario | dict[str, Any]) -> Scenario:
    """Validate ``data`` into a ``Scenario``; raise ``ScenarioError`` naming the first bad field."""
    if isinstance(data, Scenario):
        return data
    if not isinstance(data, dict):
        raise ScenarioError(f"a scenario is a JSON object, got {type(data).__name__}")
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        details = [_describe(e) for e in errors if not _wrong_branch(e)] or [
            _describe(e) for e in errors
        ]
        first = details[0]
        code = None
        message = first["message"]
        if "value" in first:
            message = f"{message} (got {_short(first['value'])})"
        if len(details) > 1:
            message += f" (and {len(details) - 1} more problem(s))"
        raise ScenarioError(message, field=first["field"], code=code, details=details) from None

"""caplan.testing: the contract checks pass caplan's built-ins and catch each kind of broken plugin,
naming the plugin, the check and the case."""

from __future__ import annotations

import itertools
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt
import pytest
from pydantic import BaseModel, ConfigDict, Field

import caplan
from caplan.plugin import (
    HeuristicPlugin,
    NeighborhoodPlugin,
    StepContext,
    StepDecision,
    StepPolicyPlugin,
)
from caplan.registry import Registry, RegistryOptions, discover
from caplan.testing import (
    ContractError,
    NotAdmissibleError,
    check_heuristic,
    check_neighborhood,
    check_plugin,
    check_step_policy,
    example_params,
    registry_with,
)

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


@pytest.fixture(scope="module")
def builtins() -> Registry:
    return discover(RegistryOptions(autoload=False))


def builtin(registry: Registry, group: str, name: str) -> Any:
    return registry.get(group, name)


# -- the built-ins pass ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "params"),
    [
        ("moore", {}),
        ("moore", {"range": 3}),
        ("von_neumann", {"range": 2}),
        ("custom", {"offsets": [[2, 1], [-1, 0]]}),
    ],
)
def test_builtin_neighborhoods_pass(builtins: Registry, name: str, params: dict[str, Any]) -> None:
    offsets = check_neighborhood(builtin(builtins, "caplan.neighborhoods", name), params)
    assert offsets.dtype == np.int64 and offsets.shape[1] == 2


@pytest.mark.parametrize(
    ("name", "robot", "cost"),
    [
        ("octile", "moore", "length"),
        ("chebyshev", "moore", "steps"),
        ("manhattan", "von_neumann", "length"),
        ("euclidean", {"name": "moore", "range": 2}, "length"),
        ("zero", "von_neumann", "steps"),
    ],
)
def test_builtin_heuristics_pass(builtins: Registry, name: str, robot: Any, cost: Any) -> None:
    factor = check_heuristic(
        builtin(builtins, "caplan.heuristics", name), robot=robot, cost=cost, registry=builtins
    )
    assert factor <= 1.0


@pytest.mark.parametrize(("name", "params"), [("paper", {}), ("fixed", {"steps": 3})])
def test_builtin_step_policies_pass(builtins: Registry, name: str, params: dict[str, Any]) -> None:
    steps = check_step_policy(
        builtin(builtins, "caplan.step_policies", name), params, registry=builtins
    )
    assert all(isinstance(s, int) and s >= 1 for s in steps)
    if name == "fixed":
        assert set(steps) == {3}


def test_honest_but_inadmissible_heuristic_is_reported_as_such(builtins: Registry) -> None:
    manhattan = builtin(builtins, "caplan.heuristics", "manhattan")
    with pytest.raises(NotAdmissibleError) as err:
        check_heuristic(manhattan, robot="moore", cost="length", registry=builtins)
    assert err.value.factor == pytest.approx(2**0.5)
    assert "'manhattan'" in str(err.value) and "robot='moore'" in str(err.value)


# -- broken neighbourhoods --------------------------------------------------------------------


class _Hood(NeighborhoodPlugin):
    name = "hood"
    description = "a test neighbourhood"
    rows: ClassVar[Any] = [[1, 0], [0, 1]]

    def offsets(self) -> IntArray:
        return np.asarray(self.rows, dtype=np.int64)


def hood(rows: Any, **attrs: Any) -> type[NeighborhoodPlugin]:
    return type("Broken", (_Hood,), {"rows": rows, **attrs})


@pytest.mark.parametrize(
    ("cls", "check", "words"),
    [
        (hood([[1, 0], [0, 0]]), "no (0, 0)", "row 1 is [0, 0]"),
        (hood([[1, 0], [1, 0], [0, 1]]), "no duplicates", "[1, 0] is listed 2 times"),
        (hood([1, 0, 0, 1]), "offsets shape", "expected (n, 2)"),
        (hood(np.zeros((0, 2))), "offsets shape", "n >= 1"),
        (
            type("Floats", (_Hood,), {"offsets": lambda self: np.array([[1.0, 0.0]])}),
            "offsets dtype",
            "integer dtype",
        ),
        (
            type("Listy", (_Hood,), {"offsets": lambda self: [[1, 0]]}),
            "offsets type",
            "numpy array",
        ),
    ],
)
def test_neighborhood_contract_failures(
    cls: type[NeighborhoodPlugin], check: str, words: str
) -> None:
    with pytest.raises(ContractError) as err:
        check_neighborhood(cls)
    assert err.value.check == check
    assert words in err.value.detail
    assert "'hood'" in str(err.value)  # the plugin is named


def test_neighborhood_that_changes_between_calls_fails() -> None:
    counter = itertools.count()

    class Drifting(_Hood):
        def offsets(self) -> IntArray:
            return np.array([[1, 0], [0, 1 + next(counter) % 2]], dtype=np.int64)

    with pytest.raises(ContractError) as err:
        check_neighborhood(Drifting)
    assert err.value.check == "deterministic"


def test_wrong_distance_through_walls_override_fails_naming_the_cell() -> None:
    class Chebyshev4(_Hood):
        rows: ClassVar[Any] = [[1, 0], [-1, 0], [0, 1], [0, -1]]

        def distance_through_walls(self, seeds: npt.NDArray[np.bool_]) -> IntArray | None:
            from scipy import ndimage  # chessboard: right for Moore, wrong for these four moves

            return ndimage.distance_transform_cdt(~seeds, metric="chessboard").astype(np.int64)

    with pytest.raises(ContractError) as err:
        check_neighborhood(Chebyshev4)
    assert err.value.check == "distance_through_walls"
    assert "bfs_steps over offsets() says" in err.value.detail
    assert "random grid" in err.value.case


def test_declaration_problems_are_contract_errors() -> None:
    with pytest.raises(ContractError, match="no description"):
        check_neighborhood(hood([[1, 0]], description=""))
    with pytest.raises(ContractError, match="plugin API 7"):
        check_neighborhood(hood([[1, 0]], api_version=7))
    with pytest.raises(ContractError, match="Params rejected"):
        check_neighborhood(_Hood, {"surprise": 1})


# -- broken heuristics ------------------------------------------------------------------------


class _Lying(HeuristicPlugin):
    """Overestimates long distances but claims a factor below 1."""

    name = "lying"
    description = "a heuristic whose admissibility_factor lies"

    def estimate(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        return np.where(np.maximum(dx, dy) >= 3, 3.0 * np.maximum(dx, dy), np.maximum(dx, dy))

    def admissibility_factor(self, offsets: IntArray, costs: FloatArray) -> float:
        return 0.5


class _Inconsistent(HeuristicPlugin):
    """Admissible (2 where the true cost is at least 2) but not consistent."""

    name = "inconsistent"
    description = "jumps from 0 to 2 between neighbours"

    def estimate(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        return np.where((dx == 2) & (dy == 0), 2.0, 0.0)


class _Negative(HeuristicPlugin):
    name = "negative"
    description = "below zero"

    def estimate(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        return -np.ones_like(dx)


class _Scalar(HeuristicPlugin):
    name = "scalar"
    description = "one number for every cell"

    def estimate(self, dx: FloatArray, dy: FloatArray) -> FloatArray:
        return np.float64(0.0)  # type: ignore[return-value]


@pytest.mark.parametrize(
    ("cls", "check"),
    [
        (_Lying, "admissibility_factor"),
        (_Inconsistent, "consistent"),
        (_Negative, "estimate finite"),
        (_Scalar, "estimate shape"),
    ],
)
def test_heuristic_contract_failures(
    builtins: Registry, cls: type[HeuristicPlugin], check: str
) -> None:
    with pytest.raises(ContractError) as err:
        check_heuristic(cls, robot="moore", cost="length", registry=builtins)
    assert err.value.check == check
    assert type(err.value) is ContractError  # not NotAdmissibleError: these are real bugs
    assert f"'{cls.name}'" in str(err.value)


def test_heuristic_for_custom_robot_offsets(builtins: Registry) -> None:
    knight = np.array([[1, 2], [2, 1], [-1, 2], [-2, 1], [1, -2], [2, -1], [-1, -2], [-2, -1]])
    zero = builtin(builtins, "caplan.heuristics", "zero")
    assert check_heuristic(zero, robot=knight, cost="steps", registry=builtins) == 0.0
    chebyshev = builtin(builtins, "caplan.heuristics", "chebyshev")
    with pytest.raises(NotAdmissibleError):  # a knight's step covers 2 in Chebyshev distance
        check_heuristic(chebyshev, robot=knight, cost="steps", registry=builtins)


# -- broken step policies ---------------------------------------------------------------------


class _Policy(StepPolicyPlugin):
    name = "policy"
    description = "a test step policy"
    answer: ClassVar[Any] = 1

    def choose(self, ctx: StepContext) -> StepDecision:
        return self.answer  # type: ignore[no-any-return]


def policy(answer: Any) -> type[StepPolicyPlugin]:
    return type("Broken", (_Policy,), {"answer": answer})


@pytest.mark.parametrize(
    ("cls", "check"),
    [
        (policy(0), "steps >= 1"),
        (policy(True), "steps >= 1"),
        (policy(2.5), "steps >= 1"),
        (policy(StepDecision(0)), "steps >= 1"),
        (policy(StepDecision(2, ("nobody",))), "considered"),
    ],
)
def test_step_policy_contract_failures(
    builtins: Registry, cls: type[StepPolicyPlugin], check: str
) -> None:
    with pytest.raises(ContractError) as err:
        check_step_policy(cls, registry=builtins)
    assert err.value.check == check
    assert "random world" in err.value.case


def test_step_policy_that_is_not_deterministic_fails(builtins: Registry) -> None:
    counter = itertools.count(1)

    class Counting(_Policy):
        def choose(self, ctx: StepContext) -> StepDecision:
            return StepDecision(next(counter))

    with pytest.raises(ContractError) as err:
        check_step_policy(Counting, registry=builtins)
    assert err.value.check == "deterministic"


def test_step_policy_that_writes_into_the_context_fails(builtins: Registry) -> None:
    class Scribbling(_Policy):
        def choose(self, ctx: StepContext) -> StepDecision:
            ctx.occupancy[0, 0] = -1
            return StepDecision(1)

    with pytest.raises(ContractError) as err:
        check_step_policy(Scribbling, registry=builtins)
    assert err.value.check == "read only"


def test_step_policy_that_raises_is_named(builtins: Registry) -> None:
    class Raising(_Policy):
        def choose(self, ctx: StepContext) -> StepDecision:
            raise ZeroDivisionError("oops")

    with pytest.raises(ContractError) as err:
        check_step_policy(Raising, registry=builtins)
    assert err.value.check == "choose" and "ZeroDivisionError: oops" in err.value.detail


# -- helpers ----------------------------------------------------------------------------------


def test_example_params_come_from_the_schema_or_the_defaults(builtins: Registry) -> None:
    class WithExamples(BaseModel):
        model_config = ConfigDict(json_schema_extra={"examples": [{"k": 2}, {"k": 3}]})
        k: int = Field(ge=1)

    assert example_params(type("A", (_Hood,), {"Params": WithExamples})) == [{"k": 2}, {"k": 3}]
    assert example_params(builtin(builtins, "caplan.neighborhoods", "moore")) == [{}]
    assert example_params(builtin(builtins, "caplan.neighborhoods", "custom")) == [
        {"offsets": [[1, 0], [0, 1], [-1, 0], [0, -1], [2, 1]]}
    ]

    class NoDefaults(BaseModel):
        k: int = Field(ge=1)

    assert example_params(type("B", (_Hood,), {"Params": NoDefaults})) == []


def test_check_plugin_dispatches_on_the_kind(builtins: Registry) -> None:
    assert len(check_plugin(builtin(builtins, "caplan.neighborhoods", "moore"))) == 8  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        check_plugin(int)  # type: ignore[arg-type]


def test_registry_with_lets_a_class_be_used_before_it_is_installed(builtins: Registry) -> None:
    class Knight(_Hood):
        name = "knight_test"
        rows: ClassVar[Any] = [
            [1, 2],
            [2, 1],
            [-1, 2],
            [-2, 1],
            [1, -2],
            [2, -1],
            [-1, -2],
            [-2, -1],
        ]

    registry = registry_with(Knight, base=builtins)
    scenario = {
        "grid": {"width": 9, "height": 9},
        "start": [0, 0],
        "goal": [8, 8],
        "robot": {"neighborhood": "knight_test"},
    }
    result = caplan.plan(scenario, registry=registry)
    assert result.status == "reached"
    assert all(
        sorted(map(abs, (b[0] - a[0], b[1] - a[1]))) == [1, 2]
        for a, b in itertools.pairwise(result.trajectory)
    )
    row = next(r for r in registry.describe() if r["name"] == "knight_test")
    assert row["distribution"] == "<local>" and row["status"] == "ok"
    broken = registry_with(hood([[1, 0]], description=""), base=builtins)
    assert "no description" in next(r for r in broken.describe() if r["name"] == "hood")["error"]

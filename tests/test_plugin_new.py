"""``caplan new-plugin`` writes a package that installs and passes its own tests straight away."""

from __future__ import annotations

from pathlib import Path

import pytest
from fixtures.plugins.support import pip_install, run_caplan, run_python

from caplan.cli import main

KINDS = ("heuristic", "neighborhood", "step_policy")


@pytest.fixture(scope="module")
def generated(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """One package of each kind, written by the command and installed into a target folder."""
    work = tmp_path_factory.mktemp("new-plugin")
    for kind in KINDS:
        done = run_caplan(None, "new-plugin", f"my_{kind}", "--kind", kind, "--dir", str(work))
        assert done.returncode == 0, done.stderr
        assert f"registered as 'my_{kind}'" in done.stdout
    site = work / "site"
    pip_install(site, *sorted(work.glob("caplan-my-*")))
    return work, site


def test_it_writes_the_files_a_package_needs(generated: tuple[Path, Path]) -> None:
    work, _site = generated
    root = work / "caplan-my-heuristic"
    names = {p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()}
    assert names == {
        "pyproject.toml",
        "README.md",
        "scenario.json",
        "tests/test_my_heuristic.py",
        "src/caplan_my_heuristic/__init__.py",
        "src/caplan_my_heuristic/plugin.py",
        "src/caplan_my_heuristic/py.typed",
    }
    pyproject = (root / "pyproject.toml").read_text()
    assert '[project.entry-points."caplan.heuristics"]' in pyproject
    assert 'my_heuristic = "caplan_my_heuristic.plugin:MyHeuristic"' in pyproject
    assert "check_heuristic" in (root / "tests/test_my_heuristic.py").read_text()


@pytest.mark.parametrize("kind", KINDS)
def test_the_generated_package_passes_its_own_tests(
    generated: tuple[Path, Path], kind: str
) -> None:
    work, site = generated
    root = work / f"caplan-my-{kind.replace('_', '-')}"
    done = run_python(
        site, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(root / "tests"), cwd=root
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "failed" not in done.stdout and " passed" in done.stdout


def test_the_generated_packages_are_clean_for_ruff(generated: tuple[Path, Path]) -> None:
    work, _site = generated
    for root in sorted(work.glob("caplan-my-*")):
        done = run_python(None, "-m", "ruff", "check", "--no-cache", ".", cwd=root)
        assert done.returncode == 0, f"{root.name}: {done.stdout}{done.stderr}"


def test_caplan_plans_the_generated_scenario_with_the_installed_plugin(
    generated: tuple[Path, Path],
) -> None:
    work, site = generated
    done = run_caplan(site, "plan", str(work / "caplan-my-neighborhood" / "scenario.json"))
    assert done.returncode == 0, done.stderr
    assert '"status": "reached"' in done.stdout
    listed = run_caplan(site, "plugins")
    assert "my_step_policy" in listed.stdout and "max_steps=10" in listed.stdout


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (
            ["new-plugin", "My-Heuristic", "--kind", "heuristic"],
            ["'My-Heuristic'", "try 'my_heuristic'"],
        ),
        (["new-plugin", "moore", "--kind", "neighborhood"], ["built-in neighborhood", "'moore'"]),
        (["new-plugin", "9lives", "--kind", "step_policy"], ["cannot be a plugin name"]),
    ],
)
def test_bad_names_are_refused_clearly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], words: list[str]
) -> None:
    assert main([*argv, "--dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("caplan: error [INVALID_ARGUMENT] NAME:")
    for word in words:
        assert word in err
    assert list(tmp_path.iterdir()) == []


def test_an_existing_folder_is_never_overwritten(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "caplan-mine").mkdir()
    (tmp_path / "caplan-mine" / "keep.txt").write_text("mine")
    assert main(["new-plugin", "mine", "--kind", "heuristic", "--dir", str(tmp_path)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert [p.name for p in (tmp_path / "caplan-mine").iterdir()] == ["keep.txt"]


def test_an_unknown_kind_is_an_argparse_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["new-plugin", "x", "--kind", "planner"])
    assert exit_.value.code == 2
    assert "invalid choice: 'planner'" in capsys.readouterr().err


@pytest.mark.parametrize("kind", KINDS)
def test_the_templates_follow_the_plugin_contract_declared_once(kind: str) -> None:
    """Group and API version come from caplan.plugin, not restated in the command."""
    from caplan.cli.new_plugin import KINDS as WRITTEN
    from caplan.cli.new_plugin import files
    from caplan.plugin import API_VERSION, GROUPS

    assert WRITTEN[kind] in GROUPS and GROUPS[WRITTEN[kind]].kind == kind
    written = files(f"my_{kind}", kind)
    module = written[f"src/caplan_my_{kind}/plugin.py"]
    assert f"api_version = {API_VERSION} " in module
    assert "$" not in module  # every placeholder was filled

"""Every code block of docs/plugins.md runs.

- ```python blocks run in order, in one namespace, in a scratch folder;
- ```bash blocks run in order with ``bash -euo pipefail``, in one scratch folder holding a copy of
  examples/caplan-wind, with this interpreter's scripts first on PATH. pip is pointed at a
  throwaway ``--target`` folder, offline and without build isolation (``PIP_TARGET``,
  ``PIP_NO_INDEX``, ...), and that folder is on PYTHONPATH: the commands run exactly as written,
  they just cannot touch this environment or the network;
- ```json and ```toml blocks must parse; ```text blocks are output shown to the reader.
A block whose previous line is ``<!-- not run: REASON -->`` is skipped; there are none today, and
any other language is refused, so a new block cannot slip through unrun.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import NamedTuple

import pytest
from fixtures.plugins.support import REPO, WIND, caplan_env

from caplan.cli.new_plugin import files

GUIDE = REPO / "docs" / "plugins.md"
FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```\s*$", re.M | re.S)
SKIP = re.compile(r"<!--\s*not run:\s*(.+?)\s*-->\s*$")
LANGUAGES = {"python", "bash", "json", "toml", "text"}


class Block(NamedTuple):
    lang: str
    code: str
    line: int
    skip: str | None


def blocks() -> list[Block]:
    text = GUIDE.read_text(encoding="utf-8")
    found = []
    for match in FENCE.finditer(text):
        before = text[: match.start()].rstrip("\n").rsplit("\n", 1)[-1]
        skip = SKIP.search(before)
        line = text.count("\n", 0, match.start()) + 1
        found.append(Block(match.group(1), match.group(2), line, skip.group(1) if skip else None))
    return found


def test_every_block_has_a_known_language() -> None:
    found = blocks()
    assert len(found) >= 15
    assert {b.lang for b in found} <= LANGUAGES, [b for b in found if b.lang not in LANGUAGES]
    assert all(b.skip for b in found if b.skip is not None)  # a skip always gives its reason


def test_python_blocks_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": "plugins_md"}
    ran = 0
    for block in blocks():
        if block.lang != "python" or block.skip:
            continue
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            try:
                exec(compile(block.code, f"{GUIDE.name}:{block.line}", "exec"), namespace)
            except Exception as exc:
                pytest.fail(f"the python block at {GUIDE.name} line {block.line} raised {exc!r}")
        ran += 1
    assert ran >= 5


def test_data_blocks_parse() -> None:
    for block in blocks():
        if block.lang == "json":
            json.loads(block.code)
        elif block.lang == "toml":
            tomllib.loads(block.code)


def test_shell_blocks_run(tmp_path: Path) -> None:
    work = tmp_path / "work"
    shutil.copytree(
        WIND,
        work / "examples" / WIND.name,
        ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"),
    )
    site = tmp_path / "site"
    env = caplan_env(
        site,
        PATH=os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")]),
        PIP_TARGET=str(site),
        PIP_NO_INDEX="1",
        PIP_NO_DEPS="1",
        PIP_NO_BUILD_ISOLATION="0",  # pip reads this one inverted: "0" turns isolation off
        PIP_DISABLE_PIP_VERSION_CHECK="1",
    )
    ran = 0
    for block in blocks():
        if block.lang != "bash" or block.skip:
            continue
        done = subprocess.run(
            ["bash", "-euo", "pipefail", "-c", block.code],
            cwd=work,
            env=env,
            capture_output=True,
            text=True,
            check=False,
            timeout=600,
        )
        assert done.returncode == 0, (
            f"the bash block at {GUIDE.name} line {block.line} failed ({done.returncode}):\n"
            f"{block.code}\n--- stdout\n{done.stdout}\n--- stderr\n{done.stderr}"
        )
        ran += 1
    assert ran >= 6
    # The tree the guide draws is the one `caplan new-plugin` wrote.
    tree = next(b.code for b in blocks() if b.lang == "text" and "caplan-my-chebyshev/" in b.code)
    drawn = {
        Path(line.split()[0]).name
        for line in tree.splitlines()
        if line.split() and not line.split()[0].endswith("/")
    }
    assert drawn == {Path(rel).name for rel in files("my_chebyshev", "heuristic")}
    assert (work / "caplan-my-chebyshev" / "src" / "caplan_my_chebyshev" / "plugin.py").is_file()

"""Shared fixtures: where the repository and its data (``data/``) are."""

from __future__ import annotations

from pathlib import Path

import pytest
from datafiles import MOVINGAI, REPO


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def movingai_dir() -> Path:
    """``data/movingai`` in the repository (the MovingAI maps and their scenario files)."""
    return MOVINGAI

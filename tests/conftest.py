"""Shared fixtures: where the repository and the shared benchmark data are."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
SHARED_DATA = REPO_ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture(scope="session")
def movingai_dir() -> Path:
    """``../shared/data/movingai`` beside the repository (CI clones the repo next to shared/)."""
    path = SHARED_DATA / "movingai"
    if not path.is_dir():
        pytest.fail(f"MovingAI benchmark data not found at {path}; it must sit beside the repo")
    return path

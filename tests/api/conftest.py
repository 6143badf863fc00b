"""Fixtures for the service tests."""

from __future__ import annotations

import pytest
from service_helpers import ClientFactory, app_client


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


@pytest.fixture
def make_client() -> ClientFactory:
    return app_client

"""Fixtures for the web tests: an app on a temporary cache folder and its test client."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from ttvs.web import create_app


@pytest.fixture
def make_client(tmp_path):
    """``make_client(**limits)`` -> a TestClient of a fresh app (closed after the test)."""
    clients = []

    def make(**limits) -> TestClient:
        app = create_app(cache_dir=tmp_path / f"cache{len(clients)}", **limits)
        c = TestClient(app, raise_server_exceptions=False)
        clients.append(c)
        return c

    yield make
    for c in clients:
        c.app.state.service.close()


@pytest.fixture
def client(make_client) -> TestClient:
    return make_client()

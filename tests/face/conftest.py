"""Fixtures for the face tests: the default face and its deformer (built once)."""

from __future__ import annotations

import pytest

from ttvs.face import deformer, load_face


@pytest.fixture(scope="session")
def face():
    return load_face()


@pytest.fixture(scope="session")
def deform(face):
    return deformer(face)

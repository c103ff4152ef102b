"""Fixtures: a synthetic face on the real photo (and the real default face when it loads)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from synthetic import SyntheticDeformer, build_face  # noqa: E402


@pytest.fixture(scope="session")
def syn_face(shared):
    return build_face(shared / "faces" / "woman-001.jpg")


@pytest.fixture(scope="session")
def syn_deformer(syn_face):
    return SyntheticDeformer(syn_face)


@pytest.fixture(scope="session")
def default_face_and_deformer():
    """The project's default face and its deformer, skipped while ``ttvs.face`` lacks them."""
    try:
        from ttvs import face as face_mod

        f = face_mod.load_face()
        return f, face_mod.deformer(f)
    except (ImportError, AttributeError, NotImplementedError) as e:  # pragma: no cover
        pytest.skip(f"ttvs.face default face not available yet: {e}")
